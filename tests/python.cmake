# The PyTorch reference's own tests (training/tests), label "python". Registered only when
# Debian's /usr/bin/python3 can import torch; otherwise the parity tests that need it are absent too.
set(HDC_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch for the reference and parity tests")
if(NOT DEFINED HDC_PYTHON_HAS_TORCH)
  execute_process(COMMAND ${HDC_PYTHON} -c "import torch, numpy, pytest"
                  RESULT_VARIABLE _hdc_py_rc OUTPUT_QUIET ERROR_QUIET)
  if(_hdc_py_rc EQUAL 0)
    set(HDC_PYTHON_HAS_TORCH ON CACHE BOOL "HDC_PYTHON imports torch")
  else()
    set(HDC_PYTHON_HAS_TORCH OFF CACHE BOOL "HDC_PYTHON imports torch")
  endif()
endif()
if(HDC_PYTHON_HAS_TORCH)
  add_test(NAME "python: training" COMMAND ${HDC_PYTHON} -m pytest -q -p no:cacheprovider
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/training)
  set_tests_properties("python: training" PROPERTIES LABELS python TIMEOUT 300)
else()
  message(STATUS "hdc: ${HDC_PYTHON} cannot import torch; Python reference tests are skipped")
endif()
