#!/usr/bin/env bash
# Sets up (installs, builds) and runs the default case, printing its summary.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$here/scripts/setup.sh"
exec "${NGF_BUILD_DIR:-$here/build}/ngf" run --out "${NGF_OUT:-$here/out/default}" "$@"
