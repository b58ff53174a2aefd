#!/usr/bin/env bash
# Regenerates tests/reference/*.json from the shipped cases (shrunk grids). Run only on purpose,
# and say in the commit message why the numbers changed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${NGF_BUILD_DIR:-$here/build}
cmake --build "$build" --target test_regression -j "$(nproc)"
cd "$here"
NGF_BLESS=1 "$build/tests/test_regression"
git -C "$here" diff --stat -- tests/reference || true
