# An out-of-tree project that uses an installed libhdc (tests/install/run_consumer_test.cmake).
cmake_minimum_required(VERSION 3.25)
project(hdc_consumer LANGUAGES C CXX)
find_package(hdc 0.1 REQUIRED)

add_executable(consumer_cpp consumer.cpp)
target_link_libraries(consumer_cpp PRIVATE hdc::hdc)
target_compile_definitions(consumer_cpp PRIVATE HDC_ROBOTS_DIR="${hdc_ROBOTS_DIR}")

add_executable(consumer_c consumer.c)
set_target_properties(consumer_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(consumer_c PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(consumer_c PRIVATE hdc::capi)
target_compile_definitions(consumer_c PRIVATE HDC_ROBOTS_DIR="${hdc_ROBOTS_DIR}")
