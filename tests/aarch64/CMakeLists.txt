# The DiT tests (tests/unit/test_dit.cpp: kernel agreement, BF16 / INT8 against float32, tiny
# PyTorch parity) for AArch64, cross-compiled and run under qemu by scripts/test-aarch64.sh.
# A project of its own: the main build links urdfdom, and the installed liburdfdom-dev is the
# build machine's (arm64 would need Debian multiarch), so the library is built here without
# src/urdf_loader.cpp (the DiT does not use it) and src/data_path.cpp (it needs the install
# layout of cmake/install.cmake). Eigen, nlohmann-json and Catch2 are header-only: their
# headers are linked into the build tree, because adding /usr/include itself would mix the
# build machine's libc headers into the target's.
cmake_minimum_required(VERSION 3.25)
project(hdc_aarch64_tests LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

get_filename_component(HDC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(HDC_HEADER_ONLY ${CMAKE_BINARY_DIR}/header-only)
file(MAKE_DIRECTORY ${HDC_HEADER_ONLY})
foreach(dir /usr/include/eigen3/Eigen /usr/include/eigen3/unsupported /usr/include/nlohmann /usr/include/catch2)
  if(NOT IS_DIRECTORY ${dir})
    message(FATAL_ERROR "${dir} is missing (scripts/install-deps.sh installs it)")
  endif()
  get_filename_component(name ${dir} NAME)
  file(CREATE_LINK ${dir} ${HDC_HEADER_ONLY}/${name} SYMBOLIC)
endforeach()

file(GLOB HDC_SOURCES CONFIGURE_DEPENDS ${HDC_ROOT}/src/*.cpp)
list(REMOVE_ITEM HDC_SOURCES ${HDC_ROOT}/src/urdf_loader.cpp ${HDC_ROOT}/src/data_path.cpp)
add_library(hdc_core_aarch64 STATIC ${HDC_SOURCES})
target_include_directories(hdc_core_aarch64 PUBLIC ${HDC_ROOT}/include)
target_include_directories(hdc_core_aarch64 SYSTEM PUBLIC ${HDC_HEADER_ONLY})

add_executable(hdc_dit_tests ${HDC_ROOT}/tests/main.cpp ${HDC_ROOT}/tests/unit/test_dit.cpp)
target_link_libraries(hdc_dit_tests PRIVATE hdc_core_aarch64)
target_compile_definitions(hdc_dit_tests PRIVATE
  HDC_TEST_DATA_DIR="${HDC_ROOT}/tests/data"
  HDC_SOURCE_DIR="${HDC_ROOT}"
  HDC_BINARY_DIR="${CMAKE_BINARY_DIR}")
enable_testing()
add_test(NAME aarch64-dit COMMAND hdc_dit_tests)
