#!/usr/bin/env bash
# Two-stage HDC training for one goal set, then export to RUNS_DIR/h1-GOAL.safetensors
# (docs/training.md).
#   training/scripts/train_h1.sh [--out FILE.safetensors] GOAL PRETRAIN_DATA POSTTRAIN_DATA [CONFIG] [RUNS_DIR]
#   e.g. training/scripts/train_h1.sh 3point data/pretrain data/posttrain   # -> runs/h1-3point.safetensors
# GOAL is 3point or full. Re-running continues an interrupted stage (--resume) and skips a
# finished one. Extra arguments for hdc_training.train go in $TRAIN_ARGS (e.g. "--threads 2").
# The export never goes to weights/ unless asked: --out FILE (e.g. --out weights/h1-3point.safetensors)
# names the file, $WEIGHTS_DIR the folder (FILE = $WEIGHTS_DIR/h1-GOAL.safetensors); RUNS_DIR defaults to runs/.
set -euo pipefail
usage() { sed -n '2,9p' "$0" >&2; exit 2; }
OUT=
if [ "${1:-}" = --out ]; then [ $# -ge 2 ] || usage; OUT=$2; shift 2; fi
[ $# -ge 3 ] || usage
GOAL=$1; PRE=$2; POST=$3
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
CONFIG=${4:-$ROOT/training/configs/cpu.json}
RUNS=${5:-$ROOT/runs}
PY=${PYTHON:-/usr/bin/python3}
export PYTHONPATH="$ROOT/training${PYTHONPATH:+:$PYTHONPATH}"
# Debian's OpenBLAS runs the small GEMMs of this model 2-6x faster with its own core
# detection than with the forced Haswell/L2 settings of this machine's environment.
unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE

stage() {  # stage NAME DATA [--init CKPT]
  local out=$RUNS/h1-$GOAL-$1 data=$2; shift 2
  if [ -f "$out/last.pt" ]; then
    if "$PY" -c "import json,sys; d=json.load(open(sys.argv[1])); t=[json.loads(l) for l in open(sys.argv[2])]; \
sys.exit(0 if t and t[-1]['step'] >= d['train']['steps'] else 1)" "$out/config.json" "$out/metrics.jsonl"; then
      echo "train_h1: $out already finished"; return
    fi
    "$PY" -m hdc_training.train --data "$data" --out "$out" --goal "$GOAL" --resume ${TRAIN_ARGS:-}
  else
    "$PY" -m hdc_training.train --config "$CONFIG" --data "$data" --out "$out" --goal "$GOAL" "$@" ${TRAIN_ARGS:-}
  fi
}
stage pre "$PRE"
stage post "$POST" --init "$RUNS/h1-$GOAL-pre/best.pt"
[ -n "$OUT" ] || OUT=${WEIGHTS_DIR:-$RUNS}/h1-$GOAL.safetensors
"$PY" -m hdc_training.export_run --run "$RUNS/h1-$GOAL-post" --out "$OUT"
