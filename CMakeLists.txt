cmake_minimum_required(VERSION 3.20)
project(osao VERSION 0.1.0 LANGUAGES C CXX)

option(OSAO_BUILD_TESTS "Build the tests" ON)
option(OSAO_BUILD_BENCH "Build the benchmarks" ON)
# Checked builds (scripts/check): AddressSanitizer (with leak checks) and
# UndefinedBehaviorSanitizer on everything; with OSAO_FUZZ, coverage for the libFuzzer targets.
option(OSAO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OSAO_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(OSAO_SANITIZE)
  set(_sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_compile_options("$<$<COMPILE_LANGUAGE:C,CXX>:${_sanitize}>")
  add_link_options("$<$<LINK_LANGUAGE:C,CXX>:-fsanitize=address,undefined>")
  # A C program linking the C++ library needs the C++ part of clang's UBSan runtime.
  set(_c_with_clang "$<AND:$<LINK_LANGUAGE:C>,$<C_COMPILER_ID:Clang>>")
  add_link_options("$<${_c_with_clang}:-fsanitize-link-c++-runtime>" "$<${_c_with_clang}:-lstdc++>")
endif()
if(OSAO_FUZZ)
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-fsanitize=fuzzer-no-link>")
endif()

include(GNUInstallDirs)
include(GenerateExportHeader)

set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glm REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(OpenImageIO REQUIRED)
find_package(Freetype REQUIRED)
# Debian's OpenImageIO config lists /usr/include/opencv4 even when OpenCV's headers are not
# installed; osao uses no OpenCV, so drop include paths that do not exist.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_includes EXCLUDE REGEX "opencv")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${_oiio_includes}")
find_package(MPI REQUIRED COMPONENTS C)
# libdeflate: a PNG frame compressed in one call, several times faster than zlib at its size
# (adaptor/stream/png_encode.cpp, bench/RESULTS.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate)

# Before the subdirectories, so that tests added in adaptor/ and examples/ register too.
if(OSAO_BUILD_TESTS)
  enable_testing()
endif()

include(cmake/EmbedFiles.cmake)
add_subdirectory(render)
add_subdirectory(adaptor)
add_subdirectory(adaptor/lammps)
# Debian's python3, whose modules (numpy, lammps, ase, ...) the package osao and its tests use:
# the first python3 on a PATH may be another (pyenv, conda) that cannot import them.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package osao is for")
endif()
add_subdirectory(python)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt)
  add_subdirectory(examples)
endif()

if(OSAO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(OSAO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(OSAO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installed package: find_package(osao) gives osao::osao.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/osaoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/osaoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/osao)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/osaoConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(EXPORT osaoTargets NAMESPACE osao:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/osao)
# The same package from the build tree, without installing: find_package(osao) with
# osao_DIR=<build dir> (osaoConfig.cmake there includes this osaoTargets.cmake).
export(EXPORT osaoTargets NAMESPACE osao:: FILE ${CMAKE_CURRENT_BINARY_DIR}/osaoTargets.cmake)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/osaoConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/osaoConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/osao)
