/* The MCU bench's whole runtime: semihosting output and exit, the FPGAIO cycle counter of
 * the MPS2 board, and traps for everything that must not happen. There is deliberately no
 * _sbrk, and malloc (and its reentrant and C++ forms) traps: any heap use either fails to
 * link or stops the run with a failure status. */
#include <stddef.h>
#include <stdint.h>

#include "mcu.h"

#define SYS_OPEN 0x01
#define SYS_CLOSE 0x02
#define SYS_WRITE0 0x04
#define SYS_READ 0x06
#define SYS_GET_CMDLINE 0x15
#define SYS_EXIT 0x18
#define ADP_Stopped_ApplicationExit 0x20026
#define ADP_Stopped_RunTimeErrorUnknown 0x20023

static int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void mcu_puts(const char* s) { semihost(SYS_WRITE0, s); }

/* Host files (the replay stream), read only. */
int mcu_open_read(const char* path) {
  size_t n = 0;
  while (path[n]) ++n;
  const uintptr_t arg[3] = {(uintptr_t)path, 1u /* "rb" */, n};
  return semihost(SYS_OPEN, arg);
}
uint32_t mcu_read(int fd, void* buf, uint32_t n) {
  const uintptr_t arg[3] = {(uintptr_t)fd, (uintptr_t)buf, n};
  return n - (uint32_t)semihost(SYS_READ, arg); /* SYS_READ returns the bytes not read */
}
void mcu_close(int fd) {
  const uintptr_t arg[1] = {(uintptr_t)fd};
  semihost(SYS_CLOSE, arg);
}
int mcu_command_line(char* buf, uint32_t n) {
  uintptr_t arg[2] = {(uintptr_t)buf, n};
  return semihost(SYS_GET_CMDLINE, arg);
}

void mcu_put_u32(uint32_t v) {
  char buf[12];
  char* p = buf + sizeof buf;
  *--p = 0;
  do {
    *--p = (char)('0' + v % 10u);
    v /= 10u;
  } while (v);
  mcu_puts(p);
}

void mcu_exit(int status) {
  semihost(SYS_EXIT, (const void*)(uintptr_t)(status == 0 ? ADP_Stopped_ApplicationExit : ADP_Stopped_RunTimeErrorUnknown));
  for (;;) {
  }
}

void mcu_fail(const char* what) {
  mcu_puts("FAIL: ");
  mcu_puts(what);
  mcu_puts("\n");
  mcu_exit(1);
}

void mcu_fault(uint32_t ipsr) {
  mcu_puts("FAIL: exception ");
  mcu_put_u32(ipsr);
  mcu_puts("\n");
  mcu_exit(1);
}

/* ---- no heap ---------------------------------------------------------------------------- */
void* malloc(size_t n) {
  (void)n;
  mcu_fail("malloc called (heap use)");
  return 0;
}
void* calloc(size_t a, size_t b) {
  (void)a, (void)b;
  mcu_fail("calloc called (heap use)");
  return 0;
}
void* realloc(void* p, size_t n) {
  (void)p, (void)n;
  mcu_fail("realloc called (heap use)");
  return 0;
}
void free(void* p) {
  if (p) mcu_fail("free called (heap use)");
}
struct _reent;
void* _malloc_r(struct _reent* r, size_t n) { (void)r; return malloc(n); }
void* _calloc_r(struct _reent* r, size_t a, size_t b) { (void)r; return calloc(a, b); }
void* _realloc_r(struct _reent* r, void* p, size_t n) { (void)r; return realloc(p, n); }
void _free_r(struct _reent* r, void* p) { (void)r; free(p); }

/* What a failed assertion or an abort would call (none is expected). */
void abort(void) { mcu_fail("abort"); for (;;) {} }
void __assert_func(const char* file, int line, const char* fn, const char* expr) {
  (void)file, (void)line, (void)fn;
  mcu_puts("assertion: ");
  mcu_fail(expr);
  for (;;) {}
}
/* C++: pure virtual calls and guards are not used; trap if they ever are. */
void __cxa_pure_virtual(void) { mcu_fail("pure virtual call"); }
