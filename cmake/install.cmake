# Installation and the CMake package `hdc` (included by the top-level CMakeLists.txt once both
# libraries exist). find_package(hdc) gives
#   hdc::hdc   the C++ library (headers <hdc/...> + the static loaders libhdc_core.a); its
#              dependencies Eigen3, nlohmann_json and urdfdom are found through find_dependency
#   hdc::capi  libhdc.so, the C API; its header installs as <hdc.h>
# plus pkg-config files hdc.pc (C API) and hdc-cpp.pc (C++ library), the tools in bin/ and the
# data under share/hdc (hdc_DATA_DIR in the package): robots, shipped weights, demo motions.
# tests/install.cmake installs into a temporary prefix and builds consumers against it.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(HDC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/hdc CACHE STRING "Where hdcConfig.cmake installs")
mark_as_advanced(HDC_INSTALL_CMAKEDIR)

set_target_properties(hdc_core PROPERTIES EXPORT_NAME hdc)
set_target_properties(hdc_capi PROPERTIES EXPORT_NAME capi)
install(TARGETS hdc_core hdc_capi EXPORT hdcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/hdc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_SOURCE_DIR}/capi/hdc.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The data: share/hdc/robots, share/hdc/weights (the shipped models; their cards are
# docs/models/NAME.md), share/hdc/motions (the demo motions of examples/motions).
if(EXISTS ${PROJECT_SOURCE_DIR}/robots)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hdc/robots)
endif()
file(GLOB _hdc_weights ${PROJECT_SOURCE_DIR}/weights/*.safetensors)
install(FILES ${_hdc_weights} DESTINATION ${CMAKE_INSTALL_DATADIR}/hdc/weights)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/motions/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hdc/motions)

# hdc::data_path (src/data_path.cpp) looks for that data relative to the running binary, so a
# moved prefix still finds its own: bin → share/hdc, lib → share/hdc, then the source tree.
file(RELATIVE_PATH _hdc_data_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/hdc)
file(RELATIVE_PATH _hdc_data_from_lib ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_DATADIR}/hdc)
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/data_path.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  HDC_DATA_FROM_BINDIR="${_hdc_data_from_bin}" HDC_DATA_FROM_LIBDIR="${_hdc_data_from_lib}"
  HDC_DATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The tools and the installable examples, where built (they are defined in subdirectories,
# after this file: installed at the end of the configure step).
function(_hdc_install_programs)
  foreach(t hdc-track hdc-eval hdc-collect hdc-motions hdc-soak hdc-oracle-probe hdc-bench hdc-demo hdc-h1-deploy)
    if(TARGET ${t})
      install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _hdc_install_programs)

# The ctypes binding examples/python/hdc.py as the module `hdc`: on Debian <prefix>/lib/python3/
# dist-packages is on sys.path for the prefix /usr; for another prefix set PYTHONPATH to it (or
# point HDC_PYTHON_INSTALL_DIR at e.g. lib/python3.11/dist-packages, which Debian's python3
# reads under /usr/local). The installed copy knows where libhdc.so is, relative to itself.
set(HDC_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where cmake --install puts the Python module hdc.py (relative to the prefix)")
if(IS_ABSOLUTE "${HDC_PYTHON_INSTALL_DIR}")
  set(_hdc_py_dir "${HDC_PYTHON_INSTALL_DIR}")
else()
  set(_hdc_py_dir "${CMAKE_INSTALL_PREFIX}/${HDC_PYTHON_INSTALL_DIR}")
endif()
file(RELATIVE_PATH _hdc_py_libdir "${_hdc_py_dir}" "${CMAKE_INSTALL_FULL_LIBDIR}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/hdc.py)
file(READ ${PROJECT_SOURCE_DIR}/examples/python/hdc.py _hdc_py)
string(FIND "${_hdc_py}" "\n_INSTALLED_LIBDIR = None\n" _hdc_py_at)
if(_hdc_py_at LESS 0)
  message(FATAL_ERROR "examples/python/hdc.py lacks the line `_INSTALLED_LIBDIR = None` that install.cmake sets")
endif()
string(REPLACE "\n_INSTALLED_LIBDIR = None\n" "\n_INSTALLED_LIBDIR = \"${_hdc_py_libdir}\"\n" _hdc_py "${_hdc_py}")
file(WRITE ${PROJECT_BINARY_DIR}/python/hdc.py "${_hdc_py}")
install(FILES ${PROJECT_BINARY_DIR}/python/hdc.py DESTINATION ${HDC_PYTHON_INSTALL_DIR})

install(EXPORT hdcTargets NAMESPACE hdc:: DESTINATION ${HDC_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/hdcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/hdcConfig.cmake
  INSTALL_DESTINATION ${HDC_INSTALL_CMAKEDIR}
  PATH_VARS CMAKE_INSTALL_DATADIR)
# 0.x: minor versions may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hdcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hdcConfig.cmake ${PROJECT_BINARY_DIR}/hdcConfigVersion.cmake
  DESTINATION ${HDC_INSTALL_CMAKEDIR})

# pkg-config: paths relative to ${pcfiledir} so the installed tree can move.
file(RELATIVE_PATH HDC_PC_PREFIX_FROM_PCDIR
  ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
foreach(pc hdc hdc-cpp)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/${pc}.pc.in ${PROJECT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()
