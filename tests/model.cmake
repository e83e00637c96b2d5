# The model / controller C API seen from C99 (tests/c/test_model_capi.c).
hdc_add_c_test(hdc_c_model_api_test c/test_model_capi.c "model capi")

# Allocation-free hot path, proved with both the counting operator new (alloc_counter) and
# Eigen's own malloc guard. EIGEN_RUNTIME_NO_MALLOC changes Eigen's inline functions, so every
# TU of this executable — including the model sources, compiled again here rather than taken
# from hdc_core — sees the same definition (no ODR mix). eigen_guard.h turns Eigen's assert
# into an exception so the test can also show the guard is live.
file(GLOB HDC_MODEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/model_*.cpp)
add_executable(hdc_nomalloc_tests main.cpp alloc_counter.cpp nomalloc/test_nomalloc.cpp
  ${PROJECT_SOURCE_DIR}/src/safetensors.cpp ${PROJECT_SOURCE_DIR}/src/input_file.cpp
  ${PROJECT_SOURCE_DIR}/src/json_intake.cpp ${HDC_MODEL_SOURCES})
target_include_directories(hdc_nomalloc_tests PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(hdc_nomalloc_tests PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json Catch2::Catch2)
target_compile_definitions(hdc_nomalloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC
  HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_compile_options(hdc_nomalloc_tests PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/nomalloc/eigen_guard.h)
catch_discover_tests(hdc_nomalloc_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "nomalloc: " PROPERTIES LABELS unit)

# The controller under faults through the C API, from C99 (tests/c/test_controller_faults.c).
hdc_add_c_test(hdc_c_controller_faults_test c/test_controller_faults.c "controller faults")

# No allocation on hdc_controller_step's fault paths, through libhdc.so (tests/capi/).
add_executable(hdc_capi_alloc_tests main.cpp alloc_counter.cpp capi/test_capi_alloc.cpp)
target_link_libraries(hdc_capi_alloc_tests PRIVATE hdc::capi Catch2::Catch2)
target_compile_definitions(hdc_capi_alloc_tests PRIVATE HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
catch_discover_tests(hdc_capi_alloc_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "capi: " PROPERTIES LABELS unit)
