#!/usr/bin/env bash
# Cortex-M4F bench: cross-compiles the filter core (fusion/, ErrorStateFilter<float>) for the
# STM32F446, runs it under QEMU (mps2-an386, -icount shift=0: one instruction per virtual ns)
# and prints one table; with --json the same figures as JSON.
#
#   bench/mcu/run.sh [--json] [--build-dir DIR] [--replay DATASET [--imunav PATH]]
#
# --replay DATASET also replays a recording (a dataset directory or a device log) through the
# online engine's C API (online/imunav_online.h) in float: `imunav online DATASET --stream`
# writes the replay stream with the host's float outputs, replay.cpp pushes it sample by
# sample under QEMU and compares; adds replay_rows, replay_max_horiz_diff_m,
# replay_max_yaw_diff_deg, replay_cpu_share (instructions per second of recording / 180e6),
# replay_max_push_instructions and the online image's flash, static RAM and stack.
#
# Needs (Debian): gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
# qemu-system-arm. Exits 77 when they are missing, 1 on any failure (build, a double-precision
# soft-float call in the image, a run that fails or traps, e.g. on heap use).
#
# Figures:
#   instructions per predict / GNSS update (position + velocity) / magnetometer update, exact
#     from the run (loop and call overhead subtracted);
#   estimated cycles = instructions x CPI, CPI = 2.0 (the middle of the 1.7-2.4 cycles per
#     instruction that the Cortex-M4 timing tables give for this load/store + FPU code on an
#     STM32F4 with flash wait states behind the ART accelerator);
#   CPU share of a 180 MHz core at 400 Hz predict + 100 Hz magnetometer + 10 Hz GNSS;
#   flash and static RAM of the same objects linked for the STM32F446 (stm32f446.ld);
#   peak stack (painted and scanned), heap (none: malloc traps, there is no _sbrk).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
json=0
build="$repo/build-bench/bench/mcu"
replay=""
imunav="${IMUNAV_CLI:-$repo/build/apps/imunav}"
while [ $# -gt 0 ]; do
  case "$1" in
    --json) json=1 ;;
    --build-dir) build="$2"; shift ;;
    --replay) replay="$2"; shift ;;
    --imunav) imunav="$2"; shift ;;
    *) echo "usage: $0 [--json] [--build-dir DIR] [--replay DATASET [--imunav PATH]]" >&2; exit 2 ;;
  esac
  shift
done
if [ -n "$replay" ]; then
  [ -e "$replay" ] || { echo "mcu: $replay: no such dataset or log" >&2; exit 2; }
  [ -x "$imunav" ] || { echo "mcu: $imunav: not an executable (build imunav, or give --imunav PATH)" >&2; exit 2; }
fi

CXX=arm-none-eabi-g++
CC=arm-none-eabi-gcc
for tool in $CXX $CC arm-none-eabi-nm arm-none-eabi-size qemu-system-arm; do
  command -v "$tool" > /dev/null || { echo "mcu: $tool not found (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)" >&2; exit 77; }
done
eigen=/usr/include/eigen3
[ -f "$eigen/Eigen/Core" ] || { echo "mcu: Eigen not found in $eigen" >&2; exit 77; }

mkdir -p "$build"
log="$build/build.log"
: > "$log"
arch=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
common=("${arch[@]}" -O2 -g ${IMUNAV_MCU_DEFINES:-} -ffunction-sections -fdata-sections -Wall -Wextra -Wdouble-promotion -Werror=double-promotion)
cxxflags=("${common[@]}" -std=c++17 -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit
          -DEIGEN_NO_MALLOC -DEIGEN_NO_DEBUG -DEIGEN_DONT_VECTORIZE -DEIGEN_MAX_STATIC_ALIGN_BYTES=0 -DNDEBUG
          -I"$repo/fusion/include" -I"$repo/online/include" -isystem "$eigen" -I"$here")
run() { echo "+ $*" >> "$log"; "$@" >> "$log" 2>&1 || { echo "mcu: build failed:" >&2; tail -40 "$log" >&2; exit 1; }; }

run $CXX "${cxxflags[@]}" -c "$here/mcu_bench.cpp" -o "$build/mcu_bench.o"
run $CC "${common[@]}" -std=c11 -I"$here" -c "$here/syscalls.c" -o "$build/syscalls.o"
run $CC "${arch[@]}" -c "$here/startup.S" -o "$build/startup.o"
objs=("$build/startup.o" "$build/mcu_bench.o" "$build/syscalls.o")
ldflags=("${arch[@]}" -nostartfiles --specs=nano.specs -Wl,--gc-sections -L"$here")
for board in mps2_an386 stm32f446; do
  run $CXX "${ldflags[@]}" -T "$here/$board.ld" -Wl,-Map="$build/$board.map" "${objs[@]}" -lm -o "$build/$board.elf"
