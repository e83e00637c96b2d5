# The smallest program over the simulation library (examples/mujoco): the shipped HDC-full tracks
# the committed wave motion to the end; a bad motion path is one line naming it. Label "examples".
if(NOT TARGET hdc-track-minimal)
  return()
endif()
set(_run ${CMAKE_CURRENT_LIST_DIR}/examples/run_example.cmake)
set(_tm "$<TARGET_FILE:hdc-track-minimal>")
add_test(NAME "examples: mujoco minimal tracker"
  COMMAND ${CMAKE_COMMAND}
    "-DCMD=${_tm};${PROJECT_SOURCE_DIR}/weights/h1-full.safetensors;${PROJECT_SOURCE_DIR}/examples/motions/train_00002_wave.csv"
    "-DEXPECT_OUT=h1-full.safetensors: tracked after 321 of 321 frames, E_mpjpe [0-9.]+ mm" -P ${_run})
add_test(NAME "examples: mujoco minimal tracker, bad motion path"
  COMMAND ${CMAKE_COMMAND}
    "-DCMD=${_tm};${PROJECT_SOURCE_DIR}/weights/h1-full.safetensors;/nonexistent/motion.csv"
    -DEXPECT_ERR=/nonexistent/motion.csv -P ${_run})
set_tests_properties("examples: mujoco minimal tracker" "examples: mujoco minimal tracker, bad motion path"
  PROPERTIES LABELS examples)
