# The version lives in three places that must agree: project(VERSION) here (SONAME, package
# and pkg-config versions), HDC_VERSION_MAJOR/MINOR/PATCH in capi/hdc.h (what a C program
# compiles against) and HDC_VERSION_STRING in include/hdc/version.h (what hdc_version() returns).
# capi/hdc_core.cpp checks the last two against each other at compile time; this checks the
# header macros against the project version at configure time.
file(STRINGS ${PROJECT_SOURCE_DIR}/capi/hdc.h _hdc_version_lines REGEX "^#define HDC_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(part MAJOR MINOR PATCH)
  set(_hdc_v "")
  foreach(line ${_hdc_version_lines})
    if(line MATCHES "^#define HDC_VERSION_${part} ([0-9]+)")
      set(_hdc_v ${CMAKE_MATCH_1})
    endif()
  endforeach()
  if(NOT _hdc_v STREQUAL "${PROJECT_VERSION_${part}}")
    message(FATAL_ERROR "capi/hdc.h has HDC_VERSION_${part} '${_hdc_v}' but CMakeLists.txt's project version is "
                        "${PROJECT_VERSION}: update capi/hdc.h and include/hdc/version.h together with it")
  endif()
endforeach()
file(STRINGS ${PROJECT_SOURCE_DIR}/include/hdc/version.h _hdc_version_string REGEX "^#define HDC_VERSION_STRING ")
if(NOT _hdc_version_string MATCHES "\"${PROJECT_VERSION}\"")
  message(FATAL_ERROR "include/hdc/version.h (${_hdc_version_string}) disagrees with the project version ${PROJECT_VERSION}")
endif()
