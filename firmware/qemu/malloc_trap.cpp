// The heap trap: every allocation entry point of the C and C++ runtimes (newlib's reentrant _r
// forms included, so newlib's own allocator is never linked) prints what was called, with the
// caller's address for addr2line, and ends the run with exit code 3. Linked into every emulator
// image: a test that passes in QEMU made no heap allocation on any path it ran.
#include <cstddef>
#include <cstdio>
#include <new>

#include "semihosting.hpp"

struct _reent;

namespace {

[[noreturn]] [[gnu::noinline]] void trap(const char* what, std::size_t n, void* caller) {
  std::printf("\nmalloc trap: %s(%lu) called from %p\n", what, static_cast<unsigned long>(n), caller);
  mpc3_qemu::exit(mpc3_qemu::kExitMallocTrap);
}

#define MPC3_TRAP(what, n) trap(what, n, __builtin_return_address(0))

}  // namespace

extern "C" {
void* malloc(std::size_t n) { MPC3_TRAP("malloc", n); }
void free(void* p) { MPC3_TRAP("free", reinterpret_cast<std::size_t>(p)); }
void* calloc(std::size_t n, std::size_t m) { MPC3_TRAP("calloc", n * m); }
void* realloc(void*, std::size_t n) { MPC3_TRAP("realloc", n); }
void* memalign(std::size_t, std::size_t n) { MPC3_TRAP("memalign", n); }
void* aligned_alloc(std::size_t, std::size_t n) { MPC3_TRAP("aligned_alloc", n); }
int posix_memalign(void**, std::size_t, std::size_t n) { MPC3_TRAP("posix_memalign", n); }
void* valloc(std::size_t n) { MPC3_TRAP("valloc", n); }
void* _malloc_r(_reent*, std::size_t n) { MPC3_TRAP("_malloc_r", n); }
void _free_r(_reent*, void* p) { MPC3_TRAP("_free_r", reinterpret_cast<std::size_t>(p)); }
void* _calloc_r(_reent*, std::size_t n, std::size_t m) { MPC3_TRAP("_calloc_r", n * m); }
void* _realloc_r(_reent*, void*, std::size_t n) { MPC3_TRAP("_realloc_r", n); }
void* _memalign_r(_reent*, std::size_t, std::size_t n) { MPC3_TRAP("_memalign_r", n); }
// No heap at all: anything that wants to grow one fails the link or lands here.
void* _sbrk(std::ptrdiff_t n) { MPC3_TRAP("_sbrk", static_cast<std::size_t>(n)); }
void* _sbrk_r(_reent*, std::ptrdiff_t n) { MPC3_TRAP("_sbrk_r", static_cast<std::size_t>(n)); }
}

void* operator new(std::size_t n) { MPC3_TRAP("operator new", n); }
void* operator new[](std::size_t n) { MPC3_TRAP("operator new[]", n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { MPC3_TRAP("operator new", n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { MPC3_TRAP("operator new[]", n); }
void* operator new(std::size_t n, std::align_val_t) { MPC3_TRAP("operator new", n); }
void* operator new[](std::size_t n, std::align_val_t) { MPC3_TRAP("operator new[]", n); }
void* operator new(std::size_t n, std::align_val_t, const std::nothrow_t&) noexcept { MPC3_TRAP("operator new", n); }
void* operator new[](std::size_t n, std::align_val_t, const std::nothrow_t&) noexcept { MPC3_TRAP("operator new[]", n); }
void operator delete(void* p) noexcept { MPC3_TRAP("operator delete", reinterpret_cast<std::size_t>(p)); }
void operator delete[](void* p) noexcept { MPC3_TRAP("operator delete[]", reinterpret_cast<std::size_t>(p)); }
void operator delete(void* p, std::size_t) noexcept { MPC3_TRAP("operator delete", reinterpret_cast<std::size_t>(p)); }
void operator delete[](void* p, std::size_t) noexcept { MPC3_TRAP("operator delete[]", reinterpret_cast<std::size_t>(p)); }
void operator delete(void* p, std::align_val_t) noexcept { MPC3_TRAP("operator delete", reinterpret_cast<std::size_t>(p)); }
void operator delete[](void* p, std::align_val_t) noexcept { MPC3_TRAP("operator delete[]", reinterpret_cast<std::size_t>(p)); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { MPC3_TRAP("operator delete", reinterpret_cast<std::size_t>(p)); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { MPC3_TRAP("operator delete[]", reinterpret_cast<std::size_t>(p)); }
void operator delete(void* p, const std::nothrow_t&) noexcept { MPC3_TRAP("operator delete", reinterpret_cast<std::size_t>(p)); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { MPC3_TRAP("operator delete[]", reinterpret_cast<std::size_t>(p)); }