done

# The same bench with the optional scale-factor states (ErrorStateFilter<float, ScaleFactors>).
run $CXX "${cxxflags[@]}" -DIMUNAV_MCU_SCALE_FACTORS=1 -c "$here/mcu_bench.cpp" -o "$build/mcu_bench_scale.o"
sobjs=("$build/startup.o" "$build/mcu_bench_scale.o" "$build/syscalls.o")
for board in mps2_an386 stm32f446; do
  run $CXX "${ldflags[@]}" -T "$here/$board.ld" -Wl,-Map="$build/${board}_scale.map" "${sobjs[@]}" -lm -o "$build/${board}_scale.elf"
done

# No double-precision arithmetic anywhere in an image (image_checks.sh); no heap (_sbrk).
. "$here/image_checks.sh"
check_image() {
  local bad
  bad="$(double_helpers "$1")"
  if [ -n "$bad" ]; then
    echo "mcu: double-precision soft-float calls in $(basename "$1"):" $bad >&2
    exit 1
  fi
  if arm-none-eabi-nm "$1" | awk '{print $NF}' | grep -qx '_sbrk'; then
    echo "mcu: _sbrk is linked in $(basename "$1") (heap)" >&2
    exit 1
  fi
}

check_image "$build/stm32f446.elf"
check_image "$build/stm32f446_scale.elf"
read -r flash ram < <(image_sizes "$build/stm32f446.elf")
read -r sflash sram < <(image_sizes "$build/stm32f446_scale.elf")

run_bench() {  # ELF OUT
  if ! timeout 60 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -icount shift=0,sleep=off -nographic -monitor none -serial none \
       -semihosting-config enable=on,target=native -kernel "$1" > "$2" 2>&1; then
    echo "mcu: the run of $(basename "$1") failed:" >&2
    cat "$2" >&2
    exit 1
  fi
  grep -qx done "$2" || { echo "mcu: the run of $(basename "$1") did not finish:" >&2; cat "$2" >&2; exit 1; }
}
out="$build/run.txt"
sout="$build/run_scale.txt"
run_bench "$build/mps2_an386.elf" "$out"
run_bench "$build/mps2_an386_scale.elf" "$sout"

