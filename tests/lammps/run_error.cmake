cmake_minimum_required(VERSION 3.20)
# Runs a stock deck with a bad `fix ... osao` line before its first `run`: LAMMPS must stop at
# that line (before the run sets up) with an ERROR that matches EXPECT.
#   cmake -DLMP=... -DDECK=... -DOUT=... -DFIX=... -DEXPECT=regex -P run_error.cmake
# @OUT@ in FIX becomes OUT; OUT/not_a_directory is a plain file, for an output that cannot be
# created; OUT/fifo.deck a FIFO that no one writes and OUT/huge.deck a sparse 1 GB file, for
# `deck FILE` on the fix line.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
file(WRITE ${OUT}/not_a_directory "a file, not a directory\n")
execute_process(COMMAND mkfifo ${OUT}/fifo.deck)
execute_process(COMMAND truncate -s 1G ${OUT}/huge.deck)
string(REPLACE "|" ";" LMP "${LMP}")    # the program and arguments before LAMMPS's own
include(${CMAKE_CURRENT_LIST_DIR}/deck_with_fix.cmake)
write_deck_with_fix()
execute_process(COMMAND ${LMP} -in ${deck_name} -log log.lammps WORKING_DIRECTORY ${OUT}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "the bad fix line was accepted:\n${out}")
endif()
if(NOT out MATCHES "ERROR: ${EXPECT}")
  message(FATAL_ERROR "expected an ERROR matching '${EXPECT}', got:\n${out}\n${err}")
endif()
if(out MATCHES "Setting up Verlet run")
  message(FATAL_ERROR "the error came after the run had started, not at the fix line:\n${out}")
endif()
# Said once, with the fix-line position only: not also by osao itself, nor with the position
# inside the deck text the fix hands to osao.
# (';' would split the list of matches)
string(REPLACE ";" "," said "${out}${err}")
string(REPLACE ";" "," expect "${EXPECT}")
string(REGEX MATCHALL "${expect}" found "${said}")
list(LENGTH found n)
if(NOT n EQUAL 1 OR "${out}${err}" MATCHES "deck text")
  message(FATAL_ERROR "the message comes ${n} times, or names the deck text:\n${out}\n${err}")
endif()
file(READ ${OUT}/log.lammps log)
if(NOT log MATCHES "ERROR: ${EXPECT}")
  message(FATAL_ERROR "log.lammps lacks the ERROR:\n${log}")
endif()
# A stream that drew nothing leaves nothing (an error at the run's set-up, once after
# osao_initialize, left its empty manifest, list, page and lock; LAMMPS's ERROR ends without the
# fixes' destructors, and MPI_Finalize closes every open stream). STREAM_LEFT=1: allowed to stay.
file(GLOB_RECURSE left LIST_DIRECTORIES false RELATIVE ${OUT}
  ${OUT}/*.jsonl ${OUT}/*.lock ${OUT}/viewer.html ${OUT}/streams.txt)
if(left AND NOT STREAM_LEFT)
  message(FATAL_ERROR "the stream's files were left behind: ${left}")
endif()
message(STATUS "stopped as expected: ${out}")
