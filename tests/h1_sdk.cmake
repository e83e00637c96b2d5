# H1 SDK adapter tests: tests/h1_sdk/test_*.cpp → hdc_h1_sdk_tests (label "unit"; no SDK needed).
# The adapter library lives in examples/h1_sdk; it is added here when the examples are off so the
# sanitizer build covers it too.
if(NOT TARGET hdc_h1_sdk)
  add_subdirectory(${PROJECT_SOURCE_DIR}/examples/h1_sdk ${PROJECT_BINARY_DIR}/examples/h1_sdk)
endif()
file(GLOB HDC_H1_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/h1_sdk/test_*.cpp)
add_executable(hdc_h1_sdk_tests ${CMAKE_CURRENT_LIST_DIR}/main.cpp ${CMAKE_CURRENT_LIST_DIR}/alloc_counter.cpp
                                ${HDC_H1_TESTS})
target_link_libraries(hdc_h1_sdk_tests PRIVATE hdc_h1_sdk Catch2::Catch2)
target_compile_definitions(hdc_h1_sdk_tests PRIVATE
  HDC_TEST_DATA_DIR="${CMAKE_CURRENT_LIST_DIR}/data"
  HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
catch_discover_tests(hdc_h1_sdk_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "h1_sdk: " PROPERTIES LABELS unit)

# The adapter in a loop against MuJoCo (label "sim"): needs the simulation library of sim/.
if(TARGET hdc_sim)
  file(GLOB HDC_H1_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/h1_sdk_sim/test_*.cpp)
  add_executable(hdc_h1_sim_tests ${CMAKE_CURRENT_LIST_DIR}/main.cpp ${CMAKE_CURRENT_LIST_DIR}/h1_sdk_sim/mujoco_robot.cpp
                                  ${HDC_H1_SIM_TESTS})
  target_include_directories(hdc_h1_sim_tests PRIVATE ${CMAKE_CURRENT_LIST_DIR}/h1_sdk_sim)
  target_link_libraries(hdc_h1_sim_tests PRIVATE hdc_h1_sdk hdc_sim Catch2::Catch2)
  catch_discover_tests(hdc_h1_sim_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "sim: " PROPERTIES LABELS sim)
endif()

# hdc-h1-deploy against its built-in fake robot: the phases run to control without a fault, and a
# usage error is one line with exit 2 (label "examples").
if(TARGET hdc-h1-deploy)
  set(_deploy "$<TARGET_FILE:hdc-h1-deploy>")
  add_test(NAME "examples: h1 deploy dry run"
    COMMAND ${CMAKE_COMMAND}
      "-DCMD=${_deploy};--dry-run;1;--zero-torque;0.2;--blend;0.3;--policy;${CMAKE_CURRENT_LIST_DIR}/data/h1_tiny_3point.safetensors;--motion;${PROJECT_SOURCE_DIR}/examples/motions/train_00002_wave.csv"
      "-DEXPECT_OUT=ticks per phase: zero_torque [0-9]+  blend [0-9]+  control [1-9][0-9]*  damping 0\n"
      -P ${CMAKE_CURRENT_LIST_DIR}/examples/run_example.cmake)
  add_test(NAME "examples: h1 deploy usage error"
    COMMAND ${CMAKE_COMMAND} "-DCMD=${_deploy};--bogus" "-DEXPECT_ERR=unknown option '--bogus'"
      -P ${CMAKE_CURRENT_LIST_DIR}/examples/run_example.cmake)
  # The shipped models observe the control latency: without --latency-ms a usage error saying so
  # (no -1 sentinel), with it docs/training.md's deploy check runs the phases to control.
  set(_shipped "--policy;${PROJECT_SOURCE_DIR}/weights/h1-3point.safetensors;--motion;${PROJECT_SOURCE_DIR}/examples/motions/train_00002_wave.csv")
  add_test(NAME "examples: h1 deploy shipped model without --latency-ms"
    COMMAND ${CMAKE_COMMAND} "-DCMD=${_deploy};--dry-run;1;${_shipped}"
      "-DEXPECT_ERR=h1-3point.safetensors observes the control latency: give the robot's measured control latency (hdc-h1-deploy --latency-ms MS) (run hdc-h1-deploy --help)"
      -P ${CMAKE_CURRENT_LIST_DIR}/examples/run_example.cmake)
  add_test(NAME "examples: h1 deploy shipped model"
    COMMAND ${CMAKE_COMMAND} "-DCMD=${_deploy};--dry-run;1;--zero-torque;0.2;--blend;0.3;--latency-ms;40;${_shipped}"
      "-DEXPECT_OUT=ticks per phase: zero_torque [0-9]+  blend [0-9]+  control [1-9][0-9]*  damping 0\n"
      -P ${CMAKE_CURRENT_LIST_DIR}/examples/run_example.cmake)
  set_tests_properties("examples: h1 deploy dry run" "examples: h1 deploy usage error"
    "examples: h1 deploy shipped model without --latency-ms" "examples: h1 deploy shipped model" PROPERTIES LABELS examples)
  # Real-time loops: a wake-up late by several periods (a saturated machine) makes the fake
  # robot's state stale and latches the e-stop, by design. Run alone, not beside other tests.
  set_tests_properties("examples: h1 deploy dry run" "examples: h1 deploy shipped model" PROPERTIES RUN_SERIAL TRUE)
endif()
