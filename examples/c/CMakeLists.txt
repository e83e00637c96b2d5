# examples/c: a C99 program on the C API (libhdc.so), built warning-clean as strict C99.
add_executable(hdc-c-example hdc_c_example.c)
set_target_properties(hdc-c-example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(hdc-c-example PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(hdc-c-example PRIVATE hdc::capi m)
