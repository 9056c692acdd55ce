#!/usr/bin/env bash
# Physics cross-check: carve the built-in demo models, validate each result with rapier3d
# (`keel validate`), then rebuild the same scenarios in MuJoCo from scene.json and compare.
# Usage: scripts/crosscheck.sh PYTHON [OUT_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
python="${1:?usage: scripts/crosscheck.sh PYTHON [OUT_DIR]}"
out="${2:-$here/target/crosscheck}"
keel="$here/target/release/keel"
cargo build --release --quiet
rm -rf "$out"
"$keel" demo --out "$out" --no-validate
passed=0
failed=0
for dir in "$out"/*/; do
  name="$(basename "$dir")"
  echo "-- $name"
  ok=1
  "$keel" validate "$dir" || { echo "rapier: the carved body fails in $name"; ok=0; }
  "$python" validate/mujoco_check.py "$dir" || { echo "MuJoCo disagrees with rapier in $name"; ok=0; }
  "$keel" plot "$dir" > /dev/null || { echo "cannot draw the figures of $name"; ok=0; }
  if [ "$ok" -eq 1 ]; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
done
echo "crosscheck: $passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
