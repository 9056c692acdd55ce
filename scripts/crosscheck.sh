#!/usr/bin/env bash
# Physics cross-check: carve the built-in demo models and the procedural cross-check models
# (`keel shapes top-rounded|top-sharp|keel-boat|narrow-figure`, small voids), validate each
# result with rapier3d (`keel validate`: every scenario against its theory), then rebuild the
# same scenarios in MuJoCo from scene.json and compare (engines with each other and with the
# theory; mujoco_check.json in each directory), and draw the figures.
# Usage: scripts/crosscheck.sh PYTHON [OUT_DIR]
#
# Known failures (printed, and counted apart). Each is pinned to exactly the checks that fail
# (validate/failures.py's names): the script fails if one of them starts passing, or fails
# anything else, so that the list stays true and a new failure is never taken for a known one:
#   top-rounded    both engines find the carved top's threshold rate near 110 rad/s where the
#                  Lagrange top (and keel spin's ω_min) say 64: on a rounded tip the fixed-point
#                  top does not describe the motion; the carved top falls at the default rate.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
python="${1:?usage: scripts/crosscheck.sh PYTHON [OUT_DIR]}"
out="${2:-$here/target/crosscheck}"
keel="$here/target/release/keel"
declare -A known_failures=(
  [top-rounded]="mujoco carved theory threshold_rate_rad_s|mujoco verdict|rapier theory threshold_rate_rad_s|rapier verdict"
)
cargo build --release --quiet
rm -rf "$out"
"$keel" demo --out "$out" --no-validate
models="$out/models"
mkdir -p "$models"
carve() { # NAME APP ARGS...
  local name="$1" app="$2"
  shift 2
  "$keel" shapes "$name" --out "$models/$name.obj" > /dev/null
  # Exit 5 (carved, goal missed) still writes the result, which the scenarios then judge.
  "$keel" "$app" "$models/$name.obj" --out "$out/$name" --void-vertices 1500 --quiet "$@" || [ $? -eq 5 ]
}
carve top-rounded spin
carve top-sharp spin
carve keel-boat float --draft 22
carve narrow-figure stand
passed=0
failed=0
known=0
for dir in "$out"/*/; do
  name="$(basename "$dir")"
  [ "$name" = models ] && continue
  echo "-- $name"
  ok=1
  start=$(date +%s)
  rc=0
  "$keel" validate "$dir" || rc=$?
  [ "$rc" -eq 0 ] || { echo "rapier: the carved body fails, or a theory check disagrees, in $name (exit $rc)"; ok=0; }
  # Exit 4 is a validation that ran and failed; anything else is not a known failure.
  [ "$rc" -eq 0 ] || [ "$rc" -eq 4 ] || { echo "keel validate could not check $name"; failed=$((failed + 1)); continue; }
  rc=0
  "$python" validate/mujoco_check.py "$dir" || rc=$?
  [ "$rc" -eq 0 ] || { echo "MuJoCo disagrees with rapier or with the theory in $name (exit $rc)"; ok=0; }
  [ "$rc" -le 1 ] || { echo "mujoco_check could not check $name"; failed=$((failed + 1)); continue; }
  "$keel" plot "$dir" > /dev/null || { echo "cannot draw the figures of $name"; failed=$((failed + 1)); continue; }
  found="$("$python" validate/failures.py "$dir" | paste -sd '|' -)" || { echo "cannot read the checks of $name"; failed=$((failed + 1)); continue; }
  echo "   ($(($(date +%s) - start)) s)"
  if [ -n "${known_failures[$name]+set}" ]; then
    if [ "$ok" -eq 1 ]; then
      echo "$name passes but is listed as a known failure: update scripts/crosscheck.sh"
      failed=$((failed + 1))
    elif [ "$found" != "${known_failures[$name]}" ]; then
      echo "$name fails other checks than its known failure: update scripts/crosscheck.sh or mend it"
      echo "   known:  ${known_failures[$name]}"
      echo "   failed: $found"
      failed=$((failed + 1))
    else
      echo "known failure: $name ($found; see scripts/crosscheck.sh)"
      known=$((known + 1))
    fi
  elif [ "$ok" -eq 1 ] && [ -z "$found" ]; then passed=$((passed + 1))
  else
    [ -z "$found" ] || echo "   failed: $found"
    failed=$((failed + 1))
  fi
done
echo "crosscheck: $passed passed, $failed failed, $known known failures"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
