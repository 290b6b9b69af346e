# Configures, builds and runs the consumer against osao's package: MODE install (default)
# installs the build into WORK_DIR/prefix first; MODE build finds the package in the build tree.
file(REMOVE_RECURSE ${WORK_DIR})
if(MODE STREQUAL "build")
  set(find -Dosao_DIR=${BUILD_DIR})
else()
  execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
    RESULT_VARIABLE rc OUTPUT_QUIET)
  if(rc)
    message(FATAL_ERROR "install failed: ${rc}")
  endif()
  set(find -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build ${find}
  RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer ${WORK_DIR}/frames RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the consumer failed: ${rc}")
endif()
# The Python package from the same prefix, as Debian's python3 reads it there: the installed
# modules must find the installed libosao, the LAMMPS style library liblammps, and a JPEG frame
# the image module installed beside libosao (not the build tree's).
if(PYTHON AND PYTHON_DIR)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${WORK_DIR}/prefix/${PYTHON_DIR}
    ${PYTHON} -c "import numpy, osao, osao.lammps, sys; assert osao.__file__.startswith(sys.argv[1]), osao.__file__; c = osao.Context(every=1, output=sys.argv[1] + '/py/f.*.png', size=(32, 32)); c.execute(0, 0.0, numpy.zeros((4, 3))); c.close(); j = osao.Context(every=1, output=sys.argv[1] + '/py/f.*.jpg', size=(32, 32), queue=0); j.execute(0, 0.0, numpy.zeros((4, 3))); j.close(); mods = [l.split()[-1] for l in open('/proc/self/maps') if 'osao_oiio' in l]; assert mods and mods[0].startswith(sys.argv[1]), mods"
    ${WORK_DIR} RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "the installed Python package failed: ${rc}")
  endif()
  if(NOT EXISTS ${WORK_DIR}/py/f.000000000.png OR NOT EXISTS ${WORK_DIR}/py/f.000000000.jpg)
    message(FATAL_ERROR "the installed Python package wrote no frame")
  endif()
endif()
