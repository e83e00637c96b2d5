# The C example (examples/c) and the Python binding (examples/python), run for a few ticks on
# the small H1-shaped test model (tests/data/h1_tiny_3point.safetensors, written by
# `python3 -m hdc_training.fixtures --set h1`), and their failures on bad input. Only when the
# examples are built.
if(NOT TARGET hdc-c-example)
  return()
endif()
set(HDC_H1_TINY_MODEL ${CMAKE_CURRENT_LIST_DIR}/data/h1_tiny_3point.safetensors)
set(_run ${CMAKE_CURRENT_LIST_DIR}/examples/run_example.cmake)
set(_c "$<TARGET_FILE:hdc-c-example>")
set(_spec ${PROJECT_SOURCE_DIR}/robots/h1/h1.json)
add_test(NAME "examples: c loop"
  COMMAND ${CMAKE_COMMAND} "-DCMD=${_c};${HDC_H1_TINY_MODEL};--robot;${_spec};--ticks;20;--seed;3"
    "-DEXPECT_OUT=ticks 20, tick latency p50 [0-9.]+ us, max [0-9.]+ us\nlast action:( [-+0-9.e]+)+\n" -P ${_run})
add_test(NAME "examples: c loop realtime"
  COMMAND ${CMAKE_COMMAND} "-DCMD=${_c};${HDC_H1_TINY_MODEL};--robot;${_spec};--ticks;5;--realtime"
    "-DEXPECT_OUT=ticks 5 \\(realtime 50 Hz\\), tick latency p50 [0-9.]+ us, max [0-9.]+ us, overruns [0-9]+\n" -P ${_run})
add_test(NAME "examples: c bad model path"
  COMMAND ${CMAKE_COMMAND} "-DCMD=${_c};/nonexistent/model.safetensors;--robot;${_spec}"
    -DEXPECT_ERR=/nonexistent/model.safetensors -P ${_run})
add_test(NAME "examples: c bad robot path"
  COMMAND ${CMAKE_COMMAND} "-DCMD=${_c};${HDC_H1_TINY_MODEL};--robot;/nonexistent/h1.json"
    -DEXPECT_ERR=/nonexistent/h1.json -P ${_run})
add_test(NAME "examples: c wrong model shape"
  COMMAND ${CMAKE_COMMAND} "-DCMD=${_c};${CMAKE_CURRENT_LIST_DIR}/data/parity/tiny_x0.safetensors;--robot;${_spec}"
    -DEXPECT_ERR=obs_dim -P ${_run})
set_tests_properties("examples: c loop" "examples: c loop realtime" "examples: c bad model path"
  "examples: c bad robot path" "examples: c wrong model shape" PROPERTIES LABELS examples)

# The ctypes binding (examples/python) with pytest, label "python": needs numpy and pytest.
set(HDC_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch for the reference and parity tests")
if(NOT DEFINED HDC_PYTHON_HAS_NUMPY)
  execute_process(COMMAND ${HDC_PYTHON} -c "import numpy, pytest" RESULT_VARIABLE _hdc_np_rc OUTPUT_QUIET ERROR_QUIET)
  if(_hdc_np_rc EQUAL 0)
    set(HDC_PYTHON_HAS_NUMPY ON CACHE BOOL "HDC_PYTHON imports numpy and pytest")
  else()
    set(HDC_PYTHON_HAS_NUMPY OFF CACHE BOOL "HDC_PYTHON imports numpy and pytest")
  endif()
endif()
if(HDC_PYTHON_HAS_NUMPY AND NOT HDC_SANITIZE)  # a sanitized libhdc.so cannot be dlopen'ed by python
  add_test(NAME "examples: python binding"
    COMMAND ${HDC_PYTHON} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/examples/python/test_hdc.py
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/examples/python)
  set_tests_properties("examples: python binding" PROPERTIES LABELS "examples;python" TIMEOUT 120
    ENVIRONMENT "HDC_LIBRARY=$<TARGET_FILE:hdc_capi>;HDC_C_EXAMPLE=$<TARGET_FILE:hdc-c-example>;HDC_PROJECT_VERSION=${PROJECT_VERSION}")
else()
  message(STATUS "hdc: ${HDC_PYTHON} cannot import numpy and pytest; the Python binding test is skipped")
endif()
