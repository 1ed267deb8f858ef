// Counts heap allocations made while counting is on, by interposing operator new and (glibc)
// malloc/calloc/realloc in the test executable. Host only; the M7 build traps malloc instead.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

namespace alloc_counter {
inline long& count() { static long n = 0; return n; }
inline bool& on() { static bool b = false; return b; }
inline void note() {
  if (on()) ++count();
}
}  // namespace alloc_counter

extern "C" void* malloc(std::size_t n) {
  alloc_counter::note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  alloc_counter::note();
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  alloc_counter::note();
  return __libc_realloc(p, n);
}
void* operator new(std::size_t n) {
  alloc_counter::note();
  void* p = __libc_malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
