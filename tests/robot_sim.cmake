# Robot simulation tests (tests/sim/test_fk_mujoco.cpp, test_home_pd.cpp) need only MuJoCo and
# hdc::hdc. While the MuJoCo adapter library hdc_mujoco does not exist, build them here;
# once it does, tests/sim.cmake compiles every tests/sim/test_*.cpp (these included) instead.
if(HDC_WITH_MUJOCO AND NOT TARGET hdc_mujoco)
  find_package(mujoco QUIET)
  if(TARGET mujoco::mujoco)
    # Debian's libmujoco-dev 2.2.2 names /usr/include/libqhull_r/ (from libqhull-dev, which it
    # does not depend on) as an include dir; CMake refuses a missing one. Keep only those that exist.
    get_target_property(_hdc_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
    set(_hdc_mj_inc_ok "")
    foreach(_dir ${_hdc_mj_inc})
      if(EXISTS "${_dir}")
        list(APPEND _hdc_mj_inc_ok "${_dir}")
      endif()
    endforeach()
    set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_hdc_mj_inc_ok}")
    add_executable(hdc_robot_sim_tests main.cpp
      ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_fk_mujoco.cpp ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_home_pd.cpp)
    target_link_libraries(hdc_robot_sim_tests PRIVATE hdc::hdc mujoco::mujoco Catch2::Catch2)
    target_compile_definitions(hdc_robot_sim_tests PRIVATE
      HDC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      HDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
    catch_discover_tests(hdc_robot_sim_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "sim: " PROPERTIES LABELS sim)
  endif()
endif()
