find_package(GTest REQUIRED)

# The one picture comparison (a tolerance, and a diff image and report on failure) that every
# image test uses, the gtest executables and image_check alike.
# PNG through libpng, not OpenImageIO: without OpenImageIO's ~260 libraries these tests and
# tools travel to a GPU machine in bench/gpu.sh's bundle.
find_package(PNG REQUIRED)
add_library(osao_image_compare STATIC image_compare.cpp)
target_link_libraries(osao_image_compare PUBLIC PNG::PNG)
target_include_directories(osao_image_compare PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# Compares and checks frames written by the MPI and LAMMPS tests.
add_executable(image_check image_check.cpp)
target_link_libraries(image_check PRIVATE osao_image_compare)
# Compares a LAMMPS ellipsoid run's picture with its dump (adaptor/lammps/CMakeLists.txt).
add_executable(ellipsoid_check ellipsoid_check.cpp)
target_link_libraries(ellipsoid_check PRIVATE osao_image_compare)
include(GoogleTest)

# One executable per label, so `ctest -L gl` runs the GL tests in one process (one context).
function(osao_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE osao_tools osao_adaptor osao_render GTest::gtest
    GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/bench ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    OSAO_RENDER_TOOL="$<TARGET_FILE:osao-render>"
    OSAO_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output")
  # The tests that run osao-render (OSAO_RENDER_TOOL) need it built first.
  add_dependencies(${name} osao-render)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  target_link_libraries(${name} PRIVATE osao_image_compare)  # picture comparisons (test_util.h)
  # The module for formats other than PNG, which image_io.cpp loads when a test writes one: a
  # utility dependency of the static osao_render does not reach the executables that link it.
  add_dependencies(${name} osao_oiio)
endfunction()

osao_test(unit_tests unit test_particle_file.cpp test_md_files.cpp test_settings.cpp test_camera.cpp test_deck.cpp
  test_volume.cpp test_pyramid.cpp test_occlusion.cpp test_image_compare.cpp test_contact.cpp)
target_compile_definitions(unit_tests PRIVATE OSAO_HOSTILE_DECKS="${CMAKE_CURRENT_SOURCE_DIR}/decks/hostile"
  OSAO_MD_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/md/write_md_files.py"
  OSAO_MD_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/md")
osao_test(imd_tests unit test_imd.cpp test_imd_tool.cpp test_lammps_data.cpp)
target_link_libraries(imd_tests PRIVATE osao_plain_tools)
# test_imd_tool.cpp runs osao-imd against a scripted server.
target_compile_definitions(imd_tests PRIVATE OSAO_IMD_TOOL="$<TARGET_FILE:osao-imd>")
add_dependencies(imd_tests osao-imd)
osao_test(gl_tests gl test_render.cpp test_image_io.cpp test_tool.cpp test_ambient.cpp
  test_cones.cpp test_ellipsoid.cpp test_read_back_gl.cpp test_bonds.cpp
  test_antialias.cpp test_annotations.cpp test_transparency.cpp test_egl_device.cpp)
target_compile_definitions(gl_tests PRIVATE OSAO_GOLDEN="${CMAKE_CURRENT_SOURCE_DIR}/golden")

osao_test(adaptor_tests adaptor test_api.cpp test_bad_particles.cpp test_faults.cpp
  test_stream.cpp test_run.cpp test_read_back.cpp)
target_link_libraries(adaptor_tests PRIVATE OpenImageIO::OpenImageIO)  # EXR read back (float)
# A C host as a simulation is one (a limit on threads, a closed pipe, an exit without
# osao_finalize: test_faults.cpp runs it as a process of its own).
add_executable(plain_host plain_host.c)
target_link_libraries(plain_host PRIVATE osao::osao)
set_target_properties(plain_host PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_definitions(adaptor_tests PRIVATE OSAO_PLAIN_HOST="$<TARGET_FILE:plain_host>")
add_dependencies(adaptor_tests plain_host)
# EXR, TIFF and JPEG read back through OpenImageIO: its own label, so that `ctest -L gl` runs
# without it (bench/gpu.sh's bundle does not carry it).
osao_test(oiio_tests oiio test_formats.cpp)
target_link_libraries(oiio_tests PRIVATE OpenImageIO::OpenImageIO)
if(TARGET md_argon)
  # The faults tests run the MD example as a simulation a user runs.
  target_compile_definitions(adaptor_tests PRIVATE OSAO_MD_ARGON="$<TARGET_FILE:md_argon>")
  add_dependencies(adaptor_tests md_argon)  # built with the test executable, as osao-render is
endif()
# The C ABI (status values, struct layouts, signatures) pinned, compiled as C against libosao.
# Frames drawn short of memory return, failed or drawn: none ends the process. Not under
# AddressSanitizer, whose allocator ends the process on a request it cannot meet.
if(NOT OSAO_SANITIZE)
  add_executable(out_of_memory out_of_memory.cpp)
  target_link_libraries(out_of_memory PRIVATE osao)
  add_test(NAME out_of_memory COMMAND out_of_memory ${CMAKE_CURRENT_BINARY_DIR}/out_of_memory_frames)
  set_tests_properties(out_of_memory PROPERTIES LABELS adaptor TIMEOUT 300)
endif()
add_executable(abi_test abi_test.c)
target_link_libraries(abi_test PRIVATE osao::osao)
set_target_properties(abi_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(abi_test PRIVATE -Werror=incompatible-pointer-types)
add_test(NAME abi COMMAND abi_test)
set_tests_properties(abi PROPERTIES LABELS adaptor)
# No include from a lower layer into a higher one (docs/design.md, "Layers").
add_test(NAME layers COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layers)
set_tests_properties(layers PROPERTIES LABELS unit)

# The README's pictures are drawn again from the stock decks as the README says (into the build),
# and must be the ones committed: a change that alters them (a colour map's scale once did, with
# every other test passing) fails here until they are drawn again, looked at and committed.
if(TARGET osao-lammps AND EXISTS /usr/share/lammps/examples/peptide)
  set(_readme ${CMAKE_CURRENT_BINARY_DIR}/test-output/readme_images)
  add_test(NAME readme_images COMMAND sh -c "\
    BUILD=${PROJECT_BINARY_DIR} IMAGES=${_readme}/images WORK=${_readme}/work \
      ${PROJECT_SOURCE_DIR}/scripts/readme-images || exit 1; \
    for f in pour_ao peptide_bonds peptide_transparent; do \
      $<TARGET_FILE:image_check> same ${PROJECT_SOURCE_DIR}/docs/images/$f.png \
        ${_readme}/images/$f.png 16 200 || { echo \"docs/images/$f.png is not \
what this build draws: run scripts/readme-images, look at the pictures, commit them\"; \
        exit 1; }; \
    done")
  set_tests_properties(readme_images PROPERTIES LABELS lammps TIMEOUT 300)
endif()

# The header-only C++ wrapper, linked as a simulation links it: libosao only.
add_executable(cpp_wrapper_tests test_cpp_wrapper.cpp)
target_link_libraries(cpp_wrapper_tests PRIVATE osao::osao GTest::gtest GTest::gtest_main)
gtest_discover_tests(cpp_wrapper_tests PROPERTIES LABELS adaptor DISCOVERY_TIMEOUT 60)

find_program(OSAO_LMP lmp)
if(OSAO_LMP)
  osao_test(image_tests image test_dump_image.cpp)
  target_compile_definitions(image_tests PRIVATE OSAO_LMP="${OSAO_LMP}")
  if(TARGET osao-lammps)  # the fix's own pictures of stock decks (framing, triclinic)
    target_compile_definitions(image_tests PRIVATE OSAO_LAMMPS="$<TARGET_FILE:osao-lammps>")
    add_dependencies(image_tests osao-lammps)
  endif()
  # Binary dumps that lmp writes, against its text dumps of the same run.
  osao_test(lammps_dump_tests lammps test_lammps_binary_dump.cpp)
  target_compile_definitions(lammps_dump_tests PRIVATE OSAO_LMP="${OSAO_LMP}")
else()
  message(WARNING "lmp (Debian package lammps) not found: the dump image comparison is not built")
endif()

# The installed package works for a simulation code: install into a scratch prefix, then
# configure and build a consumer that calls find_package(osao) and renders a frame.
add_test(NAME package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    "-DPYTHON=$<$<TARGET_EXISTS:osao_python>:${Python3_EXECUTABLE}>"
    "-DPYTHON_DIR=$<$<TARGET_EXISTS:osao_python>:${OSAO_PYTHON_INSTALL_DIR}>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(package_consumer PROPERTIES LABELS unit)
# The same consumer against the build tree's package (osao_DIR=build), nothing installed.
add_test(NAME package_consumer_build_tree
  COMMAND ${CMAKE_COMMAND} -DMODE=build
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_build_tree
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(package_consumer_build_tree PROPERTIES LABELS unit)

# MPI: the picture and the volume from 2, 3 and 4 ranks equal those from one rank.
find_program(OSAO_MPIEXEC NAMES mpiexec mpirun)
if(OSAO_MPIEXEC)
  add_executable(mpi_render mpi_render.cpp)
  target_link_libraries(mpi_render PRIVATE osao_adaptor osao_render MPI::MPI_C)
  set(OSAO_MPI_OUT ${CMAKE_CURRENT_BINARY_DIR}/output/mpi)
  # Open MPI refuses root and more ranks than cores unless told.
  set(OSAO_MPI_FLAGS --allow-run-as-root --oversubscribe)
  if(TARGET lammps_dump_tests)  # a binary dump of two ranks' chunks
    target_compile_definitions(lammps_dump_tests PRIVATE OSAO_MPIEXEC="${OSAO_MPIEXEC}")
  endif()
  # "RANKS MODE [RENDERERS]": RENDERERS the deck's `renderers` (left out: its default, one rank
  # drawing for its node); the stages that fail on rank 2 need rank 2 to draw.
  set(cases "1 slabs" "2 slabs" "3 slabs" "4 slabs" "4 empty" "4 one" "3 subbox"
    "4 fail-context every_rank" "4 fail-volume every_rank" "4 fail-draw" "4 fail-renderer"
    "3 vanish" "3 bad" "2 mixed" "4 mixed" "3 nulldeck" "2 deferred" "1 fsaa" "3 fsaa" "4 noegl"
    "2 slabs every_rank" "3 slabs every_rank" "4 slabs every_rank" "4 empty every_rank"
    "4 mixed every_rank" "3 slabs per_gpu" "3 fsaa every_rank" "2 deferred every_rank"
    "3 bad every_rank" "1 transparent" "3 transparent" "2 tmixed" "3 tmixed"
    "3 transparent every_rank" "3 tmixed every_rank" "4 fail-transparency"
    "4 fail-transparency every_rank" "1 contact" "3 contact" "3 cmixed" "3 contact every_rank"
    "2 cmixed every_rank" "3 cmixed every_rank" "1 gcontact" "3 gcontact every_rank" "1 finalized" "3 finalized" "3 finalized every_rank" "3 fail-intermittent" "4 fail-hand_over" "2 fail-second_view" "3 refused" "1 sizes"
    "3 sizes" "4 sizes every_rank" "1 overlays" "3 overlays" "3 overlays every_rank"
    "1 tcontact" "3 tcontact" "3 tcmixed" "3 tcontact every_rank" "1 tgcontact"
    "3 tgcontact every_rank")
  foreach(case ${cases})
    separate_arguments(parts UNIX_COMMAND "${case}")
    list(GET parts 0 ranks)
    list(GET parts 1 mode)
    set(renderers "")
    set(name ${ranks}_${mode})
    list(LENGTH parts n)
    if(n GREATER 2)
      list(GET parts 2 renderers)
      set(name ${name}_${renderers})
    endif()
    add_test(NAME mpi_render_${name}
      COMMAND ${OSAO_MPIEXEC} ${OSAO_MPI_FLAGS} -n ${ranks} $<TARGET_FILE:mpi_render>
        ${OSAO_MPI_OUT}/${name} ${mode} ${renderers})
    set_tests_properties(mpi_render_${name} PROPERTIES LABELS mpi TIMEOUT 120
      FIXTURES_SETUP mpi_${name})
    if(NOT ranks EQUAL 1 AND mode MATCHES "^(slabs|empty|one|mixed|noegl)$")
      # Tolerance: the reduced volume equals the serial one to float rounding (a few ulps),
      # which can move an 8-bit colour by one unit where a value sits on a rounding edge
      # (measured: no pixel differs at all).
      add_test(NAME mpi_image_${name}
        COMMAND image_check same ${OSAO_MPI_OUT}/1_slabs/f.000000000.png
          ${OSAO_MPI_OUT}/${name}/f.000000000.png 1 5)
      set_tests_properties(mpi_image_${name} PROPERTIES LABELS mpi
        FIXTURES_REQUIRED "mpi_1_slabs;mpi_${name}")
    endif()
  endforeach()
  # One rank drawing for the node and every rank drawing its own give the same bytes (measured:
  # equal to the serial picture too, above).
  foreach(mode slabs mixed)
    add_test(NAME mpi_image_4_${mode}_renderers COMMAND image_check same
      ${OSAO_MPI_OUT}/4_${mode}/f.000000000.png ${OSAO_MPI_OUT}/4_${mode}_every_rank/f.000000000.png
      0 0)
    set_tests_properties(mpi_image_4_${mode}_renderers PROPERTIES LABELS mpi
      FIXTURES_REQUIRED "mpi_4_${mode};mpi_4_${mode}_every_rank")
  endforeach()
  # mpi_image_CASE: CASE's picture is the 1-rank run REFERENCE's (a channel may differ by 1 in at
  # most 5 pixels: the reduced volume's float rounding).
  function(osao_mpi_same_as reference)
    foreach(case ${ARGN})
      add_test(NAME mpi_image_${case}
        COMMAND image_check same ${OSAO_MPI_OUT}/${reference}/f.000000000.png
          ${OSAO_MPI_OUT}/${case}/f.000000000.png 1 5)
      set_tests_properties(mpi_image_${case} PROPERTIES LABELS mpi
        FIXTURES_REQUIRED "mpi_${reference};mpi_${case}")
    endforeach()
  endfunction()
  # Supersampled pictures are averaged after compositing: 3 ranks give 1 rank's.
  osao_mpi_same_as(1_fsaa 3_fsaa 3_fsaa_every_rank)
  # Transparent spheres are blended after compositing from integer sums: any ranks, any split,
  # one renderer for all or every rank its own.
  osao_mpi_same_as(1_transparent 3_transparent 2_tmixed 3_tmixed 3_transparent_every_rank
    3_tmixed_every_rank)
  # The contact term's neighbours on other ranks come in the halo exchange: any ranks, any split.
  osao_mpi_same_as(1_contact 3_contact 3_cmixed 3_contact_every_rank 2_cmixed_every_rank
    3_cmixed_every_rank)
  osao_mpi_same_as(1_gcontact 3_gcontact_every_rank)  # the GPU's grid, other ranks' spheres in it
  # See-through spheres in the contact term, as occluders and shaded: other ranks' come in the
  # halo exchange with their opacity.
  osao_mpi_same_as(1_tcontact 3_tcontact 3_tcmixed 3_tcontact_every_rank)
  osao_mpi_same_as(1_tgcontact 3_tgcontact_every_rank)
  # Spheres of several sizes: the mean radius (the volume's grid) is summed exactly over every
  # particle, the same on any ranks.
  osao_mpi_same_as(1_sizes 3_sizes 4_sizes_every_rank)
  # The overlays' room that `zoom box` leaves is found alike on every rank that draws.
  osao_mpi_same_as(1_overlays 3_overlays 3_overlays_every_rank)
  # The frame left on the GPU when MPI_Finalize came first: composited there, as at osao_finalize.
  osao_mpi_same_as(1_finalized 3_finalized 3_finalized_every_rank)
  # Every way of compositing equals a serial merge, pixel for pixel.
  add_executable(mpi_composite mpi_composite.cpp)
  target_link_libraries(mpi_composite PRIVATE osao_adaptor osao_render MPI::MPI_C)
  foreach(ranks 2 3 4)
    add_test(NAME mpi_composite_${ranks}
      COMMAND ${OSAO_MPIEXEC} ${OSAO_MPI_FLAGS} -n ${ranks} $<TARGET_FILE:mpi_composite>)
    set_tests_properties(mpi_composite_${ranks} PROPERTIES LABELS mpi TIMEOUT 120)
  endforeach()
  # The hand-over of `renderers per_node`: the records in rank order, a renderer without room.
  add_executable(mpi_hand_over mpi_hand_over.cpp)
  target_link_libraries(mpi_hand_over PRIVATE osao_adaptor osao_render MPI::MPI_C)
  foreach(ranks 1 3)
    add_test(NAME mpi_hand_over_${ranks}
      COMMAND ${OSAO_MPIEXEC} ${OSAO_MPI_FLAGS} -n ${ranks} $<TARGET_FILE:mpi_hand_over>)
    set_tests_properties(mpi_hand_over_${ranks} PROPERTIES LABELS mpi TIMEOUT 120)
  endforeach()
  # What the ctest-only MPI tests run: `cmake --build build --target mpi_tests`, `ctest -L mpi`.
  add_custom_target(mpi_tests)
  add_dependencies(mpi_tests mpi_render mpi_composite mpi_hand_over image_check)
else()
  message(WARNING "mpiexec not found (Debian package openmpi-bin): the MPI tests are not built")
endif()

# The viewer page in a real browser: Debian's chromium driven by playwright-core from npm (no
# browser download), which a fixture installs into the build tree from package-lock.json.
add_executable(viewer_stream viewer_stream.cpp)
target_link_libraries(viewer_stream PRIVATE osao::osao)
find_program(OSAO_NODE node)
find_program(OSAO_NPM npm)
find_program(OSAO_CHROMIUM chromium)
find_package(Python3 COMPONENTS Interpreter)
if(OSAO_NODE AND OSAO_NPM AND OSAO_CHROMIUM AND Python3_Interpreter_FOUND)
  set(OSAO_VIEWER_NODE ${CMAKE_CURRENT_BINARY_DIR}/viewer-node)
  configure_file(viewer/package.json ${OSAO_VIEWER_NODE}/package.json COPYONLY)
  configure_file(viewer/package-lock.json ${OSAO_VIEWER_NODE}/package-lock.json COPYONLY)
  add_test(NAME viewer_npm_ci COMMAND ${OSAO_NPM} ci --no-audit --no-fund
    WORKING_DIRECTORY ${OSAO_VIEWER_NODE})
  set_tests_properties(viewer_npm_ci PROPERTIES LABELS viewer FIXTURES_SETUP viewer_node)
  add_test(NAME viewer_browser
    COMMAND ${OSAO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer_test.mjs
      --modules ${OSAO_VIEWER_NODE} --stream $<TARGET_FILE:viewer_stream>
      --out ${CMAKE_CURRENT_BINARY_DIR}/output/viewer
      --python ${Python3_EXECUTABLE} --chromium ${OSAO_CHROMIUM})
  set_tests_properties(viewer_browser PROPERTIES LABELS viewer TIMEOUT 180
    FIXTURES_REQUIRED viewer_node)
  add_custom_target(viewer_tests)  # what `ctest -L viewer` runs, as mpi_tests
  add_dependencies(viewer_tests viewer_stream)
else()
  message(WARNING "node, npm, chromium or python3 not found (scripts/setup installs them): the "
    "viewer's browser test is not built")
endif()

# The Python package (label python): pytest with Debian's python3 over build/python, one test
# per file; the LAMMPS tests compare with osao-lammps's pictures of the same deck.
if(TARGET osao_python)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest"
    RESULT_VARIABLE _no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest)
    message(WARNING "pytest not found for ${Python3_EXECUTABLE} (Debian package python3-pytest): "
      "the Python tests are not built")
  else()
    set(_py_env "PYTHONPATH=${OSAO_PYTHON_DIR}" "OSAO_MPIEXEC=${OSAO_MPIEXEC}"
      "PYTHONDONTWRITEBYTECODE=1" "OSAO_IMAGE_CHECK=$<TARGET_FILE:image_check>")
    if(TARGET osao-lammps)
      list(APPEND _py_env "OSAO_LAMMPS=$<TARGET_FILE:osao-lammps>")
    endif()
    # A ctest-only test builds nothing: this target builds what the Python tests run, so that
    # `cmake --build build --target python_tests` and then `ctest -L python` pass.
    add_custom_target(python_tests)
    add_dependencies(python_tests osao_python image_check)
    foreach(t osao_python_lammps osao-lammps)
      if(TARGET ${t})
        add_dependencies(python_tests ${t})
      endif()
    endforeach()
    foreach(name context lammps bridges)
      add_test(NAME python_${name}
        COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
          --basetemp=${CMAKE_CURRENT_BINARY_DIR}/python-output-${name}
          ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${name}.py)
      set_tests_properties(python_${name} PROPERTIES LABELS python TIMEOUT 600
        ENVIRONMENT "${_py_env}")
    endforeach()
  endif()
endif()
