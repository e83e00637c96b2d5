# Parity of the C++ runtime with the PyTorch reference. The tiny fixtures are committed
# (tests/data/parity, run by the unit tests); the paper-size ones (d 256, 8 heads, 4 + 4
# layers, ~32 MB each) are generated here at test time when HDC_PYTHON imports torch
# (tests/python.cmake decides that).
if(HDC_PYTHON_HAS_TORCH)
  add_test(NAME "parity: generate paper-size fixtures"
           COMMAND ${HDC_PYTHON} -m hdc_training.fixtures --out ${PROJECT_BINARY_DIR}/parity --set paper
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/training)
  set_tests_properties("parity: generate paper-size fixtures" PROPERTIES
    FIXTURES_SETUP hdc_paper_parity LABELS parity TIMEOUT 300)
  add_test(NAME "parity: paper-size forward and streaming" COMMAND hdc_unit_tests "[.paper]" --warn NoTests)
  set_tests_properties("parity: paper-size forward and streaming" PROPERTIES
    FIXTURES_REQUIRED hdc_paper_parity LABELS parity TIMEOUT 120)
endif()
