# Unitree H1 low-level adapter.
#   lib/*.cpp           → static library hdc_h1_sdk: messages, CRC, phases, safety, RT loop,
#                         transports — everything testable without the vendor SDK
#   hdc-h1-deploy.cpp   → the deployment executable (dry run against a fake robot without the SDK)
#   sdk/*.cpp           → the Unitree SDK2 (DDS) transport, only with -DHDC_WITH_UNITREE_SDK2=ON
# tests/h1_sdk.cmake adds this folder itself when the examples are off (sanitizer build).
if(TARGET hdc_h1_sdk)
  return()
endif()
option(HDC_WITH_UNITREE_SDK2 "Publish LowCmd through the Unitree SDK2 (needs unitree_sdk2 installed)" OFF)

find_package(Threads REQUIRED)
file(GLOB HDC_H1_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp)
add_library(hdc_h1_sdk STATIC ${HDC_H1_SOURCES})
add_library(hdc::h1_sdk ALIAS hdc_h1_sdk)
target_include_directories(hdc_h1_sdk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/lib)
target_link_libraries(hdc_h1_sdk PUBLIC hdc::hdc Threads::Threads)

add_executable(hdc-h1-deploy hdc-h1-deploy.cpp)
target_link_libraries(hdc-h1-deploy PRIVATE hdc_h1_sdk hdc::cli)
if(HDC_WITH_UNITREE_SDK2)
  # unitree_sdk2 installs a CMake package with the target unitree_sdk2 (CycloneDDS inside).
  find_package(unitree_sdk2 QUIET)
  if(NOT unitree_sdk2_FOUND)
    message(FATAL_ERROR "HDC_WITH_UNITREE_SDK2=ON but the unitree_sdk2 CMake package was not found; "
                        "install https://github.com/unitreerobotics/unitree_sdk2 and set CMAKE_PREFIX_PATH, "
                        "or configure with -DHDC_WITH_UNITREE_SDK2=OFF (dry runs only)")
  endif()
  target_sources(hdc-h1-deploy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/sdk/unitree_transport.cpp)
  target_link_libraries(hdc-h1-deploy PRIVATE unitree_sdk2)
  target_compile_definitions(hdc-h1-deploy PRIVATE HDC_WITH_UNITREE_SDK2=1)
endif()
