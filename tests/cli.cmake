# The command-line convention of every program (docs/tools.md), one ctest per rule and program
# (label "cli"): -h exits 0 with a usage line and a line with a meaning for each option;
# --version exits 0 printing "TOOL libhdc VERSION"; an unknown option exits 2 with one line
# naming it; a missing input file exits 1 with one line naming it. Then hdc-track's status when
# the robot falls (3) and when it tracks (0), and progress redirected to a file: whole lines, no '\r'.
set(_cli ${CMAKE_CURRENT_LIST_DIR}/cli/run_cli.cmake)
set(_wave ${PROJECT_SOURCE_DIR}/examples/motions/train_00002_wave.csv)
set(_motions ${PROJECT_SOURCE_DIR}/examples/motions)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/cli-scratch)
file(MAKE_DIRECTORY ${_scratch})

# hdc_cli_tests(TOOL TARGET OPTIONS <flag or positional name>... MISSING <args with /nonexistent/...>)
function(hdc_cli_tests tool target)
  if(NOT TARGET ${target})
    return()
  endif()
  cmake_parse_arguments(PARSE_ARGV 2 A "" "" "OPTIONS;MISSING")
  set(exe "$<TARGET_FILE:${target}>")
  set(help "^usage: ${tool}[^\n]*\n[^\n]+\n")  # the usage line, then what the program does
  foreach(o IN LISTS A_OPTIONS)
    list(APPEND help "\n  ${o}( [^ \n]+)?  +[a-zA-Z(\"][^\n]+")  # the option, its value, its meaning
  endforeach()
  list(APPEND help "\n  -h, --help  +print" "\n  --version  +print" "\nexit status: 0 ")
  add_test(NAME "cli: ${tool} -h" COMMAND ${CMAKE_COMMAND} "-DCMD=${exe};-h" -DEXPECT_RC=0 "-DEXPECT_OUT=${help}" -P ${_cli})
  add_test(NAME "cli: ${tool} --version" COMMAND ${CMAKE_COMMAND} "-DCMD=${exe};--version" -DEXPECT_RC=0
    "-DEXPECT_OUT=^${tool} libhdc ${PROJECT_VERSION}\n$" -P ${_cli})
  add_test(NAME "cli: ${tool} unknown option" COMMAND ${CMAKE_COMMAND} "-DCMD=${exe};--no-such-option" -DEXPECT_RC=2
    "-DEXPECT_ERR=${tool}: unknown option '--no-such-option' (run ${tool} --help)" -P ${_cli})
  set(names "cli: ${tool} -h" "cli: ${tool} --version" "cli: ${tool} unknown option")
  if(A_MISSING)
    string(REGEX MATCH "/nonexistent/[^;]*" missing_path "${A_MISSING}")
    add_test(NAME "cli: ${tool} missing file" COMMAND ${CMAKE_COMMAND} "-DCMD=${exe};${A_MISSING}" -DEXPECT_RC=1
      "-DEXPECT_ERR=${missing_path}" -P ${_cli})
    list(APPEND names "cli: ${tool} missing file")
  endif()
  set_tests_properties(${names} PROPERTIES LABELS cli)
endfunction()

set(_sim_shared --policy --env --seed --max-seconds --json --obs-noise-level --sampling)
hdc_cli_tests(hdc-track hdc-track
  OPTIONS ${_sim_shared} --motion --fps --oracle-reference --trajectory --video --viewer --screenshot
  MISSING --policy reference_pd --motion /nonexistent/motion.csv)
hdc_cli_tests(hdc-eval hdc-eval
  OPTIONS ${_sim_shared} --motions --obs-noise-terms --policy-latency-ms --oracle-reference --dr-terms
  MISSING --policy reference_pd --motions /nonexistent/motions)
hdc_cli_tests(hdc-soak hdc-soak
  OPTIONS --policy --motions --motion --fps --minutes --env --seed --json --skip-failed --obs-noise-level --sampling
  MISSING --policy reference_pd --minutes 0.01 --motion /nonexistent/motion.csv)
hdc_cli_tests(hdc-collect hdc-collect
  OPTIONS --motions --out --stage --seed --jobs --episodes-per-shard --repeats --max-episodes --max-seconds
          --action-noise --action-noise-tau --obs-noise-level --no-dr --no-pushes --push-max-vel --dr-range
          --executor --executor-mix --sensing-oracle --drop-fallen --fall-trim-s --robot --scene --overwrite
  MISSING --motions /nonexistent/motions --out ${_scratch}/collect-missing --stage pretrain)
