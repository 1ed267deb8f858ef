#include "stack.hpp"

extern "C" std::uint32_t __bss_end__[], __stack_top__[];  // imxrt1062.ld

namespace t41 {
namespace {
constexpr std::uint32_t kPaint = 0xC5AC5AC5u;
}

void paint_stack() {
  std::uint32_t sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  // Leave the caller's frame and this one alone; volatile so that no memset call is made.
  volatile std::uint32_t* end = reinterpret_cast<std::uint32_t*>(sp) - 32;
  for (volatile std::uint32_t* p = __bss_end__; p < end; ++p) *p = kPaint;
}

std::uint32_t stack_high_water() {
  const volatile std::uint32_t* p = __bss_end__;
  while (p < __stack_top__ && *p == kPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<const char*>(__stack_top__) -
                                    reinterpret_cast<const volatile char*>(p));
}

std::uint32_t stack_capacity() {
  return static_cast<std::uint32_t>(reinterpret_cast<char*>(__stack_top__) -
                                    reinterpret_cast<char*>(__bss_end__));
}

}  // namespace t41
