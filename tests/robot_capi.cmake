# The robot / observation C API seen from C99 (tests/c/test_robot_capi.c).
hdc_add_c_test(hdc_c_robot_api_test c/test_robot_capi.c "robot capi")