more=0
[ -n "$replay" ] && more=1
awk -v json="$json" -v more="$more" -v flash="$flash" -v ram="$ram" -v sflash="$sflash" -v sram="$sram" -v cpi=2.0 -v mhz=180 '
  FNR == NR { v[$1] = $2; next }
  { s[$1] = $2 }
  END {
    ipc = v["instructions_per_count"]
    calib = v["calibration_counts"] * ipc
    pr = (v["predict_counts"] - v["predict_empty_counts"]) * ipc / v["predict_calls"]
    gn = (v["gnss_counts"] - v["gnss_empty_counts"]) * ipc / v["update_calls"]
    mg = (v["mag_counts"] - v["mag_empty_counts"]) * ipc / v["update_calls"]
    if (v["gnss_accepted"] != v["update_calls"] || v["mag_accepted"] != v["update_calls"] ||
        s["gnss_accepted"] != s["update_calls"] || s["mag_accepted"] != s["update_calls"]) {
      print "mcu: not every update was accepted" > "/dev/stderr"; exit 1
    }
    per_s = 400 * pr + 100 * mg + 10 * gn
    share = per_s * cpi / (mhz * 1e6) * 100
    stack = v["stack_bytes"]
    # The scale-factor layout (27 error states), the same runs.
    spr = (s["predict_counts"] - s["predict_empty_counts"]) * ipc / s["predict_calls"]
    sgn = (s["gnss_counts"] - s["gnss_empty_counts"]) * ipc / s["update_calls"]
    smg = (s["mag_counts"] - s["mag_empty_counts"]) * ipc / s["update_calls"]
    sper_s = 400 * spr + 100 * smg + 10 * sgn
    sshare = sper_s * cpi / (mhz * 1e6) * 100
    if (json) {
      printf "{\n"
      printf "  \"predict_instructions\": %.1f,\n", pr
      printf "  \"gnss_update_instructions\": %.1f,\n", gn
      printf "  \"mag_update_instructions\": %.1f,\n", mg
      printf "  \"cycles_per_instruction\": %.1f,\n", cpi
      printf "  \"predict_cycles\": %.0f,\n", pr * cpi
      printf "  \"gnss_update_cycles\": %.0f,\n", gn * cpi
      printf "  \"mag_update_cycles\": %.0f,\n", mg * cpi
      printf "  \"instructions_per_second_400_100_10_hz\": %.0f,\n", per_s
      printf "  \"cpu_share_percent_180_mhz\": %.2f,\n", share
      printf "  \"flash_bytes\": %d,\n", flash
      printf "  \"static_ram_bytes\": %d,\n", ram
      printf "  \"stack_bytes\": %d,\n", stack
      printf "  \"heap_bytes\": %d,\n", v["heap_bytes"]
      printf "  \"filter_object_bytes\": %d,\n", v["filter_object_bytes"]
      printf "  \"calibration_instructions\": %d,\n", calib
      printf "  \"calibration_expected_instructions\": %d,\n", v["calibration_expected_instructions"]
      printf "  \"scale_factor_predict_instructions\": %.1f,\n", spr
      printf "  \"scale_factor_gnss_update_instructions\": %.1f,\n", sgn
      printf "  \"scale_factor_mag_update_instructions\": %.1f,\n", smg
      printf "  \"scale_factor_cpu_share_percent_180_mhz\": %.2f,\n", sshare
      printf "  \"scale_factor_flash_bytes\": %d,\n", sflash
      printf "  \"scale_factor_static_ram_bytes\": %d,\n", sram
      printf "  \"scale_factor_stack_bytes\": %d,\n", s["stack_bytes"]
      printf "  \"scale_factor_filter_object_bytes\": %d,\n", s["filter_object_bytes"]
      printf "  \"state_bits\": %d%s\n", v["state_bits"], more ? "," : ""
      if (!more) printf "}\n"
    } else {
      printf "imunav filter core, float, Cortex-M4F (qemu mps2-an386 -icount shift=0; sizes: STM32F446 link)\n"
      printf "%-44s %12s %14s %10s\n", "", "instructions", "cycles (x" cpi ")", "target"
      printf "%-44s %12.1f %14.0f %10s\n", "predict (one IMU sample)", pr, pr * cpi, "<= 6000"
      printf "%-44s %12.1f %14.0f %10s\n", "GNSS update (position + velocity)", gn, gn * cpi, "<= 12000"
      printf "%-44s %12.1f %14.0f %10s\n", "magnetometer update", mg, mg * cpi, "<= 8000"
      printf "%-44s %12.0f %14.0f\n", "per second at 400 / 100 / 10 Hz", per_s, per_s * cpi
      printf "%-44s %11.2f %%\n", "CPU share of a 180 MHz core", share
      printf "%-44s %12d %14s %10s\n", "flash (bytes)", flash, "", "<= 65536"
      printf "%-44s %12d\n", "static RAM (.data + .bss, bytes)", ram
      printf "%-44s %12d\n", "peak stack (bytes)", stack
      printf "%-44s %12d %14s %10s\n", "static RAM + stack (bytes)", ram + stack, "", "<= 16384"
      printf "%-44s %12d %14s %10s\n", "heap (bytes)", v["heap_bytes"], "", "0"
      printf "%-44s %12d\n", "sizeof(ErrorStateFilter<float>) (bytes)", v["filter_object_bytes"]
      printf "%-44s %12d (expected %d)\n", "calibration loop (instructions, +-40)", calib, v["calibration_expected_instructions"]
      printf "with the optional scale-factor states (ErrorStateFilter<float, ScaleFactors>, 27 error states)\n"
      printf "%-44s %12.1f %14.0f\n", "predict (one IMU sample)", spr, spr * cpi
      printf "%-44s %12.1f %14.0f\n", "GNSS update (position + velocity)", sgn, sgn * cpi
      printf "%-44s %12.1f %14.0f\n", "magnetometer update", smg, smg * cpi
      printf "%-44s %11.2f %%\n", "CPU share of a 180 MHz core", sshare
      printf "%-44s %12d\n", "flash (bytes)", sflash
      printf "%-44s %12d\n", "static RAM + stack (bytes)", sram + s["stack_bytes"]
      printf "%-44s %12d\n", "sizeof(ErrorStateFilter<float, ScaleFactors>)", s["filter_object_bytes"]
    }
  }' "$out" "$sout"

[ -n "$replay" ] || exit 0

# ---- the replay: the online engine through its C API, fed a recording ----------------------
stream="$build/replay.bin"
"$imunav" online "$replay" --stream "$stream" --out "$build/replay-host" --force -q > "$build/replay-host.txt" 2>&1 ||
  { echo "mcu: imunav online $replay failed:" >&2; cat "$build/replay-host.txt" >&2; exit 1; }
