add_executable(render_bench render_bench.cpp)
target_include_directories(render_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(render_bench PRIVATE osao_adaptor osao_render)

add_executable(ao_quality ao_quality.cpp ao_reference.cpp)
target_include_directories(ao_quality PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ao_quality PRIVATE osao_adaptor osao_render)

add_executable(volume_bench volume_bench.cpp)
target_include_directories(volume_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(volume_bench PRIVATE osao_render)

add_executable(write_scene write_scene.cpp)
target_include_directories(write_scene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(write_scene PRIVATE osao_render)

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
