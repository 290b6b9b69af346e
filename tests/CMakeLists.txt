find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per label, so `ctest -L gl` runs the GL tests in one process (one context).
function(osao_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE osao_adaptor osao_render GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/bench ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    OSAO_RENDER_TOOL="$<TARGET_FILE:osao-render>"
    OSAO_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

osao_test(unit_tests unit test_particle_file.cpp test_settings.cpp test_camera.cpp test_deck.cpp test_volume.cpp)
osao_test(gl_tests gl test_render.cpp test_image_io.cpp test_tool.cpp test_ambient.cpp)

osao_test(adaptor_tests adaptor test_api.cpp)
# The header-only C++ wrapper, linked as a simulation links it: libosao only.
add_executable(cpp_wrapper_tests test_cpp_wrapper.cpp)
target_link_libraries(cpp_wrapper_tests PRIVATE osao::osao GTest::gtest GTest::gtest_main)
gtest_discover_tests(cpp_wrapper_tests PROPERTIES LABELS adaptor DISCOVERY_TIMEOUT 60)

find_program(OSAO_LMP lmp)
if(OSAO_LMP)
  osao_test(image_tests image test_dump_image.cpp)
  target_compile_definitions(image_tests PRIVATE OSAO_LMP="${OSAO_LMP}")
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
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(package_consumer PROPERTIES LABELS unit)
