#!/usr/bin/env bash
# Sets up (installs, builds) and runs the whole CTest suite.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$here/scripts/setup.sh"
cd "${NGF_BUILD_DIR:-$here/build}"
exec ctest --output-on-failure -j "$(nproc)" "$@"
