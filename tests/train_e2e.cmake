# Offline learning end to end in CI time (tests/e2e/run_e2e.sh): collect -> train (tiny.json)
# -> export -> track one simulated second with the C++ controller. Needs the MuJoCo tools and
# Debian's torch (HDC_PYTHON_HAS_TORCH from python.cmake, which tests/CMakeLists.txt includes first).
if(HDC_PYTHON_HAS_TORCH AND TARGET hdc-collect AND TARGET hdc-track AND TARGET hdc-motions)
  add_test(NAME "e2e: collect, train, export, track"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/run_e2e.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${HDC_PYTHON})
  set_tests_properties("e2e: collect, train, export, track" PROPERTIES LABELS "sim;python" TIMEOUT 600)
endif()
# docs/training.md "Train your first model in five minutes": its command block, run as written
# (tests/e2e/first_model.sh extracts it from the doc), about 15 s.
if(HDC_PYTHON_HAS_TORCH AND TARGET hdc-collect AND TARGET hdc-track AND TARGET hdc-motions)
  add_test(NAME "e2e: first model (docs/training.md)"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/first_model.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties("e2e: first model (docs/training.md)" PROPERTIES LABELS "sim;python" TIMEOUT 300)
endif()
