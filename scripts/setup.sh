#!/usr/bin/env bash
# Installs the Debian packages ngf needs (skipping what is present), then configures and builds.
# Idempotent: a second call only rebuilds what changed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${NGF_BUILD_DIR:-$here/build}

pkgs=(g++ cmake make pkg-config libsundials-dev libsuitesparse-dev libeigen3-dev libhdf5-dev
      libfmt-dev libgtest-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
      python3-numpy python3-matplotlib python3-h5py)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "ngf setup: installing ${missing[*]}" >&2
  if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

build_type=${NGF_BUILD_TYPE:-Release}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE="$build_type" ${NGF_CMAKE_ARGS:-} >/dev/null
fi
cmake --build "$build" -j "$(nproc)"
