// Processor cycles from the Cortex-M7's DWT cycle counter (32 bits: wraps after 2^32 cycles,
// about 7 s at 600 MHz; differences of unsigned values stay right across one wrap).
#pragma once

#include <cstdint>

#include "mmio.hpp"

namespace t41 {

inline void cycles_init() {
  reg(0xE000EDFC) |= 1u << 24;  // DEMCR.TRCENA: the DWT is powered
  reg(0xE0001FB0) = 0xC5ACCE55; // DWT_LAR: the M7's DWT ignores writes until unlocked
  reg(0xE0001004) = 0;          // DWT_CYCCNT
  reg(0xE0001000) |= 1u;        // DWT_CTRL.CYCCNTENA
}

inline std::uint32_t cycles() {
  const std::uint32_t c = reg(0xE0001004);
  asm volatile("" ::: "memory");  // keep the read where it is written relative to the timed code
  return c;
}

}  // namespace t41
