# libFuzzer targets (scripts/check builds them with clang and the sanitizers): the deck parser,
# the keyword parser fed words directly, the fix osao line's conversion to deck text and the
# particle-file reader, each run for a bounded time as a ctest test (label fuzz) from its
# checked-in seeds; what it finds goes into a scratch corpus in the build directory.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer)
check_cxx_source_compiles("
  #include <cstddef>
  #include <cstdint>
  extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }"
  OSAO_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT OSAO_HAVE_LIBFUZZER)
  message(WARNING "the compiler has no -fsanitize=fuzzer (use clang, Debian packages clang and "
    "libclang-rt-14-dev): the fuzz targets are not built")
  return()
endif()

set(OSAO_FUZZ_SECONDS 20 CACHE STRING "How long each fuzz test runs")
foreach(target deck settings fix_line particle_file)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE osao_tools osao_adaptor osao_render)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_${target})
  file(MAKE_DIRECTORY ${corpus})
  # -timeout: an input that takes a second is a hang; -rss_limit_mb: one that takes 2 GB is a
  # memory bomb. Crashing inputs are written into the build directory (crash-<hash>).
  add_test(NAME fuzz_${target}
    COMMAND fuzz_${target} -max_total_time=${OSAO_FUZZ_SECONDS} -timeout=1 -rss_limit_mb=2048
      -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/
      ${corpus} ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${target})
  set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 300)
endforeach()
# The fix line's conversion is LAMMPS-free (adaptor/lammps/fix_deck.cpp): built without LAMMPS.
target_sources(fuzz_fix_line PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/lammps/fix_deck.cpp)
target_include_directories(fuzz_fix_line PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/lammps)
# The hostile decks are seeds too.
set_property(TEST fuzz_deck APPEND PROPERTY COMMAND ${PROJECT_SOURCE_DIR}/tests/decks/hostile)
