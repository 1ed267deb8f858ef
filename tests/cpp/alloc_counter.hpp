// Counts heap allocations made while counting is on, by interposing operator new and (glibc)
// malloc/calloc/realloc in the test executable. Host only; the M7 build traps malloc instead.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

// gcc defines __SANITIZE_ADDRESS__ under -fsanitize=address; clang 14 answers __has_feature only.
#if defined(__SANITIZE_ADDRESS__)
#define MPC3_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MPC3_TEST_ASAN 1
#endif
#endif

#if defined(MPC3_TEST_ASAN)
// Under AddressSanitizer (make cpp-asan-test) malloc belongs to ASan: interposing it breaks ASan's
// start-up. ASan's allocation hooks see every malloc and operator new instead, so the no-heap
// checks stay real there too.
// (declared here: gcc installs no sanitizer headers)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*)(const volatile void*, std::size_t),
                                                         void (*)(const volatile void*));
#endif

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

#if defined(MPC3_TEST_ASAN)
namespace alloc_counter {
inline void malloc_hook(const volatile void*, std::size_t) { note(); }
inline void free_hook(const volatile void*) {}
struct Hooks {
  Hooks() { __sanitizer_install_malloc_and_free_hooks(malloc_hook, free_hook); }
};
inline Hooks hooks;
}  // namespace alloc_counter
#else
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
#endif
