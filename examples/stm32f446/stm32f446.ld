/* STM32F446RE/VE/ZE: 512 KiB flash at 0x08000000, 128 KiB SRAM (SRAM1 112 KiB + SRAM2 16 KiB,
 * contiguous) at 0x20000000.
 *
 * Flash: the vector table, code and constants, the C++ init arrays, the .data image.
 * RAM: .data, .bss, then the main stack up to the top of RAM; there is no heap (no _sbrk, and
 * malloc traps: syscalls.c). Everything, interrupts included, runs on that one stack. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

_estack = ORIGIN(RAM) + LENGTH(RAM);
/* The least stack the link accepts: the engine's deepest call (an IMU push that fuses a fix)
 * in the IMU interrupt on top of the main loop's. The bench's replay through the C API peaks
 * at about 15 KiB (bench/mcu/run.sh --replay); twice that, rounded up. */
_min_stack_size = 32K;

SECTIONS
{
  /* At the start of flash, which is aliased at 0x00000000 when booting from flash. */
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
    *(.rodata*)
    *(.ARM.extab* .gnu.linkonce.armextab.*)
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH

  /* Unwind index (libgcc's, for the few library functions that carry one). */
  .ARM.exidx : ALIGN(4)
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .data : ALIGN(4)
  {
    _sdata = .;
    *(.data*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  _sidata = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    _sbss = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(8);
    _ebss = .;
  } > RAM

  /* No destructors run: main() never returns. */
  /DISCARD/ : { *(.fini_array*) *(.dtors*) }
}

ASSERT(_estack - _ebss >= _min_stack_size, "stm32f446.ld: less than _min_stack_size of RAM left for the stack")
