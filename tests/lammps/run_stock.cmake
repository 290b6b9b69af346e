cmake_minimum_required(VERSION 3.20)
# Runs a stock LAMMPS deck with one added `fix ... osao` line and a shortened run, then checks
# the frames. cmake -D... -P run_stock.cmake, with
#   LMP      osao-lammps                     DECK   the stock input deck (left untouched)
#   OUT      a fresh directory for the run   FIX    the fix line; @OUT@ becomes OUT, | a new line
#   RUN      the run length for every `run`  FRAMES the image files expected in OUT ('|'-list)
#   CHECK    image_check              LAUNCH optional: mpiexec and its arguments ('|'-list)
# The fix line goes before the first `run`; everything else of the deck is kept as it is.
# Lists are separated by '|' (a ';' would split the add_test argument).
foreach(v LMP DECK OUT FIX RUN FRAMES CHECK)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_stock.cmake: -D${v}=... is missing")
  endif()
endforeach()
string(REPLACE "|" ";" FRAMES "${FRAMES}")
string(REPLACE "|" ";" LMP "${LMP}")    # the program and arguments before LAMMPS's own
if(DEFINED LAUNCH)
  string(REPLACE "|" ";" LAUNCH "${LAUNCH}")
endif()
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/deck_with_fix.cmake)
write_deck_with_fix()

execute_process(COMMAND ${LAUNCH} ${LMP} -in ${deck_name} -log log.lammps
  WORKING_DIRECTORY ${OUT} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${LMP} -in ${OUT}/${deck_name} failed (${rc}):\n${out}\n${err}")
endif()
file(READ ${OUT}/log.lammps log)
if(NOT log MATCHES "fix osao: step [0-9]+: [0-9]+ particles, ")
  message(FATAL_ERROR "log.lammps has no `fix osao: step` lines:\n${log}")
endif()
set(paths "")
foreach(f IN LISTS FRAMES)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "frame ${OUT}/${f} was not written; output:\n${out}\n${err}")
  endif()
  list(APPEND paths ${OUT}/${f})
endforeach()
execute_process(COMMAND ${CHECK} nonblank ${paths} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "blank frames in ${OUT}")
endif()
