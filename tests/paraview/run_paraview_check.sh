#!/usr/bin/env bash
# CTest entry point of the ParaView check of the XDMF files:
#   run_paraview_check.sh NGF_EXECUTABLE WORK_DIR
# Writes small results with NGF_EXECUTABLE into WORK_DIR (a steady and a transient split-bottom
# run, a steady and a transient 1D run), then opens each in pvbatch with check_paraview.py,
# which compares what ParaView's XDMF readers load with the HDF5 file and renders w_norm to a PNG
# (kept in the run's directory).
# Needs pvbatch (Debian: paraview, python3-paraview; $NGF_PVBATCH names another one), xvfb-run
# (xvfb, xauth) and h5py for /usr/bin/python3 (or $NGF_PYTHON). When they are missing: on CI
# (CI=true) it installs them with apt-get (sudo when not root); where that is impossible, or
# outside CI, it prints "SKIP: ..." and exits 77 (CTest's SKIP_RETURN_CODE).
set -uo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 NGF_EXECUTABLE WORK_DIR" >&2
  exit 2
fi
ngf=$1
work=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cases=$(cd "$here/../../cases" && pwd)
python=${NGF_PYTHON:-/usr/bin/python3}
pvbatch=${NGF_PVBATCH:-pvbatch}
packages="paraview python3-paraview xvfb xauth"

skip() {
  echo "SKIP: $*"
  exit 77
}

# What is missing, as Debian packages; empty when everything is there.
missing_packages() {
  local want=()
  command -v "$pvbatch" >/dev/null 2>&1 || want+=(paraview python3-paraview)
  command -v xvfb-run >/dev/null 2>&1 || want+=(xvfb)
  command -v xauth >/dev/null 2>&1 || want+=(xauth)
  "$python" -c 'import h5py' >/dev/null 2>&1 || want+=(python3-h5py python3-numpy)
  echo "${want[*]}"
}

# Installs the missing packages with apt-get; on failure sets `reason` and returns 1.
install_packages() {
  local sudo="" log="$work/apt-get.log"
  if ! command -v apt-get >/dev/null 2>&1; then
    reason="no apt-get on this machine"
    return 1
  fi
  if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
      reason="not root and no sudo"
      return 1
    fi
    sudo="sudo -n"  # never wait for a password
  fi
  echo "installing $* (log: $log)"
  export DEBIAN_FRONTEND=noninteractive
  if ! $sudo apt-get install -y -q --no-install-recommends "$@" >"$log" 2>&1; then
    # perhaps only the package lists are missing or stale
    if ! { $sudo apt-get update -q && $sudo apt-get install -y -q --no-install-recommends "$@"; } >>"$log" 2>&1; then
      reason="apt-get install $* failed (no network or no permission?): $(tail -n 2 "$log" | tr '\n' ' ')"
      return 1
    fi
  fi
  return 0
}

mkdir -p "$work" || exit 2
missing=$(missing_packages)
if [ -n "$missing" ]; then
  if [ "${CI:-}" = "true" ]; then
    reason=""
    # shellcheck disable=SC2086  # a list of package names
    install_packages $missing || skip "cannot install $missing: $reason"
    missing=$(missing_packages)
    [ -z "$missing" ] || skip "still missing after the install: $missing"
  else
    skip "missing $missing; install with: sudo apt-get install -y --no-install-recommends $packages python3-h5py"
  fi
fi

# The results to check: name, case file, --set overrides.
runs=(
  "split_bottom_steady|split_bottom.toml|grid.nr=40 grid.nz=20"
  "split_bottom_transient|split_bottom.toml|grid.nr=40 grid.nz=20 case.mode=transient solver.t_end=1 solver.n_out=5"
  "planar_shear_steady|planar_shear.toml|grid.n=50"
  "annular_transient|annular.toml|grid.n=50 case.mode=transient solver.t_end=1 solver.n_out=4"
)

failed=()
for entry in "${runs[@]}"; do
  IFS='|' read -r name case sets <<<"$entry"
  out="$work/$name"
  rm -rf "$out"
  args=(run "$cases/$case" --out "$out")
  for s in $sets; do args+=(--set "$s"); done
  if ! "$ngf" "${args[@]}" >"$work/$name.ngf.log" 2>&1; then
    echo "FAIL: $name: ngf ${args[*]} failed:"
    cat "$work/$name.ngf.log"
    failed+=("$name")
    continue
  fi
  # The X server of xvfb-run now and then refuses a connection (pvbatch then aborts with "bad X
  # server connection"): that is retried, any other failure is the check's.
  for attempt in 1 2 3 4; do
    xvfb-run -a -s "-screen 0 1024x768x24" "$pvbatch" "$here/check_paraview.py" "$out" >"$work/$name.check.log" 2>&1
    rc=$?
    grep -q "bad X server connection" "$work/$name.check.log" || break
    echo "$name: the X server refused pvbatch (attempt $attempt), again"
  done
  grep -E "^(ok|FAIL|ERROR|all checks|[0-9]+ mismatch)" "$work/$name.check.log"
  if [ "$rc" -ne 0 ]; then
    echo "FAIL: $name: check_paraview.py exited $rc; its output ($work/$name.check.log):"
    tail -n 30 "$work/$name.check.log"
    failed+=("$name")
  fi
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "ParaView check failed for: ${failed[*]}"
  exit 1
fi
echo "ParaView check passed for ${#runs[@]} results (pictures in $work/*/)"
exit 0
