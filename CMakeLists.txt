cmake_minimum_required(VERSION 3.25)
project(libhdc VERSION 0.1.0 LANGUAGES C CXX)

option(HDC_BUILD_TESTS "Build the tests" ON)
option(HDC_BUILD_EXAMPLES "Build the examples (examples/)" ON)
option(HDC_BUILD_BENCH "Build the benchmarks" ON)
option(HDC_WITH_MUJOCO "Build the simulation and data pipeline (sim/) and its tools (tools/)" ON)
option(HDC_SANITIZE "Build with -fsanitize=address,undefined" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(HDC_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized in libstdc++ (std::function, regex) under ASan.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)

# ---- hdc::hdc — the C++ library: headers in include/hdc plus the compiled loaders in src/
file(GLOB HDC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hdc_core STATIC ${HDC_SOURCES})
add_library(hdc::hdc ALIAS hdc_core)
target_include_directories(hdc_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hdc_core PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(hdc_core PUBLIC cxx_std_17)
# Parts of the library may need extra dependencies (urdfdom, ...): cmake/hdc_*.cmake add them.
file(GLOB HDC_PARTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/hdc_*.cmake)
foreach(part ${HDC_PARTS})
  include(${part})
endforeach()

# ---- libhdc.so — the C API; everything but hdc_* is hidden
file(GLOB HDC_CAPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/capi/*.cpp)
add_library(hdc_capi SHARED ${HDC_CAPI_SOURCES})
add_library(hdc::capi ALIAS hdc_capi)
set_target_properties(hdc_capi PROPERTIES
  OUTPUT_NAME hdc
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(hdc_capi PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/capi>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hdc_capi PRIVATE hdc_core nlohmann_json::nlohmann_json)
# Static parts linked into the .so must not leak their symbols either.
target_link_options(hdc_capi PRIVATE "LINKER:--exclude-libs,ALL" "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/capi/hdc.map")
set_target_properties(hdc_capi PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/capi/hdc.map)

# Installation: the CMake package hdc (hdc::hdc, hdc::capi) and pkg-config files.
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/install.cmake)

# The command-line convention of every program (tools/cli: CLI11); the tools, hdc-bench and
# the examples link it, hdc-h1-deploy also in the tests' build without the examples.
if(HDC_WITH_MUJOCO OR HDC_BUILD_EXAMPLES OR HDC_BUILD_BENCH OR HDC_BUILD_TESTS)
  add_subdirectory(tools/cli)
endif()
# The simulation and data pipeline (MuJoCo) and the command-line tools over it.
if(HDC_WITH_MUJOCO)
  add_subdirectory(sim)
  add_subdirectory(tools)
endif()
if(HDC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(HDC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HDC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
