// Pin 13 as a GPIO2 output (i.MX RT1060 reference manual: CCM, IOMUXC and GPIO chapters). The
// normal GPIO2 is used, not the fast GPIO7 alias (IOMUXC_GPR27), since the LED needs no speed.
#include "led.hpp"

#include <cstdint>

#include "mmio.hpp"

namespace t41 {
namespace {

constexpr std::uintptr_t kCcmCcgr0 = kCcm + 0x68;             // GPIO2 clock gate: CG15, bits 31:30
constexpr std::uintptr_t kMuxB003 = kIomuxc + 0x148;          // GPIO_B0_03 mux
constexpr std::uintptr_t kPadB003 = kIomuxc + 0x338;          // GPIO_B0_03 pad control
constexpr std::uintptr_t kGpio2 = 0x401BC000;
constexpr std::uintptr_t kGdir = kGpio2 + 0x04, kDrClear = kGpio2 + 0x88, kDrToggle = kGpio2 + 0x8C;
constexpr std::uint32_t kBit = 1u << 3;

}  // namespace

void led_init() {
  reg(kCcmCcgr0) |= 3u << 30;
  reg(kMuxB003) = 5;                      // ALT5: GPIO2_IO03
  reg(kPadB003) = (6u << 3) | (2u << 6);  // drive strength R0/6, speed 100 MHz, no pull
  reg(kDrClear) = kBit;
  reg(kGdir) |= kBit;
}

void led_toggle() { reg(kDrToggle) = kBit; }

}  // namespace t41
