cmake_minimum_required(VERSION 3.20)
# Runs a stock deck with a `fix ... osao` line, as run_stock.cmake, for a run whose atoms osao
# draws differently (bodies, lines, triangles): LAMMPS must print WARNING matching EXPECT once,
# and still write FRAMES.
#   cmake -DLMP=... -DDECK=... -DOUT=... -DFIX=... -DRUN=N -DEXPECT=regex -DFRAMES=a|b
#         -DCHECK=image_check -P run_warning.cmake
# The deck's data files (data.*) are copied next to it; the deck ends after its first `run`
# (the stock line and tri decks go on to a triclinic box, which is not what is tested here).
foreach(v LMP DECK OUT FIX RUN EXPECT FRAMES CHECK)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_warning.cmake: -D${v}=... is missing")
  endif()
endforeach()
string(REPLACE "|" ";" FRAMES "${FRAMES}")
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
get_filename_component(dir ${DECK} DIRECTORY)
file(GLOB data ${dir}/data.*)
file(COPY ${data} DESTINATION ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/deck_with_fix.cmake)
write_deck_with_fix()
file(READ ${OUT}/${deck_name} deck)
string(REGEX REPLACE "(\nrun [0-9]+[^\n]*\n).*$" "\\1" deck "${deck}")
file(WRITE ${OUT}/${deck_name} "${deck}")

execute_process(COMMAND ${LMP} -in ${deck_name} -log log.lammps WORKING_DIRECTORY ${OUT}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${LMP} -in ${OUT}/${deck_name} failed (${rc}):\n${out}\n${err}")
endif()
string(REGEX MATCHALL "WARNING: ${EXPECT}" said "${out}")
list(LENGTH said times)
if(NOT times EQUAL 1)
  message(FATAL_ERROR "expected one WARNING matching '${EXPECT}', got ${times}:\n${out}")
endif()
file(READ ${OUT}/log.lammps log)
if(NOT log MATCHES "WARNING: ${EXPECT}")
  message(FATAL_ERROR "log.lammps lacks the WARNING:\n${log}")
endif()
set(paths "")
foreach(f IN LISTS FRAMES)
  list(APPEND paths ${OUT}/${f})
endforeach()
execute_process(COMMAND ${CHECK} nonblank ${paths} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "missing or blank frames in ${OUT}")
endif()
message(STATUS "warned as expected")
