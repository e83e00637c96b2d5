# The robot / observation C API seen from C99 (tests/c/test_robot_capi.c).
add_executable(hdc_c_robot_api_test ${CMAKE_CURRENT_SOURCE_DIR}/c/test_robot_capi.c)
set_target_properties(hdc_c_robot_api_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(hdc_c_robot_api_test PRIVATE -Werror)
target_link_libraries(hdc_c_robot_api_test PRIVATE hdc::capi m)
target_compile_definitions(hdc_c_robot_api_test PRIVATE
  HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data" HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME "c: robot capi" COMMAND hdc_c_robot_api_test)
set_tests_properties("c: robot capi" PROPERTIES LABELS unit)
