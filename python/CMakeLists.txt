# The Python package osao (docs/python.md): the compiled module _osao over the C API, the
# style library that gives LAMMPS's Python module fix osao, and the plain-Python bridges. Built
# into build/python/osao (PYTHONPATH=build/python), installed where Debian's python3 finds it.
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND OR NOT pybind11_FOUND)
  message(STATUS "Python package osao not built: it needs python3-dev, python3-numpy and "
                 "pybind11-dev (scripts/setup installs them) for ${Python3_EXECUTABLE}")
  return()
endif()

set(OSAO_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
set(_package ${OSAO_PYTHON_DIR}/osao)
# Debian's python3 reads PREFIX/lib/python3.X/dist-packages (its posix_local scheme, /usr/local)
# and /usr/lib/python3/dist-packages (its own packages, prefix /usr).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_site lib/python3/dist-packages)
else()
  set(_site lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(OSAO_PYTHON_INSTALL_DIR ${_site} CACHE STRING
  "Where the package osao is installed, relative to the prefix")
# The installed modules find the installed libosao relative to themselves (any --prefix).
file(RELATIVE_PATH _to_lib /${OSAO_PYTHON_INSTALL_DIR}/osao /${CMAKE_INSTALL_LIBDIR})
set(_rpath "$ORIGIN/${_to_lib}")

pybind11_add_module(osao_python MODULE NO_EXTRAS module.cpp)
target_link_libraries(osao_python PRIVATE osao::osao)
# palette.h (element_symbols, which libosao exports) and the export header it includes.
target_include_directories(osao_python PRIVATE ${PROJECT_SOURCE_DIR}/render
  ${PROJECT_BINARY_DIR}/include)
set_target_properties(osao_python PROPERTIES OUTPUT_NAME _osao
  LIBRARY_OUTPUT_DIRECTORY ${_package}
  INSTALL_RPATH "${_rpath}")

# The pure-Python files, copied into the build tree's package on every build.
set(_sources __init__.py lammps.py ase.py openmm.py mdanalysis.py _bridge.py)
set(_copies "")
foreach(f IN LISTS _sources)
  add_custom_command(OUTPUT ${_package}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/osao/${f} ${_package}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/osao/${f})
  list(APPEND _copies ${_package}/${f})
  install(FILES osao/${f} DESTINATION ${OSAO_PYTHON_INSTALL_DIR}/osao)
endforeach()
add_custom_target(osao_python_files ALL DEPENDS ${_copies})
add_dependencies(osao_python osao_python_files)
install(TARGETS osao_python LIBRARY DESTINATION ${OSAO_PYTHON_INSTALL_DIR}/osao)

# fix osao for python3-lammps: the fix's objects and the create() that adds the style.
if(TARGET osao_lammps_fix)
  find_package(LAMMPS REQUIRED)  # imported targets are seen only where they are found
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(_lammps ${PROJECT_SOURCE_DIR}/adaptor/lammps)
  add_library(osao_python_lammps MODULE ${_lammps}/python_style.cpp ${_lammps}/create_hook.cpp)
  target_link_libraries(osao_python_lammps PRIVATE osao_lammps_fix ${CMAKE_DL_LIBS})
  # Its LAMMPS::create() must be visible to take liblammps's calls (create_hook.h).
  set_target_properties(osao_python_lammps PROPERTIES PREFIX "" OUTPUT_NAME _lammps_style
    LIBRARY_OUTPUT_DIRECTORY ${_package} CXX_VISIBILITY_PRESET default
    INSTALL_RPATH "${_rpath}")
  install(TARGETS osao_python_lammps LIBRARY DESTINATION ${OSAO_PYTHON_INSTALL_DIR}/osao)
endif()
