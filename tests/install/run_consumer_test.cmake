# Run by ctest (tests/install.cmake) with -P. Fails (FATAL_ERROR) with the step that broke.
cmake_minimum_required(VERSION 3.25)
set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

# Every command runs in WORK_DIR (outside the source tree) without HDC_DATA_DIR.
function(run step)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=HDC_DATA_DIR ${ARGN} WORKING_DIRECTORY ${WORK_DIR}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${step} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${step}: ok")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
# A command that must fail with `expected` in its stderr.
function(run_fails step expected)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(FIND "${err}" "${expected}" at)
  if(rc EQUAL 0 OR at LESS 0)
    message(FATAL_ERROR "${step}: expected a failure naming '${expected}', got (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${step}: ok")
endfunction()

run("install into ${prefix}" ${CMAKE_COMMAND} --install ${HDC_BINARY_DIR} --prefix ${prefix})
file(REAL_PATH ${prefix} real_prefix)

# The tools built, the robots, the shipped weights and the demo motions.
foreach(f ${HDC_TOOLS})
  if(NOT EXISTS ${prefix}/bin/${f})
    message(FATAL_ERROR "${f} was built but not installed into ${prefix}/bin")
  endif()
endforeach()
file(GLOB shipped RELATIVE ${HDC_SOURCE_DIR} ${HDC_SOURCE_DIR}/weights/*.safetensors)
foreach(f ${shipped} robots/h1/h1.json robots/h1/h1.xml robots/h1/h1.urdf motions/manifest.json)
  file(GLOB installed ${prefix}/*/hdc/${f})
  if(NOT installed)
    message(FATAL_ERROR "${f} is not installed under ${prefix}/<datadir>/hdc")
  endif()
endforeach()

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

# examples/c built with docs/quickstart.md's command (-Wl,-rpath from the libdir variable) runs
# from WORK_DIR, and without --robot finds the spec in the prefix next to libhdc.so.
run("cc hdc_c_example.c $(pkg-config ...) -Wl,-rpath,$(pkg-config --variable=libdir hdc)" ${CMAKE_C_COMPILER}
    -std=c99 ${HDC_SOURCE_DIR}/examples/c/hdc_c_example.c -o ${WORK_DIR}/hdc-c-example ${cflags} ${libs}
    -Wl,-rpath,${libdir} -lm)
file(GLOB h1_model ${prefix}/*/hdc/weights/h1-3point.safetensors)
run("hdc-c-example (installed)" ${WORK_DIR}/hdc-c-example ${h1_model} --ticks 5)
string(FIND "${last_output}" "(${real_prefix}/" at)
if(at LESS 0)
  message(FATAL_ERROR "hdc-c-example did not read the robot spec from the prefix ${real_prefix}:\n${last_output}")
endif()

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
        ${HDC_PYTHON} -c "import hdc\np = hdc.data_path('robots/h1/h1.json')\nprint(hdc.__file__, hdc._lib._name, p, hdc.version(), hdc.Robot(p).name)")
    separate_arguments(got UNIX_COMMAND "${last_output}")
    list(GET got 0 module)
    list(GET got 1 library)
    list(GET got 2 spec)
    file(REAL_PATH ${module} module)
    file(REAL_PATH ${library} library)
    file(REAL_PATH ${spec} spec)
    foreach(p module library spec)
      string(FIND "${${p}}" "${real_prefix}/" at)
      if(NOT at EQUAL 0)
        message(FATAL_ERROR "import hdc: the ${p} ${${p}} is not under the install prefix ${real_prefix}")
      endif()
    endforeach()
    message(STATUS "${last_output}")
  endif()
endif()

# The installed hdc-track from a moved copy of the prefix, run outside the source tree: the robot
# and a model that only the copy holds come from the copy's share/hdc (next to its bin/).
if("hdc-track" IN_LIST HDC_TOOLS)
  set(moved ${WORK_DIR}/moved)
  file(COPY ${prefix}/ DESTINATION ${moved})
  file(REAL_PATH ${datadir} real_datadir)
  file(RELATIVE_PATH data_rel ${real_prefix} ${real_datadir})  # share/hdc
  set(moved_data ${moved}/${data_rel})
  file(REAL_PATH ${moved_data} moved_real)  # the tools name it through their resolved location
  file(COPY_FILE ${moved_data}/weights/h1-full.safetensors ${moved_data}/weights/only-in-the-copy.safetensors)
  run("moved hdc-track --policy only-in-the-copy" ${moved}/bin/hdc-track --policy only-in-the-copy
      --motion ${moved_data}/motions/train_00002_wave.csv --max-seconds 0.5)
  message(STATUS "${last_output}")
  # The copy's spec, broken, must be the one that fails (not the source tree's, which is intact),
  # and $HDC_DATA_DIR goes before a tool's own installed data.
  file(WRITE ${moved_data}/robots/h1/h1.json "{")
  run_fails("moved hdc-track reads the copy's robot spec" "${moved_real}/robots/h1/h1.json"
      ${CMAKE_COMMAND} -E env --unset=HDC_DATA_DIR ${moved}/bin/hdc-track --policy oracle
      --motion ${moved_data}/motions/train_00002_wave.csv --max-seconds 0.5)
  run_fails("HDC_DATA_DIR goes first" "${moved_data}/robots/h1/h1.json"
      ${CMAKE_COMMAND} -E env HDC_DATA_DIR=${moved_data} ${prefix}/bin/hdc-track --policy oracle
      --motion ${moved_data}/motions/train_00002_wave.csv --max-seconds 0.5)
endif()
