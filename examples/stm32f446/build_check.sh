#!/usr/bin/env bash
# CTest Examples.Stm32f446FirmwareBuilds: cross-builds the STM32F446 firmware example with its
# own CMake project and toolchain file (a separate cmake run: the host build's compiler is not
# used), then checks the image:
#   - no heap: no _sbrk, none of newlib's allocator, and malloc/free only as syscalls.c's traps;
#   - no double-precision soft-float helpers (bench/mcu/image_checks.sh, as bench/mcu/run.sh);
#   - flash (.isr_vector + .text + .ARM.exidx + .data) <= 262144 bytes and static RAM
#     (.data + .bss) <= 65536 bytes, both printed.
#   [IMUNAV_SOURCE_DIR=CHECKOUT] build_check.sh BUILD_DIR
# IMUNAV_SOURCE_DIR: the engine sources to build (default: this repository).
# Exits 77 (skipped) when the cross toolchain or Eigen is not installed, 1 on any failure.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
[ $# -eq 1 ] || { echo "usage: $0 BUILD_DIR" >&2; exit 2; }
build="$1"

for tool in arm-none-eabi-gcc arm-none-eabi-g++ arm-none-eabi-nm arm-none-eabi-size arm-none-eabi-objcopy cmake; do
  command -v "$tool" > /dev/null || { echo "skipped: $tool not found (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib)"; exit 77; }
done
[ -f /usr/include/eigen3/Eigen/Core ] || { echo "skipped: Eigen not found in /usr/include/eigen3"; exit 77; }

# The host build's environment must not leak into the cross build.
unset CC CXX CFLAGS CXXFLAGS CPPFLAGS LDFLAGS ASMFLAGS

mkdir -p "$build"
log="$build/build_check.log"
src="${IMUNAV_SOURCE_DIR:-$(cd "$here/../.." && pwd)}"
if ! cmake -S "$here" -B "$build" -DCMAKE_TOOLCHAIN_FILE="$here/arm-none-eabi.cmake" -DIMUNAV_SOURCE_DIR="$src" > "$log" 2>&1 ||
   ! cmake --build "$build" --parallel >> "$log" 2>&1; then
  echo "FAIL: the firmware does not build:"
  tail -40 "$log"
  exit 1
fi
elf="$build/imunav_fw.elf"
[ -f "$elf" ] && [ -f "$build/imunav_fw.bin" ] || { echo "FAIL: no $elf or imunav_fw.bin"; exit 1; }
echo "built $elf (engine sources: $src)"

fail=0
. "$here/../../bench/mcu/image_checks.sh"  # double_helpers, image_sizes (as bench/mcu/run.sh)
expect_none() {  # what found ok-text
  if [ -n "$2" ]; then
    echo "FAIL: $1:" $2
    fail=1
  else
    echo "ok   $3"
  fi
}
expect_none "double-precision soft-float calls" "$(double_helpers "$elf")" "no double-precision soft-float helpers"
# The heap: _sbrk (and its reentrant form) must be absent, and so must newlib's allocator
# (nano: __malloc_free_list / __malloc_sbrk_start; full: __malloc_av_ / __malloc_sbrk_base).
expect_none "newlib's heap is linked" \
  "$(arm-none-eabi-nm "$elf" | awk '{print $NF}' |
     grep -xE '_sbrk|_sbrk_r|__malloc_free_list|__malloc_sbrk_start|__malloc_av_|__malloc_sbrk_base|__malloc_lock' || true)" \
  "no _sbrk, no newlib allocator"
# Every malloc-family symbol that is defined must be the trap of syscalls.c (nm -l: its source).
while read -r name file; do
  case "$file" in
    */syscalls.c:*) ;;
    *) echo "FAIL: $name is defined in $file, not by the traps of syscalls.c"; fail=1 ;;
  esac
done < <(arm-none-eabi-nm -l --defined-only "$elf" |
         awk '$3 ~ /^(_?_?(malloc|calloc|realloc|free)(_r)?)$/ { print $3, ($4 == "" ? "(unknown)" : $4) }')

# Sizes, as bench/mcu/run.sh counts them for the STM32F446.
read -r flash ram < <(image_sizes "$elf")
check() {  # name value limit
  if [ "$2" -le "$3" ]; then
    echo "ok   $1 = $2 bytes (<= $3)"
  else
    echo "FAIL $1 = $2 bytes (limit $3)"
    fail=1
  fi
}
check "flash (.isr_vector + .text + .ARM.exidx + .data)" "$flash" 262144
check "static RAM (.data + .bss)" "$ram" 65536
exit $fail
