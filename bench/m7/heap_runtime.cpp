// The heap of the M7 benchmark images of peers that allocate (TinyMPC's generated C++): these
// images are linked with firmware/qemu's start-up, semihosting and printf but without its malloc
// trap, and with this file instead. newlib's own malloc runs on the RAM between .bss and the
// stack (_sbrk below); every call of malloc, calloc, realloc (and so of operator new, which
// libstdc++ builds on malloc) is counted through the linker's --wrap, and the break's high-water
// mark is the heap the image needed. The few system calls newlib's stdio wants (TinyMPC's
// sources include iostream) are stubs: nothing is ever written through them here.
#include <sys/stat.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>

#include "heap_runtime.hpp"

extern "C" {
extern char __bss_end__[], __stack_limit__[];

namespace {
char* g_brk = nullptr;
char* g_brk_high = nullptr;
char* heap_start() {
  return reinterpret_cast<char*>((reinterpret_cast<std::uintptr_t>(__bss_end__) + 7u) & ~std::uintptr_t(7));
}
}  // namespace

void* _sbrk(std::ptrdiff_t n) {
  if (!g_brk) g_brk = g_brk_high = heap_start();
  if (g_brk + n > __stack_limit__ || g_brk + n < heap_start()) {
    errno = ENOMEM;
    return reinterpret_cast<void*>(-1);
  }
  char* old = g_brk;
  g_brk += n;
  if (g_brk > g_brk_high) g_brk_high = g_brk;
  return old;
}

void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
void __real_free(void*);
void* __wrap_malloc(std::size_t n) {
  ++m7_heap::calls;
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t n, std::size_t m) {
  ++m7_heap::calls;
  return __real_calloc(n, m);
}
void* __wrap_realloc(void* p, std::size_t n) {
  ++m7_heap::calls;
  return __real_realloc(p, n);
}
void __wrap_free(void* p) { __real_free(p); }

int _write(int, const char*, int n) { return n; }
int _read(int, char*, int) { return 0; }
int _close(int) { return -1; }
int _fstat(int, struct stat* st) {
  st->st_mode = S_IFCHR;
  return 0;
}
int _isatty(int) { return 1; }
int _lseek(int, int, int) { return 0; }
int _kill(int, int) {
  errno = EINVAL;
  return -1;
}
int _getpid() { return 1; }
}  // extern "C"

namespace m7_heap {
unsigned long calls = 0;
std::size_t high_water() { return g_brk_high ? std::size_t(g_brk_high - heap_start()) : 0; }
}  // namespace m7_heap
