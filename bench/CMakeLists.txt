add_executable(render_bench render_bench.cpp)
target_include_directories(render_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(render_bench PRIVATE osao_adaptor osao_render)

add_executable(ao_quality ao_quality.cpp ao_reference.cpp)
target_include_directories(ao_quality PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ao_quality PRIVATE osao_adaptor osao_render)

add_executable(ao_suite ao_suite.cpp ao_reference.cpp)
target_include_directories(ao_suite PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ao_suite PRIVATE osao_tools osao_adaptor osao_render
  OpenImageIO::OpenImageIO)

add_executable(volume_bench volume_bench.cpp)
target_include_directories(volume_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(volume_bench PRIVATE osao_adaptor osao_render)

add_executable(write_scene write_scene.cpp)
target_include_directories(write_scene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(write_scene PRIVATE osao_render)

add_executable(png_bench png_bench.cpp)
target_include_directories(png_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(png_bench PRIVATE osao_adaptor osao_render OpenImageIO::OpenImageIO)
# libspng (libspng-dev) only for comparison; osao does not need it.
pkg_check_modules(SPNG IMPORTED_TARGET spng)
if(SPNG_FOUND)
  target_compile_definitions(png_bench PRIVATE OSAO_HAVE_SPNG)
  target_link_libraries(png_bench PRIVATE PkgConfig::SPNG)
endif()

add_executable(api_bench api_bench.cpp)
target_link_libraries(api_bench PRIVATE osao::osao)

add_executable(composite_bench composite_bench.cpp)
target_link_libraries(composite_bench PRIVATE osao_adaptor osao_render MPI::MPI_C)

add_executable(views_bench views_bench.cpp)
target_include_directories(views_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(views_bench PRIVATE osao_adaptor osao_render)
add_executable(load_bench load_bench.cpp)
target_link_libraries(load_bench PRIVATE osao::osao OpenGL::OpenGL MPI::MPI_C)
target_compile_definitions(load_bench PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
if(OSAO_BUILD_TESTS)
  # A small run of it as a test: no descriptor or GL object may leak over 20 frames.
  add_test(NAME load_no_leaks COMMAND load_bench 20000 20 --size 320 240 --check
    --out ${CMAKE_CURRENT_BINARY_DIR}/load-frames)
  set_tests_properties(load_no_leaks PROPERTIES LABELS adaptor TIMEOUT 120)
endif()
add_executable(wait_bench wait_bench.cpp)
target_include_directories(wait_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(wait_bench PRIVATE osao_adaptor osao_render osao::osao)
add_executable(table10 table10.cpp)
target_include_directories(table10 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(table10 PRIVATE osao_adaptor osao_render)

# Benchmarks are programs, not tests: CI runs each once at a tiny size (label bench) so that
# they keep building and running. Their numbers mean nothing at these sizes.
if(OSAO_BUILD_TESTS)
  set(bench_out ${CMAKE_CURRENT_BINARY_DIR}/tiny)
  function(osao_bench_run name)
    add_test(NAME bench_${name} COMMAND ${ARGN})
    set_tests_properties(bench_${name} PROPERTIES LABELS bench TIMEOUT 120)
  endfunction()
  osao_bench_run(table10 table10 --tiny)
  osao_bench_run(render render_bench 2000 --frames 1 --out ${bench_out}/render)
  osao_bench_run(volume volume_bench 20000 --repeat 1)
  osao_bench_run(ao_quality ao_quality --size 64 36 --samples 4 --out ${bench_out}/ao protein nial)
  osao_bench_run(ao_suite_reference ao_suite --self-test)
  osao_bench_run(ao_suite_generated ao_suite --only-generated --samples 4 --size 64 36
    --cache ${bench_out}/ao_suite_cache protein)
  osao_bench_run(write_scene write_scene laser 20000 ${bench_out}/laser.dump)
  osao_bench_run(api api_bench 1000)
  osao_bench_run(wait wait_bench 2000 --frames 2 --work 1 --out ${bench_out}/wait)
  osao_bench_run(views views_bench 2000 --views 2 --frames 1 --out ${bench_out}/views)
  if(TARGET osao_python)
    osao_bench_run(python_overhead ${CMAKE_COMMAND} -E env PYTHONPATH=${OSAO_PYTHON_DIR}
      ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_overhead.py 2000 --frames 2
      --size 64 48 --out ${bench_out}/python)
  endif()
  # gpu.sh's flow on whatever renderer this machine has, with this build.
  osao_bench_run(gpu_script ${CMAKE_COMMAND} -E env BUILD=${PROJECT_BINARY_DIR} OUT=${bench_out}/gpu
    ${CMAKE_CURRENT_SOURCE_DIR}/gpu.sh --allow-any --tiny)
  # The bundle a GPU machine without osao's dependencies gets (gpu_bundle.sh, of this build),
  # then gpu.sh's flow from it, its pictures compared with those the bundle carries.
  osao_bench_run(gpu_bundle ${CMAKE_COMMAND} -E env BUILD=${PROJECT_BINARY_DIR}
    BUNDLE_ROOT=${bench_out}/gpu_bundle_root OUT=${bench_out}/gpu_bundle
    ${CMAKE_CURRENT_SOURCE_DIR}/gpu_bundle_check.sh ${bench_out}/gpu-bundle.tar.gz)
  # It packs and unpacks ~30 MB and runs gpu.sh's scenes: 60-100 s on an idle 2-core machine,
  # past 120 on a loaded one (seen: CI beside two builds).
  set_tests_properties(bench_gpu_bundle PROPERTIES TIMEOUT 480)
  if(OSAO_MPIEXEC)
    osao_bench_run(composite ${OSAO_MPIEXEC} --allow-run-as-root --oversubscribe -n 2
      $<TARGET_FILE:composite_bench> 1)
  endif()
  if(OSAO_LMP)
    osao_bench_run(dump_image ${CMAKE_COMMAND} -E env BUILD=${PROJECT_BINARY_DIR}
      WORK=${bench_out}/dump_image ${CMAKE_CURRENT_SOURCE_DIR}/dump_image_compare.sh --tiny)
    # The picture audit against this build itself (every picture the same), a few scenes of each
    # kind: its inputs from Debian's LAMMPS, osao-render's and fix osao's scenes, 1 and 2 ranks.
    osao_bench_run(picture_audit ${CMAKE_COMMAND} -E env BUILD=${PROJECT_BINARY_DIR}
      WORK=${bench_out}/picture_audit ${CMAKE_CURRENT_SOURCE_DIR}/picture_audit.sh none
      "^(default|cb_viridis_auto|pep_dump_cb|melt_cb|mpi_melt_cb)$")
    set_tests_properties(bench_picture_audit PROPERTIES TIMEOUT 300)
    # A real deck end to end: bench/ao_suite.sh runs the indent deck (420 atoms), the scorer
    # reads its dump and dump image pair.
    osao_bench_run(ao_suite ${CMAKE_CURRENT_SOURCE_DIR}/ao_suite/tiny.sh
      $<TARGET_FILE:ao_suite> ${bench_out}/ao_suite)
    osao_bench_run(lammps_overhead ${CMAKE_COMMAND} -E env RANKS=1 BUILD=${PROJECT_BINARY_DIR}
      ${CMAKE_CURRENT_SOURCE_DIR}/lammps_overhead.sh 0.2 20)
    osao_bench_run(lammps_every_step ${CMAKE_COMMAND} -E env RANKS=1 BUILD=${PROJECT_BINARY_DIR}
      ${CMAKE_CURRENT_SOURCE_DIR}/lammps_overhead.sh --every-step 0.2 2)
    osao_bench_run(lammps_interleaved ${CMAKE_COMMAND} -E env RANKS=1 BUILD=${PROJECT_BINARY_DIR}
      ${CMAKE_CURRENT_SOURCE_DIR}/lammps_overhead.sh --interleaved 0.2 2 2)
    if(OSAO_MPIEXEC)
      osao_bench_run(node_renderers ${CMAKE_COMMAND} -E env RANKS=2 REPEAT=1
        BUILD=${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/node_renderers.sh 1)
    endif()
  endif()
endif()

add_executable(ellipsoid_bench ellipsoid_bench.cpp)
target_include_directories(ellipsoid_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ellipsoid_bench PRIVATE osao_render)
add_executable(manifest_bench manifest_bench.cpp)
target_link_libraries(manifest_bench PRIVATE osao_adaptor osao_render)
# The particle-file reader alone over every frame (bench/xtc_read.sh: against MDAnalysis).
add_executable(trajectory_read trajectory_read.cpp)
target_link_libraries(trajectory_read PRIVATE osao_tools)
