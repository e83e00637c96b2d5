# hdc-track --viewer (label "viewer"): under Xvfb it tracks 1 s of the wave in real time in a
# window and writes the last frame, which must show the robot; without a display it exits 1 with
# one line. Where GLFW was not found, --viewer says so (exit 1).
if(NOT TARGET hdc-track)
  return()
endif()
set(_view_wave ${PROJECT_SOURCE_DIR}/examples/motions/train_00002_wave.csv)
set(_view_cli ${CMAKE_CURRENT_LIST_DIR}/cli/run_cli.cmake)
set(_view_track "$<TARGET_FILE:hdc-track>;--policy;oracle;--motion;${_view_wave};--max-seconds;1;--viewer")
if(TARGET hdc::viewer)
  find_program(HDC_XVFB_RUN xvfb-run)
  if(HDC_XVFB_RUN)
    set(_ppm ${CMAKE_CURRENT_BINARY_DIR}/viewer-last-frame.ppm)
    add_test(NAME "viewer: hdc-track --viewer under Xvfb shows the robot"
      COMMAND ${CMAKE_COMMAND} "-DCMD=${HDC_XVFB_RUN};-a;${_view_track};--screenshot;${_ppm}" -DPPM=${_ppm}
        -P ${CMAKE_CURRENT_LIST_DIR}/viewer/run_viewer.cmake)
    set_tests_properties("viewer: hdc-track --viewer under Xvfb shows the robot" PROPERTIES LABELS viewer TIMEOUT 120)
  else()
    message(STATUS "hdc: xvfb-run not found (Debian: xvfb); the viewer test is skipped")
  endif()
  add_test(NAME "viewer: hdc-track --viewer without a display"
    COMMAND ${CMAKE_COMMAND} "-DCMD=${CMAKE_COMMAND};-E;env;--unset=DISPLAY;--unset=WAYLAND_DISPLAY;${_view_track}"
      -DEXPECT_RC=1 "-DEXPECT_ERR=hdc-track: --viewer needs a display (DISPLAY is not set); use --video F.mp4" -P ${_view_cli})
else()
  add_test(NAME "viewer: hdc-track --viewer without GLFW"
    COMMAND ${CMAKE_COMMAND} "-DCMD=${_view_track}" -DEXPECT_RC=1 "-DEXPECT_ERR=built without GLFW" -P ${_view_cli})
endif()
add_test(NAME "viewer: hdc-track --viewer with --video is a usage error"
  COMMAND ${CMAKE_COMMAND} "-DCMD=${_view_track};--video;${CMAKE_CURRENT_BINARY_DIR}/viewer.mp4" -DEXPECT_RC=2
    "-DEXPECT_ERR=--viewer and --video cannot be combined" -P ${_view_cli})
add_test(NAME "viewer: hdc-track --screenshot needs --viewer"
  COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:hdc-track>;--policy;oracle;--motion;${_view_wave};--screenshot;${CMAKE_CURRENT_BINARY_DIR}/x.ppm"
    -DEXPECT_RC=2 "-DEXPECT_ERR=--screenshot needs --viewer" -P ${_view_cli})
get_property(_view_tests DIRECTORY PROPERTY TESTS)
list(FILTER _view_tests INCLUDE REGEX "^viewer: ")
set_tests_properties(${_view_tests} PROPERTIES LABELS viewer)
