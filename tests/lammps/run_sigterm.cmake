cmake_minimum_required(VERSION 3.20)
# SIGTERM to osao-lammps mid-run (a batch system's walltime, `kill`): found by a hostile review,
# it was killed with fix osao's movie hidden as `.m.osao-tmp...-movie.mp4` and the stream's lock
# left. Now the run stops at its next step as at a `timer timeout`, the script ends, and fix
# osao finishes as at any end: the movie in place, no lock or temporary, exit 0.
#   cmake -DLMP=... -DDECK=in.melt -DOUT=... -P run_sigterm.cmake
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
set(FIX "fix viz all osao 10 @OUT@/f.*.png size 160 120 movie @OUT@/m.mp4 fps 5")
set(RUN 1000000)  # far more steps than are run before the signal
include(${CMAKE_CURRENT_LIST_DIR}/deck_with_fix.cmake)
write_deck_with_fix()
# Waits at most ~60 s for the frame of step 20 (an osao-lammps that exits first ends the wait).
execute_process(COMMAND sh -c "'${LMP}' -in ${deck_name} -log log.lammps > run.out 2>&1 & p=$!; \
n=0; while [ ! -e f.000000020.png ] && kill -0 $p 2>/dev/null && [ $n -lt 600 ]; do sleep 0.1; \
n=$((n+1)); done; kill -TERM $p; wait $p; echo rc=$?"
  WORKING_DIRECTORY ${OUT} OUTPUT_VARIABLE rc)
file(READ ${OUT}/run.out out)
if(NOT rc MATCHES "rc=0" OR NOT out MATCHES "osao-lammps: SIGTERM: the run stops at its next step")
  message(FATAL_ERROR "expected osao-lammps to stop its run at the SIGTERM and exit 0 (${rc}):\n${out}")
endif()
if(NOT EXISTS ${OUT}/m.mp4)
  message(FATAL_ERROR "the movie was not put in place:\n${out}")
endif()
file(GLOB left ${OUT}/.*osao-tmp* ${OUT}/.*.lock)
if(left)
  message(FATAL_ERROR "left behind: ${left}\n${out}")
endif()
file(GLOB frames ${OUT}/f.*.png)
file(STRINGS ${OUT}/f.jsonl lines)
list(LENGTH frames nf)
list(LENGTH lines nl)
if(nf LESS 3 OR NOT nf EQUAL nl)
  message(FATAL_ERROR "${nf} frames and ${nl} manifest lines")
endif()
message(STATUS "${nf} frames, the movie in place and no lock after SIGTERM")
