# Packaging test: installs this build into a temporary prefix, then configures and builds an
# out-of-tree consumer (C++ via hdc::hdc, C via hdc::capi, and C again via pkg-config) against
# it and runs the programs, builds examples/c with the command docs/quickstart.md gives, runs
# the installed hdc-track from a moved copy of the prefix (its data found in the copy's
# share/hdc), and imports the installed Python module (`import hdc`, which must load the
# installed libhdc). Label "install". Not in sanitizer builds (the installed static library
# would need the sanitizer runtime in every consumer).
if(HDC_SANITIZE)
  return()
endif()
set(_hdc_installed_tools "")
foreach(t hdc-track hdc-eval hdc-collect hdc-motions hdc-soak hdc-oracle-probe hdc-bench hdc-demo hdc-h1-deploy)
  if(TARGET ${t})
    list(APPEND _hdc_installed_tools ${t})
  endif()
endforeach()
add_test(NAME "install: find_package(hdc) and pkg-config consumers"
  COMMAND ${CMAKE_COMMAND}
    -DHDC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DHDC_CONSUMER_SOURCE=${CMAKE_CURRENT_LIST_DIR}/install/consumer
    -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test
    -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}
    -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DCMAKE_GENERATOR=${CMAKE_GENERATOR}
    -DHDC_PYTHON=${HDC_PYTHON}
    -DHDC_PYTHON_INSTALL_DIR=${HDC_PYTHON_INSTALL_DIR}
    "-DHDC_TOOLS=${_hdc_installed_tools}"
    -DHDC_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -P ${CMAKE_CURRENT_LIST_DIR}/install/run_consumer_test.cmake)
set_tests_properties("install: find_package(hdc) and pkg-config consumers" PROPERTIES LABELS install TIMEOUT 300)
