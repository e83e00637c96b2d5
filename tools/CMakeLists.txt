# The command-line tools (hdc-track, hdc-eval, hdc-collect, hdc-motions, hdc-soak,
# hdc-oracle-probe): one executable per hdc-*.cpp, each a thin main over hdc::sim.
file(GLOB HDC_TOOLS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hdc-*.cpp)
foreach(src ${HDC_TOOLS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hdc::sim)
endforeach()
# hdc-track --viewer, where GLFW was found (sim/CMakeLists.txt).
if(TARGET hdc::viewer)
  target_link_libraries(hdc-track PRIVATE hdc::viewer)
endif()
