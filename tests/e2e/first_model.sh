#!/usr/bin/env bash
# Runs the fenced block of docs/training.md's section "Train your first model in five minutes"
# exactly as written, from a scratch copy of the repository root (build -> the build folder,
# training and robots -> the source tree), so the documented commands cannot drift from what
# works. Then checks what the section promises: the export under runs/, nothing written to
# weights/, and the tracker's success line.
#   tests/e2e/first_model.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$(cd "$1" && pwd); build=$(cd "$2" && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
awk '/^## Train your first model in five minutes/{s=1; next}
     s && /^## /{exit}
     s && /^```sh$/{b=1; next}
     b && /^```$/{exit}
     b' "$src/docs/training.md" > "$tmp/first.sh"
grep -q "hdc-track --policy runs/first.safetensors" "$tmp/first.sh" || {
  echo "first_model: no command block (with hdc-track --policy runs/first.safetensors) found in docs/training.md" >&2
  cat "$tmp/first.sh" >&2; exit 1; }
root=$tmp/root; mkdir "$root"
ln -s "$build" "$root/build"; ln -s "$src/training" "$root/training"; ln -s "$src/robots" "$root/robots"
cd "$root"
unset HDC_LIBRARY
start=$(date +%s)
bash -euo pipefail -x "$tmp/first.sh" > "$tmp/log" 2>&1 || { tail -n 40 "$tmp/log" >&2; exit 1; }
echo "first_model: the documented commands ran in $(( $(date +%s) - start )) s"
test -f runs/first.safetensors || { echo "first_model: runs/first.safetensors not written" >&2; exit 1; }
test ! -e weights || { echo "first_model: the commands wrote into weights/" >&2; exit 1; }
grep -q "^train_00000_punch: tracked after 51 of 51 frames" "$tmp/log" || {
  echo "first_model: hdc-track did not report the promised tracked second:" >&2; tail -n 20 "$tmp/log" >&2; exit 1; }
grep -A2 "^train_00000_punch:" "$tmp/log"
