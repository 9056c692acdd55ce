#!/usr/bin/env bash
# keel's whole test suite: the Rust tests (release mode: the optimizer tests are heavy)
# and the MuJoCo cross-check of the physics harness.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

echo "== cargo fmt --check, cargo clippy"
cargo fmt --check
cargo clippy --release --all-targets -- -D warnings 2>&1

echo "== cargo test --release"
cargo test --release 2>&1

if [ -f validate/requirements.txt ] && [ -f validate/mujoco_check.py ]; then
  echo "== MuJoCo cross-check"
  venv="${KEEL_VENV:-$here/target/venv}"
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
  fi
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r validate/requirements.txt
  echo "== the tests that need the venv's Python (MuJoCo on the test scenes, trimesh on hollow.3mf)"
  KEEL_PYTHON="$venv/bin/python" cargo test --release --test sim_validate --test cli_exit -- --ignored 2>&1
  scripts/crosscheck.sh "$venv/bin/python"
fi
