# Examples that call the C API the way a simulation does: a real MD program in C++ (OpenMP) and
# a minimal C caller. Both link the shared library osao::osao.

add_executable(md_argon md/md_argon.cpp)
target_link_libraries(md_argon PRIVATE osao::osao OpenMP::OpenMP_CXX)

add_executable(osao_minimal_c c/minimal.c)
set_target_properties(osao_minimal_c PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_link_libraries(osao_minimal_c PRIVATE osao::osao)

if(OSAO_BUILD_TESTS)
  add_test(NAME example_minimal_c
    COMMAND osao_minimal_c ${CMAKE_CURRENT_BINARY_DIR}/minimal-frames)
  # A short MD run: three frames (steps 0, 100 and 200) into the build directory.
  add_test(NAME example_md_argon
    COMMAND md_argon --atoms 4000 --steps 200 --every 100
      --output ${CMAKE_CURRENT_BINARY_DIR}/md-frames/argon.*.png)
  set_tests_properties(example_minimal_c example_md_argon PROPERTIES LABELS adaptor)
  set_tests_properties(example_md_argon PROPERTIES TIMEOUT 60)
endif()

# The Python examples (examples/python), each run once as a user would, from the build tree.
if(OSAO_BUILD_TESTS AND TARGET osao_python)
  set(_examples numpy_loop ase_copper openmm_argon)
  if(TARGET osao_python_lammps)
    list(APPEND _examples lammps_melt)
  endif()
  foreach(name IN LISTS _examples)
    add_test(NAME example_python_${name}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/${name}.py
        ${CMAKE_CURRENT_BINARY_DIR}/python-frames/${name})
  endforeach()
  add_test(NAME example_python_mdanalysis_render
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/mdanalysis_render.py --demo
      ${CMAKE_CURRENT_BINARY_DIR}/python-frames/mdanalysis)
  foreach(name IN LISTS _examples ITEMS mdanalysis_render)
    set_tests_properties(example_python_${name} PROPERTIES LABELS python TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${OSAO_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1"
      FAIL_REGULAR_EXPRESSION "Traceback|ERROR|FrameWarning")
  endforeach()
endif()
