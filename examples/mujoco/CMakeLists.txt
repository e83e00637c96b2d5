# MuJoCo adapter, oracle and the simulation tools (hdc-track, hdc-eval, hdc-motions, hdc-collect).
#   lib/*.cpp          → static library hdc_mujoco (target hdc::mujoco)
#   tools/hdc-*.cpp    → one executable per file, linked with hdc_mujoco
if(NOT HDC_WITH_MUJOCO)
  return()
endif()
find_package(mujoco REQUIRED)
# Debian's mujocoConfig.cmake lists /usr/include/libqhull_r/ (libqhull-dev, which MuJoCo's public
# headers do not need); CMake rejects imported targets with missing include dirs, so drop those.
get_target_property(_hdc_mujoco_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_hdc_mujoco_kept "")
foreach(_dir IN LISTS _hdc_mujoco_inc)
  if(EXISTS "${_dir}")
    list(APPEND _hdc_mujoco_kept "${_dir}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_hdc_mujoco_kept}")

file(GLOB HDC_MUJOCO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp)
if(HDC_MUJOCO_SOURCES)
  add_library(hdc_mujoco STATIC ${HDC_MUJOCO_SOURCES})
  add_library(hdc::mujoco ALIAS hdc_mujoco)
  target_include_directories(hdc_mujoco PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/lib)
  target_link_libraries(hdc_mujoco PUBLIC hdc::hdc mujoco::mujoco)
  # Tools write JSON manifests and reports.
  target_link_libraries(hdc_mujoco PUBLIC nlohmann_json::nlohmann_json)
  target_compile_definitions(hdc_mujoco PUBLIC HDC_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots")
  # Offscreen video (lib/video.cpp): MuJoCo's renderer on a software OSMesa context.
  find_library(HDC_OSMESA_LIB OSMesa REQUIRED)
  target_link_libraries(hdc_mujoco PUBLIC ${HDC_OSMESA_LIB} nlohmann_json::nlohmann_json)

  file(GLOB HDC_MUJOCO_TOOLS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/hdc-*.cpp)
  foreach(src ${HDC_MUJOCO_TOOLS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE hdc_mujoco)
  endforeach()
endif()
