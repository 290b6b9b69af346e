# fix osao and osao-lammps: a drop-in `lmp` with the osao fix style (Debian's liblammps-dev).
find_package(LAMMPS QUIET)
if(NOT LAMMPS_FOUND)
  message(STATUS "LAMMPS not found (Debian package liblammps-dev): fix osao and osao-lammps "
                 "are not built")
  return()
endif()
find_package(MPI REQUIRED COMPONENTS CXX)

# Debian's LAMMPS headers include fmt/format.h, which Debian does not ship: shim/ declares
# the few names they use. First on the include path, for the LAMMPS targets only.
# fix_deck.cpp: the fix line as deck text, apart so that a fuzzer can drive it.
add_library(osao_lammps_fix OBJECT fix_osao.cpp fix_deck.cpp)
target_include_directories(osao_lammps_fix BEFORE PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/shim)
target_include_directories(osao_lammps_fix PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(osao_lammps_fix PRIVATE ${PROJECT_SOURCE_DIR}/adaptor)
target_link_libraries(osao_lammps_fix PUBLIC LAMMPS::lammps osao::osao MPI::MPI_CXX)

add_executable(osao-lammps osao_lammps.cpp)
target_link_libraries(osao-lammps PRIVATE osao_lammps_fix)
# Our own program: it restarts itself with huge pages (render/huge_pages.h, exported by libosao).
target_include_directories(osao-lammps PRIVATE ${PROJECT_SOURCE_DIR}/render
  ${PROJECT_BINARY_DIR}/include)
# Run from the build tree and from the install tree without LD_LIBRARY_PATH.
set_target_properties(osao-lammps PROPERTIES
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS osao-lammps RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# osaoplugin.so, for a LAMMPS with the PLUGIN package (`plugin load osaoplugin.so`). It holds
# the fix and links libosao, not LAMMPS: the LAMMPS that loads it provides those symbols.
set_target_properties(osao_lammps_fix PROPERTIES POSITION_INDEPENDENT_CODE ON)
function(osao_lammps_plugin target plugin_header_dir)
  add_library(${target} MODULE osao_plugin.cpp $<TARGET_OBJECTS:osao_lammps_fix>)
  target_include_directories(${target} BEFORE PRIVATE ${plugin_header_dir}
    ${CMAKE_CURRENT_SOURCE_DIR}/shim ${CMAKE_CURRENT_SOURCE_DIR}
    $<TARGET_PROPERTY:LAMMPS::lammps,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(${target} PRIVATE
    $<TARGET_PROPERTY:LAMMPS::lammps,INTERFACE_COMPILE_DEFINITIONS>)
  target_link_libraries(${target} PRIVATE osao::osao MPI::MPI_CXX)
  # lammpsplugin_init is what LAMMPS looks up: visible, unlike the rest of osao.
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME osaoplugin
    CXX_VISIBILITY_PRESET default
    INSTALL_RPATH "$ORIGIN/..")
endfunction()
get_target_property(_lammps_includes LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
find_path(OSAO_LAMMPS_PLUGIN_INCLUDE lammpsplugin.h PATHS ${_lammps_includes} NO_DEFAULT_PATH)
if(OSAO_LAMMPS_PLUGIN_INCLUDE)
  osao_lammps_plugin(osaoplugin ${OSAO_LAMMPS_PLUGIN_INCLUDE})
  install(TARGETS osaoplugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/osao)
  message(STATUS "osaoplugin.so: built for `plugin load` (${OSAO_LAMMPS_PLUGIN_INCLUDE})")
else()
  message(STATUS "This LAMMPS has no lammpsplugin.h (no PLUGIN package): osaoplugin.so is not "
                 "installed; use osao-lammps")
endif()

# Tests (label lammps): stock decks from lammps-examples, each with one added fix line and a
# shortened run, on 1 and 2 ranks; the 2-rank frame must equal the 1-rank frame.
set(OSAO_LAMMPS_EXAMPLES /usr/share/lammps/examples CACHE PATH
  "The stock LAMMPS decks (Debian package lammps-examples)")
find_program(OSAO_LAMMPS_MPIEXEC NAMES mpiexec mpirun)
if(OSAO_BUILD_TESTS)
  set(_t ${PROJECT_SOURCE_DIR}/tests/lammps)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/test-output)
  set(_launch2 "${OSAO_LAMMPS_MPIEXEC}|--allow-run-as-root|--oversubscribe|-n|2")

  # name, deck, fix line, run length, frames (|-list), the frame the ranks must agree on
  function(osao_lammps_stock name deck fix run frames same)
    set(manifest "")    # optional 7th argument: FILE=N lines the manifest must hold
    if(ARGC GREATER 6)
      set(manifest "-DMANIFEST=${ARGV6}")
    endif()
    if(NOT EXISTS ${OSAO_LAMMPS_EXAMPLES}/${deck})
      message(STATUS "lammps test ${name}: ${OSAO_LAMMPS_EXAMPLES}/${deck} not found "
                     "(Debian package lammps-examples): not added")
      return()
    endif()
    set(ranks 1)
    if(OSAO_LAMMPS_MPIEXEC)
      list(APPEND ranks 2)
    endif()
    foreach(n IN LISTS ranks)
      set(launch "")
      if(n GREATER 1)
        set(launch "-DLAUNCH=${_launch2}")
      endif()
      add_test(NAME lammps_${name}_${n}
        COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
          -DDECK=${OSAO_LAMMPS_EXAMPLES}/${deck} -DOUT=${_out}/${name}_${n} "-DFIX=${fix}"
          -DRUN=${run} "-DFRAMES=${frames}" -DCHECK=$<TARGET_FILE:image_check>
          ${launch} ${manifest} -P ${_t}/run_stock.cmake)
      set_tests_properties(lammps_${name}_${n} PROPERTIES LABELS lammps TIMEOUT 300
        FIXTURES_SETUP lammps_${name}_${n})
    endforeach()
    if(OSAO_LAMMPS_MPIEXEC)
      add_test(NAME lammps_${name}_2_equals_1
        COMMAND image_check same ${_out}/${name}_1/${same} ${_out}/${name}_2/${same} 1 5)
      set_tests_properties(lammps_${name}_2_equals_1 PROPERTIES LABELS lammps
        FIXTURES_REQUIRED "lammps_${name}_1;lammps_${name}_2")
    endif()
  endfunction()

  osao_lammps_stock(melt melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240" 50
    "frames/melt.000000000.png|frames/melt.000000025.png|frames/melt.000000050.png"
    frames/melt.000000050.png)
  # 2-D (dimension 2, shrink-wrapped x and y, 5 atom types); dump image's zoom and adiam.
  # Its `velocity ... create` (no `loop geom`) gives other velocities on 2 ranks, so the
  # trajectories part: the ranks must agree on the initial frame.
  osao_lammps_stock(crack crack/in.crack
    "fix viz all osao 50 @OUT@/frames/crack.*.png size 400 200 zoom 1.6 adiam * 1.5" 100
    "frames/crack.000000000.png|frames/crack.000000050.png|frames/crack.000000100.png"
    frames/crack.000000000.png)
  # Only the atoms of a group (crack's `boundary`: the top and bottom rows).
  osao_lammps_stock(crack_group crack/in.crack
    "fix viz boundary osao 50 @OUT@/frames/crack.*.png size 400 200 zoom 1.6 adiam * 1.5" 50
    "frames/crack.000000000.png|frames/crack.000000050.png" frames/crack.000000000.png)
  # atom style sphere (per-atom radius), particles poured in during the run, two runs.
  osao_lammps_stock(pour pour/in.pour
    "fix viz all osao 100 @OUT@/frames/pour.*.png size 300 300" 200
    "frames/pour.000000100.png|frames/pour.000000200.png|frames/pour.000000400.png"
    frames/pour.000000400.png)

  # Colour by a per-atom compute, refreshed on the rendered steps (pe/atom tallies only on
  # steps it was told of in advance).
  osao_lammps_stock(melt_pe melt/in.melt
    "compute pe all pe/atom|fix viz all osao 25 @OUT@/frames/pe.*.png size 320 240 color_by c_pe coolwarm -7 -5"
    50 "frames/pe.000000000.png|frames/pe.000000025.png|frames/pe.000000050.png"
    frames/pe.000000050.png)

  # A compute and a variable defined after the fix line, before the run: looked up at init.
  osao_lammps_stock(melt_pe_later melt/in.melt
    "fix viz all osao 25 @OUT@/frames/pe.*.png size 320 240 color_by c_pe coolwarm -7 -5|compute pe all pe/atom"
    50 "frames/pe.000000000.png|frames/pe.000000050.png" frames/pe.000000050.png)
  osao_lammps_stock(melt_v_later melt/in.melt
    "fix viz all osao 25 @OUT@/frames/ke.*.png size 320 240 color_by v_ke viridis 0 3|variable ke atom 0.5*(vx*vx+vy*vy+vz*vz)"
    50 "frames/ke.000000000.png|frames/ke.000000050.png" frames/ke.000000050.png)

  # Several views per step and a movie, from the fix line; on 2 ranks every view is composited.
  osao_lammps_stock(melt_views melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240 views side 90 0 orbit 4 movie @OUT@/melt.mp4 fps 10"
    50 "frames/melt.side.000000000.png|frames/melt.orbit03.000000050.png"
    frames/melt.orbit01.000000050.png)

  # Steps rendered again (reset_timestep 0, then the same steps): replaced, not listed twice.
  osao_lammps_stock(melt_again melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 160 120|run 50|reset_timestep 0" 50
    "frames/melt.000000000.png|frames/melt.000000050.png" frames/melt.000000050.png
    frames/melt.jsonl=3)
  # Two fixes in one directory: two streams, a manifest each.
  osao_lammps_stock(melt_two melt/in.melt
    "fix a all osao 25 @OUT@/frames/melt.*.png size 160 120|fix b all osao 50 @OUT@/frames/side.*.png size 160 120 view 90 0"
    50 "frames/melt.000000025.png|frames/side.000000050.png"
    frames/side.000000050.png frames/melt.jsonl=3)

  if(EXISTS ${OSAO_LAMMPS_EXAMPLES}/melt/in.melt)
    # melt with a bad fix line: LAMMPS must stop there with an ERROR matching `expect`.
    function(osao_lammps_error name fix expect)
      add_test(NAME lammps_${name}
        COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
          -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt -DOUT=${_out}/${name} "-DFIX=${fix}"
          "-DEXPECT=${expect}" -P ${_t}/run_error.cmake)
      set_tests_properties(lammps_${name} PROPERTIES LABELS lammps TIMEOUT 120)
    endfunction()
    foreach(case "c_nope|no compute 'nope'" "q|this atom style has no charge"
                 "c_pe[2]|compute pe has a per-atom vector, not columns. no column 2"
                 "speed|not a per-atom quantity; use x y z")
      string(REPLACE "|" ";" parts "${case}")
      list(GET parts 0 quantity)
      list(GET parts 1 expect)
      string(MAKE_C_IDENTIFIER "${quantity}" id)
      string(REPLACE "[" "\\[" quantity_re "${quantity}")    # EXPECT is a regex
      string(REPLACE "]" "\\]" quantity_re "${quantity_re}")
      osao_lammps_error(color_by_error_${id}
        "compute pe all pe/atom|fix viz all osao 25 @OUT@/f.*.png color_by ${quantity} grey 0 1"
        "fix osao: color_by ${quantity_re}: ${expect}")
    endforeach()
    # The same pattern in a second fix: refused at its fix line, naming the first.
    osao_lammps_error(same_pattern
      "fix a all osao 25 @OUT@/f.*.png|fix b all osao 50 @OUT@/f.*.png"
      "fix osao: keyword 'output': the manifest [^ ]*/f.jsonl of the stream [^ ]*/f.[*].png is written by the stream [^ ]*/f.[*].png of process [0-9]+ .osao-lammps., which is still running")
    osao_lammps_error(deck_error
      "fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240 zom 2"
      "fix osao: unknown keyword 'zom' at the fix line. did you mean 'zoom'")
    osao_lammps_error(output_not_writable
      "fix viz all osao 25 @OUT@/not_a_directory/frames/melt.*.png"
      "fix osao: cannot create the output directory")
    # `deck FILE`: only a regular file of at most 1 MB is read, with the system's reason when
    # it cannot be (a FIFO must not hang the open, /dev/zero must not exhaust memory).
    osao_lammps_error(deck_missing "fix viz all osao 25 @OUT@/f.*.png deck @OUT@/nope.deck"
      "fix osao: cannot read the deck '[^']*/nope.deck': No such file or directory")
    osao_lammps_error(deck_directory "fix viz all osao 25 @OUT@/f.*.png deck @OUT@"
      "fix osao: the deck '[^']*' is a directory, not a regular file")
    osao_lammps_error(deck_fifo "fix viz all osao 25 @OUT@/f.*.png deck @OUT@/fifo.deck"
      "fix osao: the deck '[^']*/fifo.deck' is a FIFO .named pipe., not a regular file")
    osao_lammps_error(deck_huge "fix viz all osao 25 @OUT@/f.*.png deck @OUT@/huge.deck"
      "fix osao: the deck '[^']*/huge.deck' is 1073741824 bytes. at most 1048576 are accepted")
    osao_lammps_error(deck_dev_zero "fix viz all osao 25 @OUT@/f.*.png deck /dev/zero"
      "fix osao: the deck '/dev/zero' is a character device, not a regular file")
    # A value that would start a line of its own (LAMMPS's triple quotes span lines), and a
    # column past INT_MAX (once an uncaught std::out_of_range that ended LAMMPS).
    osao_lammps_error(value_with_line_break
      "fix viz all osao 25 @OUT@/f.*.png zoom \"\"\"2|output /tmp/x.*.png\"\"\""
      "fix osao: the fix-line value '2.output /tmp/x.*.png' holds a control character .byte 10.")
    osao_lammps_error(color_by_huge_column
      "compute pe all pe/atom|fix viz all osao 25 @OUT@/f.*.png color_by c_pe[99999999999] grey 0 1"
      "fix osao: color_by c_pe.99999999999.: no column .99999999999. .too large.")
  endif()
endif()

# The plugin, loaded as the PLUGIN package loads it, by a LAMMPS that has no osao linked in.
# Built against the LAMMPS header where there is one, else against the documented interface.
if(OSAO_BUILD_TESTS AND EXISTS ${OSAO_LAMMPS_EXAMPLES}/melt/in.melt)
  set(_plugin_dir ${PROJECT_SOURCE_DIR}/tests/lammps/plugin)
  if(OSAO_LAMMPS_PLUGIN_INCLUDE)
    set(_plugin_dir ${OSAO_LAMMPS_PLUGIN_INCLUDE})
  else()
    osao_lammps_plugin(osaoplugin ${_plugin_dir})
  endif()
  add_executable(plugin_host ${PROJECT_SOURCE_DIR}/tests/lammps/plugin/plugin_host.cpp)
  target_include_directories(plugin_host BEFORE PRIVATE ${_plugin_dir}
    ${CMAKE_CURRENT_SOURCE_DIR}/shim)
  target_link_libraries(plugin_host PRIVATE LAMMPS::lammps MPI::MPI_CXX ${CMAKE_DL_LIBS})
  add_test(NAME lammps_plugin
    COMMAND ${CMAKE_COMMAND} "-DLMP=$<TARGET_FILE:plugin_host>|$<TARGET_FILE:osaoplugin>"
      -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt -DOUT=${_out}/plugin
      "-DFIX=fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240" -DRUN=25
      "-DFRAMES=frames/melt.000000000.png|frames/melt.000000025.png"
      -DCHECK=$<TARGET_FILE:image_check> -P ${_t}/run_stock.cmake)
  set_tests_properties(lammps_plugin PROPERTIES LABELS lammps TIMEOUT 300)
endif()

# The headline example, small and short, on 2 ranks: it runs and renders.
if(OSAO_BUILD_TESTS AND OSAO_LAMMPS_MPIEXEC)
  add_test(NAME lammps_argon_slab
    COMMAND ${OSAO_LAMMPS_MPIEXEC} --allow-run-as-root --oversubscribe -n 2
      $<TARGET_FILE:osao-lammps> -in ${PROJECT_SOURCE_DIR}/examples/lammps/in.argon_slab
      -var steps 100 -var every 50 -var out ${CMAKE_CURRENT_BINARY_DIR}/test-output/argon
      -log none)
  set_tests_properties(lammps_argon_slab PROPERTIES LABELS lammps TIMEOUT 300
    PASS_REGULAR_EXPRESSION "fix osao: step 100: [0-9]+ particles, ms volume [0-9.]+"
    FAIL_REGULAR_EXPRESSION "ERROR|WARNING: fix osao")
endif()
