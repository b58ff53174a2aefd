#!/usr/bin/env bash
# Sanitizer stage (CI, after scripts/test.sh): builds ngf and its tests with AddressSanitizer and
# UndefinedBehaviorSanitizer (-DNGF_SANITIZE=ON) in their own build directory and runs the CTest
# suite there (arguments go to ctest, e.g. `-L unit`). Every finding is fatal: the process exits
# 99, which fails its test (the stress smoke counts exit 99 and any sanitizer report as a failure
# and prints the report). Assumes scripts/setup.sh has installed the packages (CMake names any
# that is missing). Idempotent: a second call only rebuilds what changed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${NGF_SAN_BUILD_DIR:-$here/build-san}
start=$SECONDS

# -O1 with line tables only (-g1): the shortest build whose reports still name file and line.
# No NDEBUG, so Eigen's index assertions are checked as well.
if ! grep -qs '^NGF_SANITIZE:BOOL=ON$' "$build/CMakeCache.txt"; then
  cmake -S "$here" -B "$build" -DNGF_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" >/dev/null
fi
cmake --build "$build" -j "$(nproc)"

# Distinct exit code 99 (ngf itself uses 1, 2 and 3); leaks are findings too (LeakSanitizer).
# Options already in the environment are appended, so they win.
export ASAN_OPTIONS="halt_on_error=1:exitcode=99:detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=99${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

cd "$build"
rc=0
ctest --output-on-failure -j "$(nproc)" "$@" || rc=$?
echo "ngf sanitizer stage (ASan+UBSan, $build): $((SECONDS - start)) s, ctest exit $rc"
exit "$rc"
