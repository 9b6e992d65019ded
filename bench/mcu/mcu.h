/* The MCU bench runtime (syscalls.c). */
#pragma once
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif
void mcu_puts(const char* s);
/* Semihosting host files: open for reading (-1 on failure), read (bytes read), close; the
 * command line given to qemu with -semihosting-config arg=... (0 on success). */
int mcu_open_read(const char* path);
uint32_t mcu_read(int fd, void* buf, uint32_t n);
void mcu_close(int fd);
int mcu_command_line(char* buf, uint32_t n);
void mcu_put_u32(uint32_t v);
void mcu_exit(int status) __attribute__((noreturn));
void mcu_fail(const char* what) __attribute__((noreturn));
void mcu_fault(uint32_t ipsr);

/* MPS2 FPGAIO COUNTER (AN386: FPGA system control block at 0x40028000, COUNTER at +0x18):
 * counts at the 25 MHz board clock, i.e. once every 40 ns. With qemu -icount shift=0 one
 * instruction takes one virtual nanosecond, so one count is exactly 40 instructions. */
#define MCU_FPGAIO_COUNTER (*(volatile uint32_t*)0x40028018u)
#define MCU_INSTRUCTIONS_PER_COUNT 40u
static inline uint32_t mcu_counter(void) { return MCU_FPGAIO_COUNTER; }
#ifdef __cplusplus
}
#endif
