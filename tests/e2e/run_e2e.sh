#!/usr/bin/env bash
# The whole offline-learning pipeline in CI time: procedural motions -> hdc-collect (pretrain
# and posttrain) -> two-stage training with configs/tiny.json -> export -> the C++ controller
# loads the weights (exported to RUNS_DIR/h1-3point.safetensors, the default of train_h1.sh)
# and tracks one simulated second in MuJoCo.
#   tests/e2e/run_e2e.sh SOURCE_DIR BUILD_DIR PYTHON
set -euo pipefail
src=$1; build=$2; py=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
tools=$build/tools
"$tools/hdc-motions" --out "$tmp/motions" --split train --count 2 --seed 11 --jobs 1 > /dev/null
for stage in pretrain posttrain; do
  "$tools/hdc-collect" --motions "$tmp/motions" --out "$tmp/$stage" --stage "$stage" --jobs 1 \
    --max-seconds 2 --episodes-per-shard 1 --seed 1 2> /dev/null
done
PYTHON=$py TRAIN_ARGS="--threads 1 --no-progress" \
  "$src/training/scripts/train_h1.sh" 3point "$tmp/pretrain" "$tmp/posttrain" "$src/training/configs/tiny.json" "$tmp/runs" > /dev/null
motion=$(ls "$tmp/motions"/*.csv | head -n 1)
# The CI-sized model may fall within the second: hdc-track then exits 3 (not tracked), still a
# complete run with its JSON; any other failure ends the test.
rc=0
"$tools/hdc-track" --policy "$tmp/runs/h1-3point.safetensors" --motion "$motion" --max-seconds 1 --json "$tmp/track.json" || rc=$?
[ "$rc" -eq 0 ] || [ "$rc" -eq 3 ] || { echo "e2e: hdc-track exited $rc" >&2; exit 1; }
"$py" - "$tmp/track.json" "$rc" <<'PY'
import json, math, sys
d = json.load(open(sys.argv[1]))
m = d["per_motion"][0]
assert (sys.argv[2] == "0") == m["success"], (sys.argv[2], m["success"])  # exit 3 exactly when not tracked
assert d["policy"].endswith("h1-3point.safetensors") or "h1-3point" in d["policy"], d["policy"]
assert m["total_frames"] == 51, m  # one simulated second at 50 Hz
assert m["frames"] >= 2, m
assert d["ticks"] == m["frames"] - 1, d["ticks"]  # no tick after the last frame
for k in ("mpjpe_g_mm", "mpjpe_mm", "tick_ms_p50"):
    assert d[k] is not None and math.isfinite(d[k]), (k, d[k])
print(f"e2e: tracked {m['frames']} of {m['total_frames']} frames, E_mpjpe {d['mpjpe_mm']:.1f} mm, "
      f"tick p50 {d['tick_ms_p50']:.3f} ms, success {m['success']}")
PY
