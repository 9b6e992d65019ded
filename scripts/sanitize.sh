#!/usr/bin/env bash
# Builds the project with AddressSanitizer + UndefinedBehaviorSanitizer and runs the tests.
#
#   scripts/sanitize.sh [ctest arguments...]     e.g. scripts/sanitize.sh -L 'io|fusion'
#
# Configures build-sanitize (override with IMUNAV_SANITIZE_BUILD) as RelWithDebInfo with
# -fsanitize=address,undefined -fno-omit-frame-pointer (benchmarks and the Python module off;
# per-test timeout 3600 s: the tuner tests run far slower), builds everything and runs ctest
# with the given arguments (default: the whole suite). Any sanitizer report aborts the
# test that triggered it (halt_on_error), so a clean run is exit status 0.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${IMUNAV_SANITIZE_BUILD:-$root/build-sanitize}"
jobs="${IMUNAV_JOBS:-$(nproc)}"

# The Python module is off: Debian's python3 is not built with AddressSanitizer and aborts when
# it loads an instrumented extension (python/tests run in the normal suite).
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer" -DIMUNAV_BUILD_BENCH=OFF \
  -DIMUNAV_BUILD_PYTHON=OFF -DIMUNAV_TEST_TIMEOUT=3600 >/dev/null
cmake --build "$build" -j"$jobs"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$build" --output-on-failure -j"$jobs" "$@"
