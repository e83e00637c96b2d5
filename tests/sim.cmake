# Simulation tests: tests/sim/test_*.cpp, linked with the simulation library hdc::sim (label "sim").
if(TARGET hdc_sim)
  file(GLOB HDC_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_*.cpp)
  if(HDC_SIM_TESTS)
    add_executable(hdc_sim_tests main.cpp ${HDC_SIM_TESTS})
    target_link_libraries(hdc_sim_tests PRIVATE hdc_sim Catch2::Catch2)
    target_compile_definitions(hdc_sim_tests PRIVATE
      HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      HDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
    catch_discover_tests(hdc_sim_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "sim: " PROPERTIES LABELS sim)
  endif()
endif()
