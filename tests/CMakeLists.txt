find_package(Catch2 2 REQUIRED)
include(Catch)

# All C++ unit tests: tests/unit/test_*.cpp into one Catch2 binary, one ctest entry per case.
file(GLOB HDC_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
add_executable(hdc_unit_tests main.cpp alloc_counter.cpp ${HDC_UNIT_TESTS})
target_link_libraries(hdc_unit_tests PRIVATE hdc::hdc hdc::cli Catch2::Catch2 nlohmann_json::nlohmann_json)
target_compile_definitions(hdc_unit_tests PRIVATE
  HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
catch_discover_tests(hdc_unit_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "unit: " PROPERTIES LABELS unit)

# A C99 program against libhdc.so (tests/c/), registered as ctest "c: NAME" (label unit).
function(hdc_add_c_test target source name)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${source})
  set_target_properties(${target} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Werror)
  target_link_libraries(${target} PRIVATE hdc::capi m)
  target_compile_definitions(${target} PRIVATE
    HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data" HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME "c: ${name}" COMMAND ${target})
  set_tests_properties("c: ${name}" PROPERTIES LABELS unit)
endfunction()

# The C API seen from C99.
hdc_add_c_test(hdc_c_api_test c/test_capi.c capi)
target_compile_definitions(hdc_c_api_test PRIVATE HDC_PROJECT_VERSION="${PROJECT_VERSION}")

# Further test groups (Python parity, simulation, ...) register themselves in tests/*.cmake.
# python.cmake comes first: it decides HDC_PYTHON_HAS_TORCH, which parity.cmake and
# train_e2e.cmake read (in glob order parity.cmake would run before it on a fresh configure).
include(${CMAKE_CURRENT_SOURCE_DIR}/python.cmake)
file(GLOB HDC_TEST_PARTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(REMOVE_ITEM HDC_TEST_PARTS ${CMAKE_CURRENT_SOURCE_DIR}/python.cmake)
foreach(part ${HDC_TEST_PARTS})
  include(${part})
endforeach()
