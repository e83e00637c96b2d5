# Run by ctest (tests/install.cmake) with -P. Fails (FATAL_ERROR) with the step that broke.
cmake_minimum_required(VERSION 3.25)
set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${step} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${step}: ok")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("install into ${prefix}" ${CMAKE_COMMAND} --install ${HDC_BINARY_DIR} --prefix ${prefix})

# Only the public headers install: the library's private headers (src/*.h) stay behind.
file(GLOB src_headers RELATIVE ${HDC_CONSUMER_SOURCE}/../../../src ${HDC_CONSUMER_SOURCE}/../../../src/*.h)
foreach(h ${src_headers})
  file(GLOB_RECURSE leaked ${prefix}/include/${h} ${prefix}/include/*/${h})
  if(leaked)
    message(FATAL_ERROR "private header src/${h} was installed: ${leaked}")
  endif()
endforeach()

# find_package(hdc) with nothing but the prefix (no path into the source or build tree).
run("configure consumer" ${CMAKE_COMMAND} -S ${HDC_CONSUMER_SOURCE} -B ${build} -G ${CMAKE_GENERATOR}
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
run("build consumer" ${CMAKE_COMMAND} --build ${build} -j2)
run("C++ consumer (hdc::hdc)" ${build}/consumer_cpp)
message(STATUS "${last_output}")
run("C consumer (hdc::capi)" ${build}/consumer_c)
message(STATUS "${last_output}")

# The C consumer once more through pkg-config only.
find_program(PKG_CONFIG pkg-config REQUIRED)
file(GLOB_RECURSE pc_file ${prefix}/*/hdc.pc)
list(LENGTH pc_file n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one installed hdc.pc under ${prefix}, found: ${pc_file}")
endif()
get_filename_component(pc_dir ${pc_file} DIRECTORY)
set(ENV{PKG_CONFIG_PATH} ${pc_dir})
run("pkg-config --modversion hdc" ${PKG_CONFIG} --modversion hdc)
execute_process(COMMAND ${PKG_CONFIG} --cflags hdc OUTPUT_VARIABLE cflags OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND ${PKG_CONFIG} --libs hdc OUTPUT_VARIABLE libs OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND ${PKG_CONFIG} --variable=libdir hdc OUTPUT_VARIABLE libdir OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND ${PKG_CONFIG} --variable=datadir hdc OUTPUT_VARIABLE datadir OUTPUT_STRIP_TRAILING_WHITESPACE)
separate_arguments(cflags UNIX_COMMAND "${cflags}")
separate_arguments(libs UNIX_COMMAND "${libs}")
run("cc consumer.c $(pkg-config --cflags --libs hdc)" ${CMAKE_C_COMPILER} -std=c99 -Wall -Wextra -Wpedantic -Werror
    ${cflags} -DHDC_ROBOTS_DIR="${datadir}/robots" ${HDC_CONSUMER_SOURCE}/consumer.c -o ${WORK_DIR}/consumer_c_pc
    ${libs} -Wl,-rpath,${libdir})
run("C consumer (pkg-config)" ${WORK_DIR}/consumer_c_pc)

# The ctypes module: `import hdc` with PYTHONPATH at the installed folder alone must find the
# installed libhdc (not the build tree's) and read the installed robot spec.
if(HDC_PYTHON)
  execute_process(COMMAND ${HDC_PYTHON} -c "import numpy" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    message(STATUS "import hdc: skipped (${HDC_PYTHON} has no numpy)")
  else()
    if(IS_ABSOLUTE "${HDC_PYTHON_INSTALL_DIR}")
      message(FATAL_ERROR "HDC_PYTHON_INSTALL_DIR=${HDC_PYTHON_INSTALL_DIR}: the install test needs it relative to the prefix")
    endif()
    set(pydir ${prefix}/${HDC_PYTHON_INSTALL_DIR})
    run("import hdc from ${pydir}" ${CMAKE_COMMAND} -E env --unset=HDC_LIBRARY PYTHONPATH=${pydir}
        ${HDC_PYTHON} -c "import hdc, sys\nr = hdc.Robot(sys.argv[1])\nprint(hdc.__file__, hdc._lib._name, hdc.version(), r.name)"
        ${datadir}/robots/h1/h1.json)
    separate_arguments(got UNIX_COMMAND "${last_output}")
    list(GET got 0 module)
    list(GET got 1 library)
    file(REAL_PATH ${prefix} real_prefix)
    file(REAL_PATH ${module} module)
    file(REAL_PATH ${library} library)
    foreach(p module library)
      string(FIND "${${p}}" "${real_prefix}/" at)
      if(NOT at EQUAL 0)
        message(FATAL_ERROR "import hdc: the ${p} ${${p}} is not under the install prefix ${real_prefix}")
      endif()
    endforeach()
    message(STATUS "${last_output}")
  endif()
endif()