run $CXX "${cxxflags[@]}" -c "$repo/online/src/imunav_online.cpp" -o "$build/imunav_online.o"
run $CXX "${cxxflags[@]}" -c "$here/replay.cpp" -o "$build/replay.o"
robjs=("$build/startup.o" "$build/replay.o" "$build/imunav_online.o" "$build/syscalls.o")
for board in mps2_an386 stm32f446; do
  run $CXX "${ldflags[@]}" -T "$here/$board.ld" -Wl,-Map="$build/replay_$board.map" "${robjs[@]}" -lm -o "$build/replay_$board.elf"
done
check_image "$build/replay_stm32f446.elf"
read -r rflash rram < <(image_sizes "$build/replay_stm32f446.elf")
rout="$build/replay.txt"
if ! timeout 600 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -icount shift=0,sleep=off -nographic -monitor none -serial none \
     -semihosting-config enable=on,target=native,arg=replay,arg="$stream" -kernel "$build/replay_mps2_an386.elf" > "$rout" 2>&1; then
  echo "mcu: the replay failed:" >&2
  cat "$rout" >&2
  exit 1
fi
grep -qx done "$rout" || { echo "mcu: the replay did not finish:" >&2; cat "$rout" >&2; exit 1; }
awk -v json="$json" -v flash="$rflash" -v ram="$rram" -v cpi=2.0 -v mhz=180 -v dataset="$replay" '
  { v[$1] = $2 }
  END {
    ipc = v["instructions_per_count"]
    dur = v["replay_duration_ms"] / 1000
    instr = v["replay_counts"] * ipc
    share = instr / dur / (mhz * 1e6)
    dh = v["replay_max_horiz_diff_um"] / 1e6
    dy = v["replay_max_yaw_diff_udeg"] / 1e6
    stack = v["stack_bytes"]
    if (json) {
      printf "  \"replay_dataset\": \"%s\",\n", dataset
      printf "  \"replay_records\": %d,\n", v["replay_records"]
      printf "  \"replay_imu_samples\": %d,\n", v["replay_imu"]
      printf "  \"replay_rows\": %d,\n", v["replay_rows"]
      printf "  \"replay_rows_navigating\": %d,\n", v["replay_navigating"]
      printf "  \"replay_max_horiz_diff_m\": %.6f,\n", dh
      printf "  \"replay_max_yaw_diff_deg\": %.6f,\n", dy
      printf "  \"replay_duration_s\": %.3f,\n", dur
      printf "  \"replay_instructions\": %.0f,\n", instr
      printf "  \"replay_instructions_per_second\": %.0f,\n", instr / dur
      printf "  \"replay_cpu_share\": %.5f,\n", share
      printf "  \"replay_cpu_share_cycles\": %.5f,\n", share * cpi
      printf "  \"replay_max_push_instructions\": %d,\n", v["replay_max_push_counts"] * ipc
      printf "  \"replay_gnss_fused\": %d,\n", v["replay_gnss_fused"]
      printf "  \"replay_mag_fused\": %d,\n", v["replay_mag_fused"]
      printf "  \"replay_flash_bytes\": %d,\n", flash
      printf "  \"replay_static_ram_bytes\": %d,\n", ram
      printf "  \"replay_stack_bytes\": %d,\n", stack
      printf "  \"replay_engine_storage_bytes\": %d,\n", v["storage_bytes"]
      printf "  \"replay_heap_bytes\": %d\n", v["heap_bytes"]
      printf "}\n"
    } else {
      printf "\nonline engine replay (C API, float): %s\n", dataset
      printf "%-44s %12d (%d compared)\n", "IMU samples pushed", v["replay_imu"], v["replay_rows"]
      printf "%-44s %12.6f %10s\n", "max horizontal difference from host (m)", dh, "<= 0.05"
      printf "%-44s %12.6f %10s\n", "max yaw difference from host (deg)", dy, "<= 0.1"
      printf "%-44s %12.0f\n", "instructions per second of recording", instr / dur
      printf "%-44s %11.2f %% %10s\n", "CPU share of 180 MHz (1 instr/cycle)", share * 100, "<= 10 %"
      printf "%-44s %11.2f %%\n", "CPU share at " cpi " cycles/instruction", share * cpi * 100
      printf "%-44s %12d\n", "longest IMU push (instructions)", v["replay_max_push_counts"] * ipc
      printf "%-44s %12d %10s\n", "flash (bytes)", flash, "<= 262144"
      printf "%-44s %12d\n", "static RAM (bytes)", ram
      printf "%-44s %12d\n", "peak stack (bytes)", stack
      printf "%-44s %12d %10s\n", "static RAM + stack (bytes)", ram + stack, "<= 65536"
      printf "%-44s %12d %10s\n", "heap (bytes)", v["heap_bytes"], "0"
    }
  }' "$rout"
