cmake_minimum_required(VERSION 3.20)
# `fix osao ... log FILE` naming a dump's file: refused at the run's set-up (when the dump has
# opened it), with an ERROR matching EXPECT, and the dump holds no line of osao's (they went
# between its snapshots, and the dump no longer read back).
#   cmake -DLMP=... -DDECK=in.melt -DOUT=... -DFIX=... -DEXPECT=regex -P run_log_clash.cmake
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
string(REPLACE "|" ";" LMP "${LMP}")
set(RUN 50)
include(${CMAKE_CURRENT_LIST_DIR}/deck_with_fix.cmake)
write_deck_with_fix()
execute_process(COMMAND ${LMP} -in ${deck_name} -log log.lammps WORKING_DIRECTORY ${OUT}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT out MATCHES "ERROR: ${EXPECT}")
  message(FATAL_ERROR "expected an ERROR matching '${EXPECT}' (${rc}):\n${out}\n${err}")
endif()
if(EXISTS ${OUT}/melt.dump)
  file(STRINGS ${OUT}/melt.dump osao_lines REGEX "osao")
  if(osao_lines)
    message(FATAL_ERROR "osao's lines went into the dump: ${osao_lines}")
  endif()
endif()
message(STATUS "refused as expected: ${out}")
