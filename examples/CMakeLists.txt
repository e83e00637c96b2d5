add_executable(hdc-demo demo.cpp)
target_link_libraries(hdc-demo PRIVATE hdc::hdc hdc::cli)

# Each example folder with its own CMakeLists.txt (mujoco/, c/, h1_sdk/, ...) joins the build.
file(GLOB HDC_EXAMPLE_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${HDC_EXAMPLE_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
