# Installation and the CMake package `hdc` (included by the top-level CMakeLists.txt once both
# libraries exist). find_package(hdc) gives
#   hdc::hdc   the C++ library (headers <hdc/...> + the static loaders libhdc_core.a); its
#              dependencies Eigen3, nlohmann_json and urdfdom are found through find_dependency
#   hdc::capi  libhdc.so, the C API; its header installs as <hdc.h>
# plus pkg-config files hdc.pc (C API) and hdc-cpp.pc (C++ library), and the robot
# descriptions under share/hdc/robots (hdc_DATA_DIR in the package).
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
if(EXISTS ${PROJECT_SOURCE_DIR}/robots)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hdc/robots)
endif()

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
