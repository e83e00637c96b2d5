#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time,
# starting from the committed corpus (new inputs go to a scratch folder, not the repo).
# Usage: scripts/fuzz.sh [seconds per target, default 30] [build dir, default build-fuzz]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-30}
BUILD=${2:-build-fuzz}
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHDC_FUZZ=ON \
  -DHDC_BUILD_EXAMPLES=OFF -DHDC_BUILD_BENCH=OFF -DHDC_WITH_MUJOCO=OFF >/dev/null
targets=(fuzz_safetensors fuzz_hdc_config fuzz_motion_csv fuzz_robot_spec fuzz_json_intake)
cmake --build "$BUILD" -j"$(nproc)" --target "${targets[@]}"
for t in "${targets[@]}"; do
  corpus=tests/fuzz/corpus/${t#fuzz_}
  scratch="$BUILD/fuzz-corpus/${t#fuzz_}"
  mkdir -p "$scratch"
  echo "::: $t for ${SECONDS_PER_TARGET}s"
  status=0
  UBSAN_OPTIONS=halt_on_error=1 "$BUILD/tests/$t" -max_total_time="$SECONDS_PER_TARGET" -max_len=65536 \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$BUILD/" "$scratch" "$corpus" \
    >"$BUILD/$t.log" 2>&1 || status=$?
  grep -E "stat::number_of_executed_units|stat::new_units_added" "$BUILD/$t.log" || true
  if [ "$status" -ne 0 ]; then
    grep -E -A30 "ERROR|SUMMARY|runtime error" "$BUILD/$t.log" | head -60
    echo "fuzz: $t failed (status $status); the input is saved under $BUILD/ (crash-*, timeout-*, oom-*)"
    exit 1
  fi
done
echo "::: fuzzing passed"
