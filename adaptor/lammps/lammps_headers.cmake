# What the installed headers of a LAMMPS need beside them to compile fix osao. Apart, so that
# tests/lammps/lammps_headers.cmake can hand it made-up trees (cmake -P). The functions read
# LAMMPS_DIR and LAMMPS_VERSION, as find_package(LAMMPS) sets them.
set(_osao_lammps_shim ${CMAKE_CURRENT_LIST_DIR}/shim)

# Stops unless SRC is the source tree of the LAMMPS found: src/version.h of its version.
function(osao_lammps_check_source src)
  if(NOT EXISTS ${src}/src/version.h)
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${src} has no src/version.h: give the top of the "
      "LAMMPS source tree that LAMMPS_DIR was built from (the directory holding src/ and cmake/)")
  endif()
  # version.h says "29 Aug 2024"; LAMMPS's package version is 20240829.
  file(STRINGS ${src}/src/version.h line REGEX "define LAMMPS_VERSION ")
  string(REGEX MATCH "\"([0-9]+) ([A-Za-z]+) ([0-9]+)\"" text "${line}")
  if(NOT text)
    message(FATAL_ERROR "${src}/src/version.h has no `#define LAMMPS_VERSION \"D Mon YYYY\"`: "
      "give the top of the LAMMPS source tree that LAMMPS_DIR was built from")
  endif()
  set(months x Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  list(FIND months "${CMAKE_MATCH_2}" month)
  math(EXPR number "${CMAKE_MATCH_3} * 10000 + ${month} * 100 + ${CMAKE_MATCH_1}")
  if(NOT number EQUAL LAMMPS_VERSION)
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${src} is LAMMPS ${text} (${number}), but the "
      "LAMMPS of LAMMPS_DIR=${LAMMPS_DIR} is ${LAMMPS_VERSION}: give the source tree that LAMMPS "
      "was built from")
  endif()
endfunction()

# Sets VAR to the directory that goes first on the LAMMPS targets' include path for fmt, or to
# nothing. Debian's LAMMPS headers include fmt/format.h, which Debian does not ship: shim/
# declares the few names they use. A LAMMPS installed from its own source ships its fmt, which
# the shim must not hide; 29Aug2024 (fmt 11) installs a format.h that includes base.h but not
# base.h itself, which is then copied from the source tree SRC into DEST.
function(osao_lammps_fmt includes src dest var)
  set(dir_for_fmt ${_osao_lammps_shim})
  foreach(dir IN LISTS includes)
    if(EXISTS ${dir}/fmt/format.h)
      set(dir_for_fmt "")
      file(STRINGS ${dir}/fmt/format.h wants_base REGEX "^#include \"base.h\"")
      if(wants_base AND NOT EXISTS ${dir}/fmt/base.h)
        if(NOT src)
          message(FATAL_ERROR "The LAMMPS of LAMMPS_DIR=${LAMMPS_DIR} installed "
            "${dir}/fmt/format.h, which includes base.h, but not base.h (LAMMPS installs only "
            "core.h and format.h of its fmt): pass -D LAMMPS_SOURCE_DIR=DIR, the LAMMPS source "
            "tree it was built from (DIR/src/fmt/base.h), or copy that base.h into ${dir}/fmt/")
        endif()
        configure_file(${src}/src/fmt/base.h ${dest}/base.h COPYONLY)
        set(dir_for_fmt ${dest})
      endif()
    endif()
  endforeach()
  set(${var} "${dir_for_fmt}" PARENT_SCOPE)
endfunction()

# Copies lammpsplugin.h from the source tree SRC (src/, or src/PLUGIN before 2023, where
# LAMMPS's own CMake build leaves it, as its examples/plugins know) into DEST and sets VAR to
# DEST. Only it and version.h (the version `plugin load` checks) are copied, so the source's
# other headers cannot hide the installed ones.
function(osao_lammps_plugin_header src dest var)
  foreach(header src/PLUGIN/lammpsplugin.h src/lammpsplugin.h)
    if(EXISTS ${src}/${header})
      configure_file(${src}/${header} ${dest}/lammpsplugin.h COPYONLY)
      configure_file(${src}/src/version.h ${dest}/version.h COPYONLY)
      set(${var} ${dest} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${src} holds neither src/lammpsplugin.h nor "
    "src/PLUGIN/lammpsplugin.h: give the LAMMPS source tree that LAMMPS_DIR was built from")
endfunction()
