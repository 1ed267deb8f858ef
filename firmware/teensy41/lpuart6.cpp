// LPUART6 (i.MX RT1060 reference manual: CCM, IOMUXC and LPUART chapters).
//
// Clock: UART_CLK_ROOT from the 24 MHz crystal oscillator (CCM_CSCDR1 UART_CLK_SEL = 1,
// UART_CLK_PODF = divide by 1), so the baud rate does not depend on the PLLs or on the ARM clock
// the boot ROM left. 115200 baud: 24 MHz / (16 x 13) = 115385 baud (+0.16 %), 16x oversampling.
#include "lpuart6.hpp"

#include <cstdint>

#include "mmio.hpp"

namespace t41 {
namespace {

constexpr std::uintptr_t kCcmCscdr1 = kCcm + 0x24;
constexpr std::uintptr_t kCcmCcgr3 = kCcm + 0x74;
// Pin 1 = GPIO_AD_B0_02 (ALT2 LPUART6_TX), pin 0 = GPIO_AD_B0_03 (ALT2 LPUART6_RX).
constexpr std::uintptr_t kMuxAdB002 = kIomuxc + 0x0C4, kMuxAdB003 = kIomuxc + 0x0C8;
constexpr std::uintptr_t kPadAdB002 = kIomuxc + 0x2B4, kPadAdB003 = kIomuxc + 0x2B8;
constexpr std::uintptr_t kRxSelect = kIomuxc + 0x550, kTxSelect = kIomuxc + 0x554;

constexpr std::uintptr_t kLpuart6 = 0x40198000;
constexpr std::uintptr_t kGlobal = kLpuart6 + 0x08, kBaud = kLpuart6 + 0x10,
                         kStat = kLpuart6 + 0x14, kCtrl = kLpuart6 + 0x18,
                         kData = kLpuart6 + 0x1C, kFifo = kLpuart6 + 0x28;

constexpr std::uint32_t kOsr = 16, kSbr = 13;  // 24 MHz / (kOsr * kSbr)
constexpr std::uint32_t kStatTdre = 1u << 23, kCtrlTe = 1u << 19, kCtrlRe = 1u << 18,
                        kFifoTxfe = 1u << 7, kGlobalRst = 1u << 1;

bool ready = false;

}  // namespace

void uart_init() {
  // UART clock root: gate LPUART6 off while the root changes, then on (CG3, bits 7:6 = 0b11).
  reg(kCcmCcgr3) &= ~(3u << 6);
  reg(kCcmCscdr1) = (reg(kCcmCscdr1) & ~0x7Fu) | (1u << 6);
  reg(kCcmCcgr3) |= 3u << 6;
  // Pads: ALT2, and each daisy chain input selects this pad (1). Pad control: speed 100 MHz,
  // drive strength R0/6, the RX pad with a 22 k pull-up so that an open line reads idle.
  reg(kMuxAdB002) = 2;
  reg(kMuxAdB003) = 2;
  reg(kPadAdB002) = (6u << 3) | (2u << 6);
  reg(kPadAdB003) = (6u << 3) | (2u << 6) | (1u << 12) | (1u << 13) | (3u << 14);
  reg(kTxSelect) = 1;
  reg(kRxSelect) = 1;
  // LPUART: software reset, baud, FIFO, transmitter and receiver on (8N1 is the reset value).
  reg(kGlobal) = kGlobalRst;
  reg(kGlobal) = 0;
  reg(kBaud) = ((kOsr - 1) << 24) | kSbr;
  reg(kFifo) |= kFifoTxfe;
  reg(kCtrl) = kCtrlTe | kCtrlRe;
  ready = true;
}

bool uart_ready() { return ready; }

void uart_write(const char* s, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    while ((reg(kStat) & kStatTdre) == 0) {
    }
    reg(kData) = static_cast<std::uint8_t>(s[i]);
  }
}

}  // namespace t41
