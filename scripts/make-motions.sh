#!/usr/bin/env bash
# Generates the standard motion sets into data/motions/{train,val,holdout} (data/ is not
# tracked). Usage: scripts/make-motions.sh [BUILD_DIR] [JOBS]
#   train   400 motions, seed 1, all families but the held-out ones, tempo outside the mid band
#   val      60 motions, seed 2, same families, tempo inside the mid band (disjoint seeds)
#   holdout  40 motions, seed 3, only the held-out families (violin, swim)
#   val-art, holdout-art  the same motions as raw retargeting outputs (--artifacts 1: frozen
#            root with unsupported leg motion, jitter, limit overshoot, abrupt start, 24-120 fps)
# See docs/motions.md for what each split contains and how the motions are made valid. A rerun
# replaces the sets (--overwrite: refused for a folder with files hdc-motions did not write).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
jobs="${2:-2}"
tool="$build/tools/hdc-motions"
[[ -x "$tool" ]] || { echo "make-motions: $tool not built (cmake --build $build --target hdc-motions)" >&2; exit 1; }
out="$root/data/motions"
"$tool" --out "$out/train"   --split train   --count 400 --seed 1 --jobs "$jobs" --overwrite
"$tool" --out "$out/val"     --split val     --count 60  --seed 2 --jobs "$jobs" --overwrite
"$tool" --out "$out/holdout" --split holdout --count 40  --seed 3 --jobs "$jobs" --overwrite
"$tool" --out "$out/val-art"     --split val     --count 60 --seed 2 --jobs "$jobs" --overwrite --artifacts 1
"$tool" --out "$out/holdout-art" --split holdout --count 40 --seed 3 --jobs "$jobs" --overwrite --artifacts 1
echo "make-motions: motion sets in $out"
