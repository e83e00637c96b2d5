#!/usr/bin/env bash
# Checks the tracked tree against the rules of docs/architecture.md "Repository rules":
#   - every weights/NAME.safetensors is a shipped model with its card docs/models/NAME.md
#     (intermediate weights stay in runs/, never in git);
#   - the JSON kept under docs/results (the data behind the current tables) is at most 3 MB;
#   - comments and docs cite files of this repository (docs/design.md, docs/robot.md), not the
#     design or facts files outside it.
# Usage: scripts/check-tree.sh [REPO]; prints one line per violation, exits 1 if any.
set -euo pipefail
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
cd "$root"
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files() { git ls-files -- "$@"; }
else
  files() { find "$@" -type f 2>/dev/null | sed 's|^\./||'; }
fi
fail=0
for w in $(files weights | grep '\.safetensors$' || true); do
  name=$(basename "$w" .safetensors)
  [ -f "docs/models/$name.md" ] || { echo "check-tree: $w has no model card docs/models/$name.md (intermediate weights belong in runs/)"; fail=1; }
done
bytes=$(files docs/results | while read -r f; do [ -f "$f" ] && stat -c %s "$f"; done | awk '{s += $1} END {print s + 0}')
limit=$((3 * 1024 * 1024))
if [ "$bytes" -gt "$limit" ]; then
  echo "check-tree: docs/results holds $bytes bytes of tracked files, more than $limit (keep only the JSON behind current tables)"
  fail=1
fi
# Citations: the design is docs/design.md, the H1 facts are in docs/robot.md.
bad=$(files | grep -v '^scripts/check-tree.sh$' | grep -Ev '\.(safetensors|png|csv|json)$' |
      while read -r f; do [ -f "$f" ] && grep -HnE 'DESIGN\.md|(h1-)?facts §' "$f" || true; done)
if [ -n "$bad" ]; then
  echo "$bad" | sed 's/^/check-tree: cites a file outside the repository: /'
  fail=1
fi
[ "$fail" -eq 0 ] && echo "check-tree: ok"
exit "$fail"
