# hdc-bench: control-tick latency, PyTorch comparison, memory and the bandwidth bound.
add_executable(hdc-bench ${CMAKE_CURRENT_SOURCE_DIR}/hdc_bench.cpp)
target_link_libraries(hdc-bench PRIVATE hdc::hdc hdc::cli nlohmann_json::nlohmann_json)
target_compile_definitions(hdc-bench PRIVATE HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
