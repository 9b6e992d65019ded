/* What newlib and libstdc++ might call, as traps. There is deliberately no _sbrk, so newlib's
 * heap cannot link; malloc and its reentrant forms stop the firmware instead, so that a heap use
 * that slips in (a library call, a C++ operator new) is found at once, not after the heap has
 * grown into the stack. Nothing in the firmware or the engine calls any of these. */
#include <stddef.h>

/* Why the firmware stopped, for the debugger. A product would log it and let the independent
 * watchdog (IWDG) reset the logger; that is left out here. */
volatile const char* g_fw_panic_reason;

__attribute__((noreturn)) void fw_panic(const char* why) {
  __asm volatile("cpsid i" : : : "memory");
  g_fw_panic_reason = why;
  for (;;) {
  }
}

void* malloc(size_t n) {
  (void)n;
  fw_panic("malloc (heap use)");
}
void* calloc(size_t a, size_t b) {
  (void)a, (void)b;
  fw_panic("calloc (heap use)");
}
void* realloc(void* p, size_t n) {
  (void)p, (void)n;
  fw_panic("realloc (heap use)");
}
void free(void* p) {
  if (p) fw_panic("free (heap use)");
}
struct _reent;
void* _malloc_r(struct _reent* r, size_t n) {
  (void)r;
  return malloc(n);
}
void* _calloc_r(struct _reent* r, size_t a, size_t b) {
  (void)r;
  return calloc(a, b);
}
void* _realloc_r(struct _reent* r, void* p, size_t n) {
  (void)r;
  return realloc(p, n);
}
void _free_r(struct _reent* r, void* p) {
  (void)r;
  free(p);
}

void abort(void) { fw_panic("abort"); }
void __assert_func(const char* file, int line, const char* fn, const char* expr) {
  (void)file, (void)line, (void)fn;
  fw_panic(expr);
}
/* C++: no virtual functions are called through a pure declaration; trap if one ever is. */
void __cxa_pure_virtual(void) { fw_panic("pure virtual call"); }
