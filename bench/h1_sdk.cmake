# Latency of the H1 adapter path per tick (decode, safety, encode, CRC) and of the safety layer.
if(TARGET hdc_h1_sdk)
  add_executable(bench_h1_adapter ${CMAKE_CURRENT_LIST_DIR}/h1_sdk/bench_h1_adapter.cpp)
  target_link_libraries(bench_h1_adapter PRIVATE hdc_h1_sdk benchmark::benchmark)
  target_compile_definitions(bench_h1_adapter PRIVATE HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
