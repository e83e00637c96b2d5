# bench_robot needs the robot files of the source tree.
if(TARGET bench_robot)
  target_compile_definitions(bench_robot PRIVATE HDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
