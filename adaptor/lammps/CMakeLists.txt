# fix osao and osao-lammps: a drop-in `lmp` with the osao fix style (Debian's liblammps-dev, or
# a LAMMPS built from source: -D LAMMPS_DIR=PREFIX/lib/cmake/LAMMPS, docs/lammps.md).
find_package(LAMMPS QUIET)
if(NOT LAMMPS_FOUND)
  message(STATUS "LAMMPS not found (Debian package liblammps-dev, or -D LAMMPS_DIR=DIR, the "
                 "directory of an installed LAMMPSConfig.cmake): fix osao and osao-lammps are "
                 "not built")
  return()
endif()
find_package(MPI REQUIRED COMPONENTS CXX)
get_target_property(_lammps_includes LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
message(STATUS "LAMMPS for fix osao: ${LAMMPS_DIR} (headers ${_lammps_includes})")

# A LAMMPS built from its own source: LAMMPS_SOURCE_DIR, the tree it was built from, gives what
# its install leaves out (lammpsplugin.h, and fmt/base.h in 29Aug2024).
include(${CMAKE_CURRENT_SOURCE_DIR}/lammps_headers.cmake)
set(LAMMPS_SOURCE_DIR "" CACHE PATH "The source tree of the installed LAMMPS (holding src/)")
if(LAMMPS_SOURCE_DIR)
  osao_lammps_check_source(${LAMMPS_SOURCE_DIR})
endif()
osao_lammps_fmt("${_lammps_includes}" "${LAMMPS_SOURCE_DIR}" ${CMAKE_CURRENT_BINARY_DIR}/fmt_base
  _lammps_fmt)
# fix_deck.cpp: the fix line as deck text, apart so that a fuzzer can drive it.
add_library(osao_lammps_fix OBJECT fix_osao.cpp fix_osao_scalar.cpp fix_deck.cpp)
target_include_directories(osao_lammps_fix BEFORE PUBLIC ${_lammps_fmt})
target_include_directories(osao_lammps_fix PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(osao_lammps_fix PRIVATE ${PROJECT_SOURCE_DIR}/adaptor)
target_link_libraries(osao_lammps_fix PUBLIC LAMMPS::lammps osao::osao MPI::MPI_CXX)

add_executable(osao-lammps osao_lammps.cpp create_hook.cpp)
target_link_libraries(osao-lammps PRIVATE osao_lammps_fix ${CMAKE_DL_LIBS})
# Its LAMMPS::create() takes liblammps's calls (create_hook.h): it must be visible and in the
# program's dynamic symbol table, which holds only what a library asks for unless told.
set_target_properties(osao-lammps PROPERTIES CXX_VISIBILITY_PRESET default)
target_link_options(osao-lammps PRIVATE
  "LINKER:--export-dynamic-symbol=_ZN9LAMMPS_NS6LAMMPS6createEv")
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
  target_include_directories(${target} BEFORE PRIVATE ${plugin_header_dir} ${_lammps_fmt}
    ${CMAKE_CURRENT_SOURCE_DIR}
    $<TARGET_PROPERTY:LAMMPS::lammps,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(${target} PRIVATE
    $<TARGET_PROPERTY:LAMMPS::lammps,INTERFACE_COMPILE_DEFINITIONS>)
  target_link_libraries(${target} PRIVATE osao::osao MPI::MPI_CXX)
  # lammpsplugin_init is what LAMMPS looks up: visible, unlike the rest of osao.
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME osaoplugin
    CXX_VISIBILITY_PRESET default
    INSTALL_RPATH "$ORIGIN/..")
endfunction()
# Whether this liblammps has the PLUGIN package: its plugin_load, which the package defines.
# Checked at each configure, since LAMMPS_DIR may have changed.
include(CheckCXXSourceCompiles)
unset(OSAO_LAMMPS_HAS_PLUGIN CACHE)
set(CMAKE_REQUIRED_LIBRARIES LAMMPS::lammps)
set(CMAKE_REQUIRED_QUIET ON)
check_cxx_source_compiles("namespace LAMMPS_NS { class LAMMPS; }
  namespace LAMMPS_NS { int plugin_load(const char *, LAMMPS *); }
  int main() { LAMMPS_NS::plugin_load(nullptr, nullptr); }" OSAO_LAMMPS_HAS_PLUGIN)
unset(CMAKE_REQUIRED_LIBRARIES)
unset(CMAKE_REQUIRED_QUIET)

# lammpsplugin.h: in the LAMMPS headers where a package installs it, else from the source tree.
set(OSAO_LAMMPS_PLUGIN_INCLUDE "")
foreach(dir IN LISTS _lammps_includes)
  if(EXISTS ${dir}/lammpsplugin.h)
    set(OSAO_LAMMPS_PLUGIN_INCLUDE ${dir})
  endif()
endforeach()
if(LAMMPS_SOURCE_DIR AND OSAO_LAMMPS_HAS_PLUGIN AND NOT OSAO_LAMMPS_PLUGIN_INCLUDE)
  osao_lammps_plugin_header(${LAMMPS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plugin_include
    OSAO_LAMMPS_PLUGIN_INCLUDE)
endif()
if(OSAO_LAMMPS_PLUGIN_INCLUDE)
  osao_lammps_plugin(osaoplugin ${OSAO_LAMMPS_PLUGIN_INCLUDE})
  install(TARGETS osaoplugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/osao)
  message(STATUS "osaoplugin.so: built for `plugin load` (${OSAO_LAMMPS_PLUGIN_INCLUDE})")
elseif(OSAO_LAMMPS_HAS_PLUGIN)
  message(WARNING "This LAMMPS has the PLUGIN package, but LAMMPS does not install its "
    "lammpsplugin.h: osaoplugin.so is not built. Pass -D LAMMPS_SOURCE_DIR=DIR, the LAMMPS "
    "source tree it was built from (DIR/src/lammpsplugin.h), to build it; osao-lammps is built")
else()
  message(STATUS "This LAMMPS has no PLUGIN package: osaoplugin.so is not installed; use "
                 "osao-lammps (or build LAMMPS with -D PKG_PLUGIN=on and pass "
                 "-D LAMMPS_SOURCE_DIR=DIR, its source tree)")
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

  # name, deck, fix line, run length, frames (|-list), the frame the ranks must agree on, then
  # optional VAR=value for run_stock.cmake (LOG_ONCE=regex, LOG_NOT=regex, SAME_STEPS=glob|glob,
  # MANIFEST=FILE=N)
  function(osao_lammps_stock name deck fix run frames same)
    set(extra "")
    foreach(option IN LISTS ARGN)
      list(APPEND extra "-D${option}")
    endforeach()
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
          ${launch} ${extra} -P ${_t}/run_stock.cmake)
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

  # Two 1-rank runs whose frames must differ (a setting that changes the picture): FRAME of run
  # A against FRAME of run B.
  function(osao_lammps_differs name a b frame)
    if(TEST lammps_${a}_1 AND TEST lammps_${b}_1)
      add_test(NAME lammps_${name} COMMAND image_check same ${_out}/${a}_1/${frame}
        ${_out}/${b}_1/${frame} 1 100)
      set_tests_properties(lammps_${name} PROPERTIES LABELS lammps WILL_FAIL TRUE
        FIXTURES_REQUIRED "lammps_${a}_1;lammps_${b}_1")
    endif()
  endfunction()

  # NAME: the deck on 3 ranks, its FRAME byte for byte that of test BASE's 1-rank run (ARGN:
  # run_stock.cmake's options, as for osao_lammps_stock).
  function(osao_lammps_3_ranks name base deck fix run frame)
    if(NOT TEST lammps_${base}_1 OR NOT OSAO_LAMMPS_MPIEXEC)
      return()
    endif()
    set(extra "")
    foreach(option IN LISTS ARGN)
      list(APPEND extra "-D${option}")
    endforeach()
    add_test(NAME lammps_${name}
      COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
        -DDECK=${OSAO_LAMMPS_EXAMPLES}/${deck} -DOUT=${_out}/${name} "-DFIX=${fix}" -DRUN=${run}
        "-DFRAMES=${frame}" -DCHECK=$<TARGET_FILE:image_check>
        "-DLAUNCH=${OSAO_LAMMPS_MPIEXEC}|--allow-run-as-root|--oversubscribe|-n|3" ${extra}
        -P ${_t}/run_stock.cmake)
    set_tests_properties(lammps_${name} PROPERTIES LABELS lammps TIMEOUT 300
      FIXTURES_SETUP lammps_${name})
    add_test(NAME lammps_${name}_equals_1 COMMAND image_check same
      ${_out}/${base}_1/${frame} ${_out}/${name}/${frame} 0 0)
    set_tests_properties(lammps_${name}_equals_1 PROPERTIES LABELS lammps
      FIXTURES_REQUIRED "lammps_${base}_1;lammps_${name}")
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

  # Bonds (atom style full, PPPM, SHAKE): the peptide with dump image's `bond atom 0.3`, drawn
  # from LAMMPS's topology; on 1, 2 and 3 ranks the same picture (each rank draws the halves at
  # its own atoms, whatever newton_bond stores where). Without bonds the picture differs.
  osao_lammps_stock(peptide_bonds peptide/in.peptide
    "fix viz peptide osao 25 @OUT@/frames/pep.*.png size 320 240 zoom 3.5 diameter * 0.8 bond atom 0.3"
    25 "frames/pep.000000000.png|frames/pep.000000025.png" frames/pep.000000025.png)
  # Coloured by molecule (dump custom's `mol`): the peptide and each water its own colour.
  osao_lammps_stock(peptide_mol peptide/in.peptide
    "fix viz all osao 25 @OUT@/frames/pep.*.png size 320 240 zoom 2 color_by mol viridis auto"
    25 "frames/pep.000000025.png" frames/pep.000000025.png)
  osao_lammps_stock(peptide_no_bonds peptide/in.peptide
    "fix viz peptide osao 25 @OUT@/frames/pep.*.png size 320 240 zoom 3.5 diameter * 0.8" 25
    "frames/pep.000000025.png" frames/pep.000000025.png)
  osao_lammps_differs(peptide_bonds_drawn peptide_bonds peptide_no_bonds frames/pep.000000025.png)
  # On 3 ranks with one rank drawing for the node (the default) and with every rank drawing its
  # own: bonds to ghost atoms cross the hand-over as halves packed where their atoms are.
  foreach(renderers per_node every_rank)
    set(name peptide_bonds_3)
    if(renderers STREQUAL "every_rank")
      set(name peptide_bonds_3_every_rank)
    endif()
    osao_lammps_3_ranks(${name} peptide_bonds peptide/in.peptide
      "fix viz peptide osao 25 @OUT@/frames/pep.*.png size 320 240 zoom 3.5 diameter * 0.8 bond atom 0.3 renderers ${renderers}"
      25 frames/pep.000000025.png)
  endforeach()

  # Bonds of a 2-D deck (atom style bond, FENE special bonds): micelle's data file drawn by a
  # `run 0` before the deck's runs (its `velocity ... create` differs per rank count; the runs
  # keep their length: shortened, the second loses bond atoms), on 1, 2 and 3 ranks the same
  # picture.
  set(_micelle_fix
    "fix viz all osao 100 @OUT@/frames/mic.*.png size 320 320 bond atom 0.3 zoom 1.4|run 0|unfix viz")
  # Every bond of the data file is drawn: the progress line counts them (300).
  set(_micelle_bonds "step 0: 1200 particles, 300 bonds, ")
  osao_lammps_stock(micelle_bonds micelle/in.micelle "${_micelle_fix}" 1000
    "frames/mic.000000000.png" frames/mic.000000000.png "LOG_ONCE=${_micelle_bonds}")
  osao_lammps_3_ranks(micelle_bonds_3 micelle_bonds micelle/in.micelle "${_micelle_fix}" 1000
    frames/mic.000000000.png "LOG_ONCE=${_micelle_bonds}")

  # Transparency: the whole peptide deck with its water see-through by group (`opacity all
  # 0.12`, then the peptide opaque again: the last group wins) and the counter-ions by type;
  # the same picture on 2 ranks.
  osao_lammps_stock(peptide_transparent peptide/in.peptide
    "fix viz all osao 25 @OUT@/frames/pep.*.png size 320 240 zoom 2 diameter * 0.8 bond atom 0.3 opacity all 0.12 opacity peptide 1 opacity 14 0.5"
    25 "frames/pep.000000000.png|frames/pep.000000025.png" frames/pep.000000025.png
    "LOG_ONCE=step 25: 2004 particles, 1365 bonds, ")

  # Annotations: a label with the step, the time and a LAMMPS variable, the legend of
  # color_by, a scale bar, supersampled; the same picture on 2 ranks.
  osao_lammps_stock(melt_annotations melt/in.melt
    "variable twice equal 2*step|fix viz all osao 25 @OUT@/frames/m.*.png size 240 160 color_by vx coolwarm -2 2 legend yes label step_{step}_t_{time:%.3f}_v_{v_twice} scalebar 2 sigma fsaa yes"
    25 "frames/m.000000000.png|frames/m.000000025.png" frames/m.000000025.png)

  # A deck of stages split by `clear` (minimize, write_restart, clear, read_restart, run): the
  # fix line comes after a clear, which rebuilds LAMMPS's style maps. Its gaussian velocities
  # differ on 2 ranks: the ranks agree on the restart's frame.
  osao_lammps_stock(hugoniostat hugoniostat/in.hugoniostat
    "fix viz all osao 10 @OUT@/frames/hug.*.png size 160 120" 20
    "frames/hug.000000000.png|frames/hug.000000010.png|frames/hug.000000020.png"
    frames/hug.000000000.png)

  # Triclinic boxes: nemd (2-D, a prism sheared by fix deform, xy changing every step; its
  # thermostatted trajectories part on 2 ranks, so the ranks agree on the initial frame) and
  # melt tilted in all three planes by change_box; the cell's outline drawn.
  osao_lammps_stock(nemd nemd/in.nemd
    "fix viz all osao 1000 @OUT@/frames/nemd.*.png size 320 240 box yes" 3000
    "frames/nemd.000000000.png|frames/nemd.000003000.png" frames/nemd.000000000.png)
  osao_lammps_stock(melt_triclinic melt/in.melt
    "change_box all triclinic|change_box all xy final 2 xz final -1.5 yz final 1 remap units box|fix viz all osao 25 @OUT@/frames/tri.*.png size 320 240 box yes"
    50 "frames/tri.000000000.png|frames/tri.000000050.png" frames/tri.000000050.png)

  # A slice through the box: the corner toward the camera cut away, the cut face lit as a free
  # surface; the same picture on 2 ranks (each cuts its own atoms, the volume is summed after).
  osao_lammps_stock(melt_slice melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240 slice 8.4 8.4 8.4 -1 -1 -0.5" 25
    "frames/melt.000000000.png|frames/melt.000000025.png" frames/melt.000000025.png)
  osao_lammps_differs(melt_slice_cuts melt melt_slice frames/melt.000000025.png)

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

  # atom_style ellipsoid (Gay-Berne, 2-D): each frame equals on 1 and 2 ranks, and the first
  # matches the dump of the same step: every ellipsoid where its atom is, along its body axis.
  set(_shapes "shapex shapey shapez quatw quati quatj quatk")
  osao_lammps_stock(ellipse ellipse/in.ellipse.gayberne
    "fix viz all osao 100 @OUT@/frames/ell.*.png size 2048 2048 zoom 1.9 shade color ao off box no|compute shapes all property/atom ${_shapes}|dump shapes all custom 100 @OUT@/ell.dump id type x y z c_shapes[1] c_shapes[2] c_shapes[3] c_shapes[4] c_shapes[5] c_shapes[6] c_shapes[7]"
    100 "frames/ell.000000000.png|frames/ell.000000100.png|frames/ell.000000200.png"
    frames/ell.000000200.png "LOG_NOT=no atoms at step|: 0 particles|none of the")
  if(TEST lammps_ellipse_1)
    foreach(n 1 2)
      if(TEST lammps_ellipse_${n})
        add_test(NAME lammps_ellipse_${n}_oriented COMMAND ellipsoid_check
          ${_out}/ellipse_${n}/frames/ell.000000000.png ${_out}/ellipse_${n}/ell.dump)
        set_tests_properties(lammps_ellipse_${n}_oriented PROPERTIES LABELS lammps
          FIXTURES_REQUIRED lammps_ellipse_${n})
      endif()
    endforeach()
  endif()

  # Bodies, lines and triangles are drawn as spheres: one WARNING at the fix line says so.
  function(osao_lammps_warning name deck fix run frames expect)
    if(NOT EXISTS ${OSAO_LAMMPS_EXAMPLES}/${deck})
      return()
    endif()
    add_test(NAME lammps_${name}
      COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
        -DDECK=${OSAO_LAMMPS_EXAMPLES}/${deck} -DOUT=${_out}/${name} "-DFIX=${fix}" -DRUN=${run}
        "-DFRAMES=${frames}" "-DEXPECT=${expect}" -DCHECK=$<TARGET_FILE:image_check>
        -P ${_t}/run_warning.cmake)
    set_tests_properties(lammps_${name} PROPERTIES LABELS lammps TIMEOUT 300)
  endfunction()
  set(_instead "are drawn as spheres of their per-atom radius")
  osao_lammps_warning(body_drawn_as_spheres body/in.body
    "fix viz all osao 50 @OUT@/frames/body.*.png size 320 320" 50
    "frames/body.000000000.png|frames/body.000000050.png"
    "fix osao .viz.: atom_style body: bodies ${_instead}")
  # Sizes on the fix line: the warning says them, as the sizes line does (not the per-atom radius).
  osao_lammps_warning(body_sized body/in.body
    "fix viz all osao 50 @OUT@/frames/body.*.png size 320 320 adiam 1.5" 50
    "frames/body.000000000.png|frames/body.000000050.png"
    "fix osao .viz.: atom_style body: bodies are drawn as spheres of the sizes the settings give their types")
  # `opacity GROUP` whose group is deleted between runs: said, and its atoms drawn by type (the
  # group's bit passed silently to the next group made).
  osao_lammps_stock(opacity_group_deleted melt/in.melt
    "region left block INF 2.5 INF INF INF INF|group water region left|fix viz all osao 25 @OUT@/frames/o.*.png size 160 120 opacity water 0.0|run 0|group water delete"
    25 "frames/o.000000025.png" frames/o.000000025.png
    "LOG_ONCE=WARNING: fix osao .viz.: opacity: the group 'water' is gone")
  # `bond` in an atom style without bonds draws none: said (it was silent).
  osao_lammps_warning(bond_without_topology melt/in.melt
    "fix viz all osao 25 @OUT@/frames/b.*.png size 160 120 bond atom 0.3" 25
    "frames/b.000000025.png" "fix osao .viz.: .bond. draws bonds, but atom style atomic has none")
  # (Debian's lmp loses atoms of the stock line deck within 50 steps, and the tri deck's SRD
  # stops at step 2, with or without osao: run 0 and run 1.)
  osao_lammps_warning(line_drawn_as_spheres ASPHERE/line/in.line
    "fix viz all osao 50 @OUT@/frames/line.*.png size 320 320" 0
    "frames/line.000000000.png" "fix osao .viz.: atom_style line: line segments ${_instead}")
  osao_lammps_warning(tri_drawn_as_spheres ASPHERE/tri/in.tri.srd
    "fix viz all osao 1 @OUT@/frames/tri.*.png size 320 320" 1
    "frames/tri.000000000.png|frames/tri.000000001.png"
    "fix osao .viz.: atom_style tri: triangles ${_instead}")

  # Issue 14, what dump image users meet. Sphere styles: per-type sizes on the fix line replace
  # the per-atom radius (colloid: type 1 is a colloid of diameter 5 that atom style sphere
  # gives diameter 1), said once; the pictures differ from the default's.
  osao_lammps_stock(colloid colloid/in.colloid
    "fix viz all osao 100 @OUT@/frames/colloid.*.png size 400 400 zoom 2" 100
    "frames/colloid.000000000.png" frames/colloid.000000000.png)
  osao_lammps_stock(colloid_adiam colloid/in.colloid
    "fix viz all osao 100 @OUT@/frames/colloid.*.png size 400 400 zoom 2 adiam 1 5 adiam 2 1"
    100 "frames/colloid.000000000.png" frames/colloid.000000000.png
    "LOG_ONCE=fix osao .viz.: the sizes the settings give atom types 1 2 replace the per-atom radius")
  osao_lammps_differs(colloid_adiam_differs colloid colloid_adiam frames/colloid.000000000.png)
  # With osao's lines in a file of their own, the fix's notes still reach LAMMPS's log (they
  # went nowhere).
  osao_lammps_stock(colloid_adiam_log_file colloid/in.colloid
    "fix viz all osao 100 @OUT@/frames/colloid.*.png size 400 400 zoom 2 adiam 1 5 adiam 2 1 log @OUT@/osao.log"
    100 "frames/colloid.000000000.png" frames/colloid.000000000.png STEP_LOG=osao.log
    "LOG_ONCE=fix osao .viz.: the sizes the settings give atom types 1 2 replace the per-atom radius")
  # minimize: a frame every N iterations and the final state, the very steps dump image writes.
  osao_lammps_stock(min min/in.min
    "fix viz all osao 50 @OUT@/frames/min.*.png size 200 200|dump d all image 50 @OUT@/dimg.*.ppm type type"
    100 "frames/min.000000100.png|frames/min.000000150.png|frames/min.000000200.png"
    frames/min.000000150.png "SAME_STEPS=frames/min.*.png|dimg.*.ppm")
  # minimize with bonds: the held iterations (step 5, drawn from a copy) have their bonds, as
  # the set-up and final states do (they had none: the copy held no ghosts).
  osao_lammps_stock(peptide_min_bonds peptide/in.peptide
    "fix viz peptide osao 5 @OUT@/frames/pm.*.png size 320 240 zoom 3.5 diameter * 0.8 bond atom 0.3|unfix 2|minimize 0 0 10 100"
    0 "frames/pm.000000005.png|frames/pm.000000010.png" frames/pm.000000005.png)
  osao_lammps_stock(peptide_min_no_bonds peptide/in.peptide
    "fix viz peptide osao 5 @OUT@/frames/pm.*.png size 320 240 zoom 3.5 diameter * 0.8|unfix 2|minimize 0 0 10 100"
    0 "frames/pm.000000005.png|frames/pm.000000010.png" frames/pm.000000005.png)
  osao_lammps_differs(peptide_min_bonds_drawn peptide_min_bonds peptide_min_no_bonds
    frames/pm.000000005.png)
  # run 0 at a step that is not a multiple of N draws the state (dump image would not); run 0
  # again replaces that frame and its manifest line (steps 0, 25, 37: three lines).
  osao_lammps_stock(run0 melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 160 120|run 37|run 0|run 0" 0
    "frames/melt.000000025.png|frames/melt.000000037.png" frames/melt.000000037.png
    MANIFEST=frames/melt.jsonl=3)
  # run 0 after a run that ended on the same step draws the state as it is now (displaced
  # atoms), not the end of the run again; the same deck without the displacement is the control.
  osao_lammps_stock(run0_changed melt/in.melt
    "fix viz all osao 10 @OUT@/frames/m.*.png size 160 120|run 10|displace_atoms all move 3 0 0 units box"
    0 "frames/m.000000010.png" frames/m.000000010.png MANIFEST=frames/m.jsonl=2)
  osao_lammps_stock(run0_unchanged melt/in.melt
    "fix viz all osao 10 @OUT@/frames/m.*.png size 160 120|run 10" 0 "frames/m.000000010.png"
    frames/m.000000010.png)
  osao_lammps_differs(run0_changed_differs run0_unchanged run0_changed frames/m.000000010.png)
  # A dynamic group is drawn as it is at each frame (LAMMPS refused the fix on one: the way
  # osao's refusal of `dump_modify thresh` tells to take).
  osao_lammps_stock(dynamic_group melt/in.melt
    "region half block 0 8 INF INF INF INF|group hot dynamic all region half every 5|fix viz hot osao 25 @OUT@/frames/h.*.png size 160 120"
    50 "frames/h.000000000.png|frames/h.000000025.png|frames/h.000000050.png"
    frames/h.000000050.png)
  # A label's variable reads pe at a frame no thermo output asks for, from a step that is not a
  # multiple of N: the fix tells the computes in advance (LAMMPS stopped with "Energy was not
  # tallied on needed timestep").
  osao_lammps_stock(label_pe melt/in.melt
    "run 37|variable p equal pe|fix viz all osao 25 @OUT@/frames/p.*.png size 160 120 label pe_{v_p:%.3f}|thermo 1000"
    30 "frames/p.000000050.png" frames/p.000000050.png)
  # -partition 2x1: each partition its own stream, named with its number, in one directory.
  if(OSAO_LAMMPS_MPIEXEC AND EXISTS ${OSAO_LAMMPS_EXAMPLES}/melt/in.melt)
    add_test(NAME lammps_partitions
      COMMAND ${CMAKE_COMMAND} "-DLMP=$<TARGET_FILE:osao-lammps>|-partition|2x1"
        "-DLAUNCH=${_launch2}" -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt
        -DOUT=${_out}/partitions "-DFIX=fix viz all osao 25 @OUT@/frames/melt.*.png size 160 120"
        -DRUN=25 "-DFRAMES=frames/melt.p0.000000025.png|frames/melt.p1.000000025.png"
        -DCHECK=$<TARGET_FILE:image_check> -DLOG=log.lammps.1 -DMANIFEST=frames/streams.txt=2
        "-DLOG_ONCE=fix osao .viz.: partition 1 of 2 .-partition.: its own stream, named with p1"
        -P ${_t}/run_stock.cmake)
    set_tests_properties(lammps_partitions PROPERTIES LABELS lammps TIMEOUT 300)
  endif()
  # rerun: each snapshot drawn once (LAMMPS calls the fix's setup and its end_of_step for each).
  osao_lammps_stock(rerun melt/in.melt
    "dump d all atom 25 @OUT@/melt.dump|run 100|undump d|fix viz all osao 25 @OUT@/frames/r.*.png size 160 120|rerun @OUT@/melt.dump first 25 last 75 every 25 dump x y z"
    0 "frames/r.000000025.png|frames/r.000000050.png|frames/r.000000075.png"
    frames/r.000000050.png "LOG_ONCE=fix osao .viz.: step 50: ")
  # rerun after a run 0: still only the snapshots at multiples of N (not every one, as when its
  # set-ups were taken for run 0s).
  osao_lammps_stock(rerun_after_run0 melt/in.melt
    "dump d all atom 25 @OUT@/melt.dump|run 100|undump d|fix viz all osao 50 @OUT@/frames/s.*.png size 160 120|run 0|rerun @OUT@/melt.dump dump x y z"
    0 "frames/s.000000000.png|frames/s.000000050.png|frames/s.000000100.png"
    frames/s.000000050.png MANIFEST=frames/s.jsonl=3)
  # dump image's keywords: ssao (one line), element, pad, the colour range from the first frame.
  osao_lammps_stock(melt_dump_image_words melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 160 120 ssao yes 4539 0.6 element Cu pad 4"
    25 "frames/melt.0000.png|frames/melt.0025.png" frames/melt.0025.png
    "LOG_ONCE=fix osao .viz.: ssao yes: osao's object-space ambient occlusion")
  osao_lammps_stock(melt_pe_auto melt/in.melt
    "compute pe all pe/atom|fix viz all osao 25 @OUT@/frames/pe.*.png size 320 240 color_by c_pe coolwarm auto"
    50 "frames/pe.000000000.png|frames/pe.000000050.png" frames/pe.000000050.png
    "LOG_ONCE=fix osao .viz.: step 25: color_by c_pe auto: range -?[0-9.]+ .. -?[0-9.]+ .1st to 99th percentile. all values -?[0-9.]+ .. -?[0-9.]+., kept for the run")
  # A rank without atoms (all of them in one corner of the box, any split of 2 ranks leaves one
  # rank none): pe/atom under `newton on` and count() communicate inside, so the empty rank must
  # invoke them too, or the run waits forever at the first frame.
  set(_corner "region keep block INF 8.3 INF 8.3 INF 8.3 units box side out|delete_atoms region keep")
  osao_lammps_stock(melt_empty_rank_pe melt/in.melt
    "${_corner}|compute pe all pe/atom|fix viz all osao 25 @OUT@/frames/pe.*.png size 160 120 color_by c_pe coolwarm auto"
    25 "frames/pe.000000000.png|frames/pe.000000025.png" frames/pe.000000025.png)
  osao_lammps_stock(melt_empty_rank_v melt/in.melt
    "${_corner}|variable q atom x+0*count(all)|fix viz all osao 25 @OUT@/frames/q.*.png size 160 120 color_by v_q viridis auto"
    25 "frames/q.000000000.png|frames/q.000000025.png" frames/q.000000025.png)
  # A LAMMPS ERROR mid-run (fix halt's `error hard`): the frames before it and the movie are
  # in place, on 1 and 2 ranks; the GL passes (as a GPU draws), so that the last frame is on the
  # GPU when LAMMPS ends MPI.
  find_program(_ffmpeg ffmpeg)
  if(_ffmpeg)
    foreach(n 1 2)
      set(launch "")
      if(n GREATER 1)
        set(launch "-DLAUNCH=${_launch2}")
      endif()
      add_test(NAME lammps_midrun_error_${n}
        COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
          -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt -DOUT=${_out}/midrun_error_${n} ${launch}
          -P ${_t}/run_midrun_error.cmake)
      set_tests_properties(lammps_midrun_error_${n} PROPERTIES LABELS lammps TIMEOUT 120
        ENVIRONMENT OSAO_CPU_PASSES=no)
    endforeach()
    # SIGTERM mid-run (a walltime): the movie in place and no lock (run_sigterm.cmake).
    add_test(NAME lammps_sigterm
      COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
        -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt -DOUT=${_out}/sigterm -P ${_t}/run_sigterm.cmake)
    set_tests_properties(lammps_sigterm PROPERTIES LABELS lammps TIMEOUT 120)
  endif()
  # One atom far off the others' values: the range is the others' (1st to 99th percentile), not
  # 0 .. 1000, so the picture is not all the map's darkest colour.
  osao_lammps_stock(melt_auto_outlier melt/in.melt
    "variable q atom x+(id==1)*1000|fix viz all osao 25 @OUT@/frames/q.*.png size 160 120 color_by v_q viridis auto"
    25 "frames/q.000000000.png" frames/q.000000000.png
    "LOG_ONCE=color_by v_q auto: range [0-9.e+-]+ .. 1[0-9][.][0-9]+ .1st to 99th percentile. all values [0-9.e+-]+ .. 1000")
  osao_lammps_stock(melt_amap melt/in.melt
    "compute pe all pe/atom|fix viz all osao 25 @OUT@/frames/pe.*.png size 320 240 color_by c_pe coolwarm 0 1 amap min max cf 0.0 2 min blue max red"
    25 "frames/pe.000000025.png" frames/pe.000000025.png
    "LOG_ONCE=color_by c_pe auto: range")
  # An empty group: osao's warning, once (the picture has the box only), not a second of the fix.
  osao_lammps_stock(melt_empty_group melt/in.melt
    "region far block 100 101 100 101 100 101|group nobody region far|fix viz nobody osao 25 @OUT@/frames/melt.*.png size 160 120 box yes"
    50 "frames/melt.000000050.png" frames/melt.000000050.png
    "LOG_ONCE=WARNING: fix osao .viz.: step 0: none of the 4000 particles is drawn: the mask"
    "LOG_NOT=has no atoms")

  # Steps rendered again (reset_timestep 0, then the same steps): replaced, not listed twice.
  osao_lammps_stock(melt_again melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 160 120|run 50|reset_timestep 0" 50
    "frames/melt.000000000.png|frames/melt.000000050.png" frames/melt.000000050.png
    MANIFEST=frames/melt.jsonl=3)
  # Two fixes in one directory: two streams, a manifest each.
  osao_lammps_stock(melt_two melt/in.melt
    "fix a all osao 25 @OUT@/frames/melt.*.png size 160 120|fix b all osao 50 @OUT@/frames/side.*.png size 160 120 view 90 0"
    50 "frames/melt.000000025.png|frames/side.000000050.png"
    frames/side.000000050.png MANIFEST=frames/melt.jsonl=3)
  # `log none` on the fix line: frames, and no line of the fix's (it had been the fix's own
  # default, meaning "through LAMMPS's log"; that is `log host` now).
  osao_lammps_stock(melt_log_none melt/in.melt
    "fix viz all osao 25 @OUT@/frames/melt.*.png size 160 120 log none" 50
    "frames/melt.000000025.png|frames/melt.000000050.png" frames/melt.000000050.png QUIET=1)

  if(EXISTS ${OSAO_LAMMPS_EXAMPLES}/melt/in.melt)
    # melt (or the deck after `expect`) with a bad fix line: LAMMPS must stop there with an
    # ERROR matching `expect`, said once.
    function(osao_lammps_error name fix expect)
      set(deck melt/in.melt)
      if(ARGN)
        list(GET ARGN 0 deck)
      endif()
      add_test(NAME lammps_${name}
        COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
          -DDECK=${OSAO_LAMMPS_EXAMPLES}/${deck} -DOUT=${_out}/${name} "-DFIX=${fix}"
          "-DEXPECT=${expect}" ${_stream_left} -P ${_t}/run_error.cmake)
      set_tests_properties(lammps_${name} PROPERTIES LABELS lammps TIMEOUT 120)
    endfunction()
    set(_stream_left "")    # -DSTREAM_LEFT=1 would allow a stream to stay (run_error.cmake)
    foreach(case "c_nope|no compute 'nope'" "q|this atom style has no charge"
                 "mol|this atom style has no molecule IDs"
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
        "fix osao .viz.: color_by ${quantity_re}: ${expect}")
    endforeach()
    osao_lammps_error(triclinic_ao_periodic
      "change_box all triclinic|fix viz all osao 25 @OUT@/f.*.png ao_periodic yes"
      "fix osao .viz.: `ao_periodic yes` cannot wrap the density volume of a triclinic box")
    # Labels: a format that is not one number's conversion, at the fix line; a variable that
    # does not exist, at the run's set-up (variables may come after the fix line).
    osao_lammps_error(label_format "fix viz all osao 25 @OUT@/f.*.png label t_{time:%s}"
      "fix osao .viz.: keyword 'label': the format '%s' is not one printf conversion of a number")
    osao_lammps_error(label_variable "fix viz all osao 25 @OUT@/f.*.png label T_{v_nope}"
      "fix osao .viz.: a label shows {v_nope}, but there is no variable nope")
    # Non-ASCII on the fix line: LAMMPS (2021) drops each character's first byte before the fix
    # reads it; said so at the fix line, not drawn as boxes.
    osao_lammps_error(label_not_utf8 "fix viz all osao 25 @OUT@/f.*.png label 5_Å"
      "fix osao .viz.: keyword 'label': the text is not UTF-8 .byte 0x85 after '5_'.: LAMMPS alters")
    # The same pattern in a second fix: refused at its fix line, naming the first (whose empty
    # stream is taken back at MPI_Finalize, which LAMMPS's ERROR calls without finalizing it).
    osao_lammps_error(same_pattern
      "fix a all osao 25 @OUT@/f.*.png|fix b all osao 50 @OUT@/f.*.png"
      "fix osao .b.: keyword 'output': the manifest [^ ]*/f.jsonl of the stream [^ ]*/f.[*].png is written by the stream [^ ]*/f.[*].png of process [0-9]+ .osao-lammps., this process: another stream of it, still open, writes that pattern")
    # color_by a fix that makes its values at the end of a step but is defined after this fix:
    # read half made (ave/atom's sums before its division), so refused at the run's set-up.
    osao_lammps_error(color_by_fix_after
      "fix viz all osao 10 @OUT@/f.*.png color_by f_avg coolwarm auto|fix avg all ave/atom 1 10 10 vx"
      "fix osao .viz.: color_by f_avg: fix avg makes its per-atom values at the end of each step, after this fix")
    # `log FILE` naming LAMMPS's log file: refused at the fix line; a dump's file (defined
    # before the fix or after it): at the run's set-up, when the dump has opened it, and no
    # line of osao's goes into the dump (they went between its snapshots).
    osao_lammps_error(log_is_lammps_log "fix viz all osao 25 @OUT@/f.*.png log @OUT@/log.lammps"
      "fix osao .viz.: keyword 'log': the log '[^']*/log.lammps' is LAMMPS's log file")
    foreach(order before after)
      if(order STREQUAL before)
        set(fix "dump d all atom 25 @OUT@/melt.dump|fix viz all osao 25 @OUT@/f.*.png size 64 48 log @OUT@/melt.dump")
      else()
        set(fix "fix viz all osao 25 @OUT@/f.*.png size 64 48 log melt.dump|dump d all atom 25 melt.dump")
      endif()
      add_test(NAME lammps_log_is_a_dump_${order}
        COMMAND ${CMAKE_COMMAND} -DLMP=$<TARGET_FILE:osao-lammps>
          -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt -DOUT=${_out}/log_is_a_dump_${order}
          "-DFIX=${fix}"
          "-DEXPECT=fix osao .viz.: keyword 'log': the log '[^']*melt.dump' is a file LAMMPS has open"
          -P ${_t}/run_log_clash.cmake)
      set_tests_properties(lammps_log_is_a_dump_${order} PROPERTIES LABELS lammps TIMEOUT 120)
    endforeach()
    osao_lammps_error(deck_error
      "fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240 zom 2"
      "fix osao .viz.: unknown keyword 'zom' at the fix line. did you mean 'zoom'")
    osao_lammps_error(output_not_writable
      "fix viz all osao 25 @OUT@/not_a_directory/frames/melt.*.png"
      "fix osao .viz.: cannot create the output directory")
    # `deck FILE`: only a regular file of at most 1 MB is read, with the system's reason when
    # it cannot be (a FIFO must not hang the open, /dev/zero must not exhaust memory).
    osao_lammps_error(deck_missing "fix viz all osao 25 @OUT@/f.*.png deck @OUT@/nope.deck"
      "fix osao .viz.: cannot read the deck '[^']*/nope.deck': No such file or directory")
    osao_lammps_error(deck_directory "fix viz all osao 25 @OUT@/f.*.png deck @OUT@"
      "fix osao .viz.: the deck '[^']*' is a directory, not a regular file")
    osao_lammps_error(deck_fifo "fix viz all osao 25 @OUT@/f.*.png deck @OUT@/fifo.deck"
      "fix osao .viz.: the deck '[^']*/fifo.deck' is a FIFO .named pipe., not a regular file")
    osao_lammps_error(deck_huge "fix viz all osao 25 @OUT@/f.*.png deck @OUT@/huge.deck"
      "fix osao .viz.: the deck '[^']*/huge.deck' is 1073741824 bytes. at most 1048576 are accepted")
    osao_lammps_error(deck_dev_zero "fix viz all osao 25 @OUT@/f.*.png deck /dev/zero"
      "fix osao .viz.: the deck '/dev/zero' is a character device, not a regular file")
    # A value that would start a line of its own (LAMMPS's triple quotes span lines), and a
    # column past INT_MAX (once an uncaught std::out_of_range that ended LAMMPS).
    osao_lammps_error(value_with_line_break
      "fix viz all osao 25 @OUT@/f.*.png zoom \"\"\"2|output /tmp/x.*.png\"\"\""
      "fix osao .viz.: the fix-line value '2.output /tmp/x.*.png' holds a control character .byte 10.")
    osao_lammps_error(color_by_huge_column
      "compute pe all pe/atom|fix viz all osao 25 @OUT@/f.*.png color_by c_pe[99999999999] grey 0 1"
      "fix osao .viz.: color_by c_pe.99999999999.: no column .99999999999. .too large.")
    # Clashes and dump image keywords osao cannot honour, refused at the fix line.
    osao_lammps_error(opacity_no_group "fix viz all osao 25 @OUT@/f.*.png opacity water 0.2"
      "fix osao .viz.: opacity: there is no group 'water'")
    osao_lammps_error(opacity_range "fix viz all osao 25 @OUT@/f.*.png opacity all 2"
      "fix osao .viz.: 'opacity all': the opacity must be a number from 0")
    osao_lammps_error(clash_every "fix viz all osao 25 @OUT@/f.*.png every 10"
      "fix osao .viz.: .every 10. .on the fix line or in its deck file. clashes with N = 25")
    osao_lammps_error(clash_type "fix viz all osao 25 @OUT@/f.*.png adiam 9 2"
      "fix osao .viz.: keyword 'adiam' at the fix line names atom type 9, but this run has 1 atom type")
    osao_lammps_error(clash_view_2d "fix viz all osao 50 @OUT@/f.*.png view 60 30"
      "fix osao .viz.: .view 60 30. on a 2-D run" crack/in.crack)
    osao_lammps_error(hex_colour_cut "fix viz all osao 25 @OUT@/f.*.png color 1 #ff0000"
      "fix osao .viz.: keyword 'color' needs a colour after it .an unquoted #rrggbb starts a comment")
    # A ${X} that LAMMPS left alone in quotes is not taken from the environment by osao.
    osao_lammps_error(fix_line_environment "fix viz all osao 25 @OUT@/f.*.png output '\${HOME}/x.*.png'"
      "fix osao .viz.: the fix-line value '..HOME./x...png' holds '..', which osao would replace from the environment")
    osao_lammps_error(bond_no_width "fix viz all osao 25 @OUT@/f.*.png bond atom"
      "fix osao .viz.: keyword 'bond atom' needs a width after it")
    osao_lammps_error(amap_alone "fix viz all osao 25 @OUT@/f.*.png amap min max cf 0.0 2 min blue max red"
      "fix osao .viz.: 'amap' sets the range of color_by: add color_by Q MAP MIN MAX")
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
  target_include_directories(plugin_host BEFORE PRIVATE ${_plugin_dir} ${_lammps_fmt})
  target_link_libraries(plugin_host PRIVATE LAMMPS::lammps MPI::MPI_CXX ${CMAKE_DL_LIBS})
  add_test(NAME lammps_plugin
    COMMAND ${CMAKE_COMMAND} "-DLMP=$<TARGET_FILE:plugin_host>|$<TARGET_FILE:osaoplugin>"
      -DDECK=${OSAO_LAMMPS_EXAMPLES}/melt/in.melt -DOUT=${_out}/plugin
      "-DFIX=fix viz all osao 25 @OUT@/frames/melt.*.png size 320 240" -DRUN=25
      "-DFRAMES=frames/melt.000000000.png|frames/melt.000000025.png"
      -DCHECK=$<TARGET_FILE:image_check> -P ${_t}/run_stock.cmake)
  set_tests_properties(lammps_plugin PROPERTIES LABELS lammps TIMEOUT 300)
endif()

# What a LAMMPS built from its source needs beside its installed headers (lammps_headers.cmake),
# on made-up trees: each case either sets what it should or stops with the message that says
# what to pass.
if(OSAO_BUILD_TESTS)
  foreach(case "no_fmt" "whole_fmt" "base_from_source" "plugin_header"
      "base_missing|includes base.h, but not base.h .*pass -D LAMMPS_SOURCE_DIR=DIR"
      "other_version|is LAMMPS \"29 Sep 2021\" .20210929., but the LAMMPS of LAMMPS_DIR=[^ ]* is 20240829"
      "not_a_source|LAMMPS_SOURCE_DIR=[^ ]* has no src/version.h"
      "plugin_header_missing|holds neither src/lammpsplugin.h nor src/PLUGIN/lammpsplugin.h")
    string(REPLACE "|" ";" parts "${case}")
    list(GET parts 0 name)
    add_test(NAME lammps_headers_${name}
      COMMAND ${CMAKE_COMMAND} -DCASE=${name} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test-output/headers_${name}
        -P ${PROJECT_SOURCE_DIR}/tests/lammps/lammps_headers.cmake)
    set_tests_properties(lammps_headers_${name} PROPERTIES LABELS lammps)
    list(LENGTH parts n)
    if(n GREATER 1)
      list(GET parts 1 message)
      string(REPLACE " " "[ \n]+" message "${message}")    # CMake wraps the message's lines
      set_tests_properties(lammps_headers_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${message}")
    endif()
  endforeach()
endif()

# The headline example, small and short, on 2 ranks: it runs and renders.
if(OSAO_BUILD_TESTS AND OSAO_LAMMPS_MPIEXEC)
  add_test(NAME lammps_argon_slab
    COMMAND ${OSAO_LAMMPS_MPIEXEC} --allow-run-as-root --oversubscribe -n 2
      $<TARGET_FILE:osao-lammps> -in ${PROJECT_SOURCE_DIR}/examples/lammps/in.argon_slab
      -var steps 100 -var every 50 -var out ${CMAKE_CURRENT_BINARY_DIR}/test-output/argon
      -log none)
  set_tests_properties(lammps_argon_slab PROPERTIES LABELS lammps TIMEOUT 300
    PASS_REGULAR_EXPRESSION "fix osao .viz.: step 100: [0-9]+ particles, ms volume [0-9.]+"
    FAIL_REGULAR_EXPRESSION "ERROR|WARNING: fix osao")
endif()

# osao-imd against LAMMPS's own fix imd (tests/lammps/imd.sh says what each mode checks); the
# live modes run Debian's plain lmp where it is installed.
if(OSAO_BUILD_TESTS)
  find_program(OSAO_PLAIN_LMP NAMES lmp lmp_serial)
  set(_lmp $<TARGET_FILE:osao-lammps>)
  if(OSAO_PLAIN_LMP)
    set(_lmp ${OSAO_PLAIN_LMP})
  endif()
  foreach(mode match live ctrl-c)
    add_test(NAME lammps_imd_${mode}
      COMMAND ${PROJECT_SOURCE_DIR}/tests/lammps/imd.sh ${mode} $<TARGET_FILE:osao-imd>
        $<TARGET_FILE:osao-lammps> ${_lmp} ${CMAKE_CURRENT_BINARY_DIR}/test-output/imd_${mode})
    set_tests_properties(lammps_imd_${mode} PROPERTIES LABELS lammps TIMEOUT 300)
  endforeach()
endif()
