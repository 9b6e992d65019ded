#!/usr/bin/env bash
# CTest Bench.McuTargets: runs bench/mcu/run.sh --json and checks the Cortex-M4F targets
# (instructions per predict / GNSS update / magnetometer update, flash, static RAM + stack,
# heap). Exits 77 (skipped) when the cross toolchain or QEMU is not installed.
#   check_targets.sh [BUILD_DIR [REPLAY_DATASET IMUNAV]]
# With a dataset also the online engine's replay (run.sh --replay) and its targets (issue:
# within 0.05 m and 0.1 deg of the host's float run, under 10 % of a 180 MHz core, static RAM +
# stack under 64 KiB, flash under 256 KiB, no heap).
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build-bench/bench/mcu}"
replay=()
[ $# -ge 3 ] && replay=(--replay "$2" --imunav "$3")
json="$("$here/run.sh" --json --build-dir "$build" "${replay[@]}")"
rc=$?
[ $rc -eq 77 ] && { echo "skipped: cross toolchain or qemu-system-arm not installed"; exit 77; }
[ $rc -ne 0 ] && { echo "run.sh failed ($rc)"; exit 1; }
echo "$json"
get() { echo "$json" | sed -n "s/^ *\"$1\": *\([0-9.]*\).*/\1/p"; }
fail=0
check() {  # name value limit
  if awk -v v="$2" -v l="$3" 'BEGIN { exit !(v <= l) }'; then
    echo "ok   $1 = $2 (<= $3)"
  else
    echo "FAIL $1 = $2 (target <= $3)"
    fail=1
  fi
}
check predict_instructions "$(get predict_instructions)" 6000
check gnss_update_instructions "$(get gnss_update_instructions)" 12000
check mag_update_instructions "$(get mag_update_instructions)" 8000
check flash_bytes "$(get flash_bytes)" 65536
check static_ram_plus_stack_bytes "$(( $(get static_ram_bytes) + $(get stack_bytes) ))" 16384
check heap_bytes "$(get heap_bytes)" 0
if [ ${#replay[@]} -gt 0 ]; then
  rows="$(get replay_rows_navigating)"
  if [ "${rows:-0}" -gt 100 ]; then echo "ok   replay_rows_navigating = $rows (> 100)"; else echo "FAIL replay_rows_navigating = $rows"; fail=1; fi
  check replay_max_horiz_diff_m "$(get replay_max_horiz_diff_m)" 0.05
  check replay_max_yaw_diff_deg "$(get replay_max_yaw_diff_deg)" 0.1
  check replay_cpu_share "$(get replay_cpu_share)" 0.10
  check replay_cpu_share_cycles "$(get replay_cpu_share_cycles)" 0.10
  check replay_flash_bytes "$(get replay_flash_bytes)" 262144
  check replay_static_ram_plus_stack_bytes "$(( $(get replay_static_ram_bytes) + $(get replay_stack_bytes) ))" 65536
  check replay_heap_bytes "$(get replay_heap_bytes)" 0
fi
exit $fail
