#!/usr/bin/env bash
# Closed-loop evaluation matrix for docs/results.md: every POLICY on the validation and
# held-out motion sets of scripts/make-motions.sh in the clean, dr and dr_noise settings.
#   scripts/eval-matrix.sh OUT_DIR POLICY... [-- SPLIT...]
#   POLICY = oracle | reference_pd | FILE.safetensors; SPLIT defaults to "val holdout".
# Writes OUT_DIR/LABEL-SPLIT-ENV.json (LABEL = oracle or the weights file's base name) and the
# table row as .txt (progress and errors in .log); an existing JSON is skipped, so a rerun continues. $JOBS evaluations run
# at once (default 1), $BUILD is the build folder, $SEED the evaluation seed (default 1),
# $ENVS overrides "clean dr dr_noise", $MAX_SECONDS scores only the first seconds of each motion.
set -euo pipefail
[ $# -ge 2 ] || { sed -n '2,9p' "$0" >&2; exit 2; }
root="$(cd "$(dirname "$0")/.." && pwd)"
out=$1; shift
policies=(); splits=(val holdout)
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; splits=("$@"); break; fi
  policies+=("$1"); shift
done
tool="${BUILD:-$root/build}/tools/hdc-eval"
[ -x "$tool" ] || { echo "eval-matrix: $tool not built" >&2; exit 1; }
mkdir -p "$out"
jobs_file="$out/.jobs"; : > "$jobs_file"
for p in "${policies[@]}"; do
  label=$(basename "$p" .safetensors)
  for s in "${splits[@]}"; do
    [ -d "$root/data/motions/$s" ] || { echo "eval-matrix: no motions in data/motions/$s (run scripts/make-motions.sh)" >&2; exit 1; }
    for e in ${ENVS:-clean dr dr_noise}; do
      j="$out/$label-$s-$e.json"
      [ -f "$j" ] && continue
      printf '%s\t%s\t%s\t%s\n' "$p" "$root/data/motions/$s" "$e" "$j" >> "$jobs_file"
    done
  done
done
echo "eval-matrix: $(wc -l < "$jobs_file") evaluations to run, ${JOBS:-1} at a time" >&2
# Each job writes to a temporary name and renames it, so an interrupted job is rerun.
while IFS=$'\t' read -r p m e j; do printf '%s\0%s\0%s\0%s\0' "$p" "$m" "$e" "$j"; done < "$jobs_file" |
  xargs -0 -n 4 -P "${JOBS:-1}" sh -c '
    "$0" --policy "$1" --motions "$2" --env "$3" --seed "'"${SEED:-1}"'" '"${MAX_SECONDS:+--max-seconds $MAX_SECONDS}"' --json "$4.tmp" > "${4%.json}.txt" 2> "${4%.json}.log" \
      && mv "$4.tmp" "$4" && echo "eval-matrix: $4" >&2' "$tool"
rm -f "$jobs_file"
