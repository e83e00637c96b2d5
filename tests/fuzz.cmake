# Fuzz targets (tests/fuzz/fuzz_*.cpp, LLVMFuzzerTestOneInput).
#  - Every build: a replay binary per target runs the committed corpus as a ctest (label unit,
#    so the sanitizer CI build covers it).
#  - -DHDC_FUZZ=ON with clang: real libFuzzer binaries (fuzz_<name>) with ASan/UBSan; .ci/run
#    runs each for a bounded time (scripts/fuzz.sh).
option(HDC_FUZZ "Build libFuzzer targets (clang only)" OFF)
if(HDC_FUZZ)
  # Coverage instrumentation for the library code the targets exercise.
  target_compile_options(hdc_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()
file(GLOB HDC_FUZZ_TARGETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
foreach(src ${HDC_FUZZ_TARGETS})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "fuzz_" "" corpus ${name})
  add_executable(${name}_replay ${src} fuzz/replay_main.cpp)
  target_link_libraries(${name}_replay PRIVATE hdc::hdc)
  add_test(NAME "fuzz-replay: ${corpus}"
           COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${corpus})
  set_tests_properties("fuzz-replay: ${corpus}" PROPERTIES LABELS unit)
  if(HDC_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "HDC_FUZZ=ON needs clang (CXX=clang++)")
    endif()
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE hdc::hdc)
  endif()
endforeach()
