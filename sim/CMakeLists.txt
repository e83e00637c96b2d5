# The simulation and data pipeline: MuJoCo adapter, domain randomization, oracle, motion
# generator, data collection, closed-loop evaluation and metrics → static library hdc_sim
# (target hdc::sim). The command-line tools in tools/ are thin mains over it.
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

file(GLOB HDC_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hdc_sim STATIC ${HDC_SIM_SOURCES})
add_library(hdc::sim ALIAS hdc_sim)
target_include_directories(hdc_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Tools write JSON manifests and reports; tool_support reads their command lines (hdc::cli).
target_link_libraries(hdc_sim PUBLIC hdc::hdc hdc::cli mujoco::mujoco nlohmann_json::nlohmann_json)
# Offscreen video (video.cpp): MuJoCo's renderer on a software OSMesa context.
find_library(HDC_OSMESA_LIB OSMesa REQUIRED)
target_link_libraries(hdc_sim PUBLIC ${HDC_OSMESA_LIB})
# The live viewer (viewer/, hdc-track --viewer): a GLFW window, only when GLFW is found
# (Debian: libglfw3-dev). Its own library, linked only into hdc-track: GLFW loads libGL at run
# time, apart from the OSMesa that hdc_sim's video links.
find_package(glfw3 3.3 QUIET)
if(glfw3_FOUND)
  add_library(hdc_viewer STATIC ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.cpp)
  add_library(hdc::viewer ALIAS hdc_viewer)
  target_include_directories(hdc_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
  target_link_libraries(hdc_viewer PUBLIC hdc::sim glfw)
  target_compile_definitions(hdc_viewer PUBLIC HDC_HAVE_VIEWER=1)
  message(STATUS "hdc-track --viewer: GLFW ${glfw3_VERSION}")
else()
  message(STATUS "hdc-track --viewer: off (GLFW not found; Debian: libglfw3-dev)")
endif()