hdc_cli_tests(hdc-motions hdc-motions
  OPTIONS --out --count --seed --split --families --min-seconds --max-seconds --jobs --artifacts --robot --scene
          --list-families --overwrite
  MISSING --out ${_scratch}/motions-missing --count 1 --robot /nonexistent/h1.json)
hdc_cli_tests(hdc-oracle-probe hdc-oracle-probe
  OPTIONS --robot --scene --seconds --latency-ms --oracle-latency-ms --mass-scale --kp-scale --push --r-action
          --w-joint --w-tilt --dob
  MISSING --seconds 0.1 --scene /nonexistent/h1.xml)
hdc_cli_tests(hdc-bench hdc-bench
  OPTIONS --ticks --warmup --torch-ticks --model --no-torch --python --kernel --json --keep
  MISSING --no-torch --ticks 1 --warmup 0 --model /nonexistent/model.safetensors)
hdc_cli_tests(hdc-h1-deploy hdc-h1-deploy
  OPTIONS --dry-run --net --policy --motion --seed --latency-ms --spec --period --zero-torque --blend --manual-start
  MISSING --dry-run 0.1 --spec /nonexistent/h1.json)
hdc_cli_tests(hdc-demo hdc-demo OPTIONS --ticks --seed)
hdc_cli_tests(hdc-track-minimal hdc-track-minimal
  OPTIONS WEIGHTS.safetensors MOTION.csv ROBOT_SPEC.json
  MISSING ${PROJECT_SOURCE_DIR}/weights/h1-full.safetensors /nonexistent/motion.csv)

if(TARGET hdc-track)
  # reference_pd (PD on the reference, no balance) falls about 1.2 s into the wave; the oracle tracks it.
  add_test(NAME "cli: hdc-track exits 3 when the robot falls"
    COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:hdc-track>;--policy;reference_pd;--motion;${_wave};--max-seconds;3"
      -DEXPECT_RC=3 "-DEXPECT_OUT=^train_00002_wave: FAILED after" -P ${_cli})
  add_test(NAME "cli: hdc-track exits 0 when it tracks"
    COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:hdc-track>;--policy;oracle;--motion;${_wave};--max-seconds;2"
      -DEXPECT_RC=0 "-DEXPECT_OUT=^train_00002_wave: tracked after 101 of 101 frames" -P ${_cli})
  add_test(NAME "cli: hdc-eval progress in a log file"
    COMMAND ${CMAKE_COMMAND}
      "-DCMD=$<TARGET_FILE:hdc-eval>;--policy;reference_pd;--motions;${_motions};--max-seconds;0.5" -DEXPECT_RC=0
      -DERR_FILE=${_scratch}/eval.log "-DEXPECT_LOG=^hdc-eval: 0/3 \\(0 %\\)  failed 0  train_00000_punch\n;\nhdc-eval: 3/3 \\(100 %\\)  failed [0-3]  done\n$"
      -P ${_cli})
  add_test(NAME "cli: hdc-motions progress in a log file"
    COMMAND ${CMAKE_COMMAND}
      "-DCMD=$<TARGET_FILE:hdc-motions>;--out;${_scratch}/motions;--overwrite;--count;2;--min-seconds;2;--max-seconds;3"
      -DEXPECT_RC=0 -DERR_FILE=${_scratch}/motions.log "-DEXPECT_LOG=^hdc-motions: 2/2 \\(100 %\\)  train: kept, 0 rejected\n$" -P ${_cli})
  add_test(NAME "cli: hdc-collect progress in a log file"
    COMMAND ${CMAKE_COMMAND}
      "-DCMD=$<TARGET_FILE:hdc-collect>;--motions;${_motions};--out;${_scratch}/collect;--overwrite;--stage;pretrain;--max-episodes;2;--max-seconds;0.5"
      -DEXPECT_RC=0 -DERR_FILE=${_scratch}/collect.log "-DEXPECT_LOG=hdc-collect: 2/2 \\(100 %\\)  episodes" -P ${_cli})
  set_tests_properties("cli: hdc-track exits 3 when the robot falls" "cli: hdc-track exits 0 when it tracks"
    "cli: hdc-eval progress in a log file" "cli: hdc-motions progress in a log file" "cli: hdc-collect progress in a log file"
    PROPERTIES LABELS cli)
endif()
