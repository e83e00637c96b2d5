# hdc_cli — the command-line convention of every program (cli.h): options with meaning and
# default, -h/--help, --version, exit status 2 for a usage error, progress lines. Over CLI11
# (Debian's libcli11-dev, header-only; it ships CLI11Config.cmake with the target CLI11::CLI11).
# No MuJoCo: hdc-bench and hdc-h1-deploy link it in builds without the simulator.
find_package(CLI11 2.1 REQUIRED CONFIG)
add_library(hdc_cli STATIC cli.cpp)
add_library(hdc::cli ALIAS hdc_cli)
target_include_directories(hdc_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hdc_cli PUBLIC hdc::hdc PRIVATE CLI11::CLI11)
