# The Fortran modules `osao` (ISO_C_BINDING over osao.h) and `osao_query` (osao_query.h),
# and an example program that uses them.
include(CheckLanguage)
check_language(Fortran)
if(NOT CMAKE_Fortran_COMPILER)
  message(WARNING "No Fortran compiler found: the osao Fortran module and its example are not "
    "built (install gfortran, Debian package gfortran)")
  return()
endif()
enable_language(Fortran)

# The module in a small static library; osao.mod goes to a build-dir folder of its own.
set(OSAO_FORTRAN_MODULE_DIR ${CMAKE_CURRENT_BINARY_DIR}/include)
add_library(osao_fortran STATIC osao.f90 osao_query.f90)
add_library(osao::osao_fortran ALIAS osao_fortran)
set_target_properties(osao_fortran PROPERTIES
  Fortran_MODULE_DIRECTORY ${OSAO_FORTRAN_MODULE_DIR}
  EXPORT_NAME osao_fortran)
target_include_directories(osao_fortran PUBLIC
  $<BUILD_INTERFACE:${OSAO_FORTRAN_MODULE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/osao>)
target_link_libraries(osao_fortran PUBLIC osao::osao)
target_compile_options(osao_fortran PRIVATE $<$<Fortran_COMPILER_ID:GNU>:-Wall -Wextra -pedantic>)

# Installed with the headers: `use osao` with -I<prefix>/include/osao (the .mod file is
# compiler-specific, so the source goes along for other compilers).
install(TARGETS osao_fortran EXPORT osaoTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${OSAO_FORTRAN_MODULE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/osao
  FILES_MATCHING PATTERN "*.mod")
install(FILES osao.f90 osao_query.f90 DESTINATION ${CMAKE_INSTALL_DATADIR}/osao/fortran)

# The example: 256 atoms on an fcc lattice, 5 frames; it checks its own PNGs with inquire.
add_executable(osao_fortran_example ${PROJECT_SOURCE_DIR}/examples/fortran/argon_lattice.f90)
target_link_libraries(osao_fortran_example PRIVATE osao_fortran osao::osao)
target_compile_options(osao_fortran_example PRIVATE
  $<$<Fortran_COMPILER_ID:GNU>:-Wall -Wextra -pedantic>)

if(OSAO_BUILD_TESTS)
  set(_frames ${CMAKE_CURRENT_BINARY_DIR}/example_fortran)
  # A fresh output folder each run, so that the frame checks below see this run's files.
  add_test(NAME example_fortran_clean
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${_frames})
  add_test(NAME example_fortran COMMAND osao_fortran_example ${_frames})
  # Each of the 5 frames is there and starts with the PNG signature.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/check_frames.cmake [=[
foreach(step RANGE 0 4)
  string(REPEAT 0 8 pad)
  set(f "${FRAMES}/argon.${pad}${step}.png")
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "missing frame ${f}")
  endif()
  file(READ "${f}" sig LIMIT 8 HEX)
  if(NOT sig STREQUAL "89504e470d0a1a0a")
    message(FATAL_ERROR "${f} is not a PNG (starts with ${sig})")
  endif()
endforeach()
]=])
  add_test(NAME example_fortran_frames
    COMMAND ${CMAKE_COMMAND} -DFRAMES=${_frames} -P ${CMAKE_CURRENT_BINARY_DIR}/check_frames.cmake)
  set_tests_properties(example_fortran_clean PROPERTIES LABELS adaptor
    FIXTURES_SETUP osao_fortran_clean)
  set_tests_properties(example_fortran PROPERTIES LABELS adaptor
    FIXTURES_REQUIRED osao_fortran_clean FIXTURES_SETUP osao_fortran_frames)
  set_tests_properties(example_fortran_frames PROPERTIES LABELS adaptor
    FIXTURES_REQUIRED osao_fortran_frames)

  # The wrappers of the log callback, the settings and the frame report.
  add_executable(osao_fortran_test ${PROJECT_SOURCE_DIR}/tests/fortran/test_module.f90)
  target_link_libraries(osao_fortran_test PRIVATE osao_fortran osao::osao)
  set_target_properties(osao_fortran_test PROPERTIES
    Fortran_MODULE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/test_modules)
  add_test(NAME fortran_module COMMAND osao_fortran_test ${CMAKE_CURRENT_BINARY_DIR}/fortran_test)
  set_tests_properties(fortran_module PROPERTIES LABELS adaptor)
endif()
