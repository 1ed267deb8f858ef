// Memory-mapped register access for the i.MX RT1062 drivers of the Teensy 4.1 image.
#pragma once

#include <cstdint>

namespace t41 {

inline volatile std::uint32_t& reg(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// Peripheral bases (i.MX RT1060 reference manual, system memory map).
constexpr std::uintptr_t kCcm = 0x400FC000;         // clock controller: gates and dividers
constexpr std::uintptr_t kIomuxc = 0x401F8000;      // pad mux, pad control, input select
constexpr std::uintptr_t kIomuxcGpr = 0x400AC000;   // general purpose registers (FlexRAM)

}  // namespace t41
