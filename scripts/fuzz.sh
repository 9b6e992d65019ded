#!/usr/bin/env bash
# Fuzzes the log and input parsers with libFuzzer + AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   scripts/fuzz.sh [seconds-per-target]      (default 30)
#
# Builds tests/fuzz (fuzz_imunav_bin, fuzz_ubx, fuzz_nmea, fuzz_csv, fuzz_config, fuzz_ulog, fuzz_phone, fuzz_ros2) with clang into
# build-fuzz (override with IMUNAV_FUZZ_BUILD), seeds each from tests/data/fuzz-seeds/<target>/,
# and runs it for the given time. Every crash, leak or timeout input libFuzzer finds is copied to
# tests/data/fuzz-regressions/<target>/, where tests/io/fuzz_regressions.cpp replays it in the
# normal test suite: fix the bug, keep the file. Exit status 1 if anything was found.
set -euo pipefail

secs="${1:-30}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${IMUNAV_FUZZ_BUILD:-$root/build-fuzz}"
targets=(imunav_bin ubx nmea csv config ulog phone ros2)

if ! grep -q "IMUNAV_FUZZ" "$root/CMakeLists.txt"; then
  echo "fuzz.sh: the top-level CMakeLists.txt does not know IMUNAV_FUZZ; add:" >&2
  echo '  option(IMUNAV_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; scripts/fuzz.sh)" OFF)' >&2
  echo '  if(IMUNAV_FUZZ)' >&2
  echo '    add_subdirectory(tests/fuzz)' >&2
  echo '  endif()' >&2
  exit 2
fi
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install -y clang libclang-rt-14-dev)" >&2; exit 2; }

sanitize="-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DIMUNAV_FUZZ=ON -DIMUNAV_BUILD_TESTS=OFF -DCMAKE_CXX_FLAGS="$sanitize" >/dev/null
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
found=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  artifacts="$build/artifacts/$t"
  mkdir -p "$corpus" "$artifacts"
  cp -n "$root/tests/data/fuzz-seeds/$t"/* "$corpus"/ 2>/dev/null || true
  exe="$(find "$build" -type f -name "fuzz_$t" -perm -u+x | head -n 1)"
  echo "== fuzz_$t for ${secs} s (corpus $corpus)"
  set +e
  "$exe" -max_total_time="$secs" -max_len=4096 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "$corpus" 2>"$build/fuzz_$t.log"
  rc=$?
  set -e
  grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb)|Done [0-9]+ runs" "$build/fuzz_$t.log" || true
  shopt -s nullglob
  crashers=("$artifacts"/crash-* "$artifacts"/leak-* "$artifacts"/timeout-* "$artifacts"/oom-*)
  shopt -u nullglob
  if [ "$rc" -ne 0 ] || [ "${#crashers[@]}" -gt 0 ]; then
    found=1
    mkdir -p "$root/tests/data/fuzz-regressions/$t"
    for c in "${crashers[@]}"; do cp "$c" "$root/tests/data/fuzz-regressions/$t/"; done
    echo "fuzz_$t: FOUND a problem (exit $rc); inputs copied to tests/data/fuzz-regressions/$t/; log: $build/fuzz_$t.log" >&2
    grep -m 20 -E "ERROR|SUMMARY|runtime error|#[0-9] " "$build/fuzz_$t.log" >&2 || true
    rm -f "${crashers[@]}"
  fi
done
exit "$found"
