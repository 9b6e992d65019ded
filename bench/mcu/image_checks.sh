# Checks of a Cortex-M4F image shared by bench/mcu/run.sh and examples/stm32f446/build_check.sh
# (sourced, not run).

# The double-precision soft-float helpers linked into ELF, one per line (none: empty):
# __aeabi_dadd, __aeabi_f2d, ... and libgcc's __adddf3 family.
double_helpers() {
  arm-none-eabi-nm "$1" | awk '{print $NF}' |
    grep -E '^__aeabi_(d[a-z0-9]+|[a-z0-9]+2d)$|^__[a-z]+df[0-9]$|^__(extendsfdf2|truncdfsf2)$' || true
}

# "FLASH RAM" of ELF as the STM32F446 holds it: flash = every allocated section loaded from flash
# (vectors, code, constants, the .data image); static RAM = .data + .bss.
image_sizes() {
  arm-none-eabi-size -A "$1" | awk '
    $1 == ".isr_vector" || $1 == ".text" || $1 == ".ARM.exidx" { f += $2 }
    $1 == ".data" { f += $2; r += $2 }
    $1 == ".bss" { r += $2 }
    END { print f + 0, r + 0 }'
}
