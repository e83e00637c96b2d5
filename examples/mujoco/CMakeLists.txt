# The smallest program over the simulation library (needs HDC_WITH_MUJOCO).
if(NOT TARGET hdc_sim)
  return()
endif()
add_executable(hdc-track-minimal track_minimal.cpp)
target_link_libraries(hdc-track-minimal PRIVATE hdc::sim)
