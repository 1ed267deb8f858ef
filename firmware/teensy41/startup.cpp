// Start-up of the Teensy 4.1 image (i.MX RT1062, Cortex-M7): the reset handler the IVT names,
// the vector table, the fault handler, and the little the C and C++ runtimes expect.
//
// The boot ROM jumps to mpc3_t41_reset (boot_header.cpp) running from flash (XIP), with its own
// stack somewhere in OCRAM and the FlexRAM split of the fuses. The reset handler is naked and
// stays in flash: it sets the FlexRAM split before anything touches a stack (the split decides
// where the DTCM stack is), points SP at the top of the DTCM, enables the FPU before any
// floating-point instruction, copies the ITCM code and the DTCM data from flash and zeroes .bss
// in plain word loops (a compiler-made memcpy call would jump into the not-yet-copied ITCM), and
// only then calls C++ (mpc3_t41_start, in ITCM), which runs the application (t41::run, main.cpp).
// Nothing here comes from a vendor's start-up code.
#include <array>
#include <cstdint>

#include "app.hpp"
#include "flexram.hpp"
#include "led.hpp"
#include "lpuart6.hpp"
#include "mmio.hpp"
#include "print.hpp"
#include "stack.hpp"

extern "C" {
// From imxrt1062.ld.
extern std::uint32_t __stack_top__[];
using InitFunction = void (*)();
extern InitFunction __preinit_array_start[], __preinit_array_end[];
extern InitFunction __init_array_start[], __init_array_end[];

void mpc3_t41_reset();
[[noreturn]] void mpc3_t41_start();
void mpc3_t41_fault();
[[noreturn]] void mpc3_t41_fault_report(const std::uint32_t* frame);

// Read by the reset handler from flash: GPR17 (bank split), GPR14 (TCM sizes).
[[gnu::section(".flashrodata"), gnu::used]] const std::uint32_t mpc3_t41_flexram[2] = {
    t41::bank_config(), t41::tcm_sizes()};
}

namespace {

using t41::reg;

// RTWDOG (watchdog 3): may be running when the ROM hands over; the image does not service it.
void disable_rtwdog() {
  constexpr std::uintptr_t kCs = 0x400BC000, kCnt = kCs + 4, kToval = kCs + 8;
  constexpr std::uint32_t kEn = 1u << 7, kUpdate = 1u << 5, kCmd32En = 1u << 13;
  if ((reg(kCs) & kEn) == 0) return;
  // Unlock (one 32-bit write when CMD32EN, else the two 16-bit halves), then reconfigure within
  // the unlock window: disabled, and UPDATE kept so that it can be changed again.
  if (reg(kCs) & kCmd32En) {
    reg(kCnt) = 0xD928C520;
  } else {
    volatile std::uint16_t& cnt16 = *reinterpret_cast<volatile std::uint16_t*>(kCnt);
    cnt16 = 0xC520;
    cnt16 = 0xD928;
  }
  reg(kToval) = 0xFFFF;
  reg(kCs) = (reg(kCs) & ~kEn) | kUpdate;
}

}  // namespace

namespace {

// The vector table: initial SP, reset, the 14 system exceptions, the RT1062's 160 interrupts, all
// on the fault handler (nothing enables an interrupt). 176 words: VTOR needs 1024-byte alignment
// (the table size rounded up to a power of two), which imxrt1062.ld gives the section. The ROM
// does not load SP from it (the reset handler sets SP); it is there for debuggers and the checker.
using Vector = void (*)();
struct Vectors {
  const void* stack_top;
  Vector reset;
  std::array<Vector, 14> system;  // 2 NMI .. 15 SysTick
  std::array<Vector, 160> irq;
};

constexpr std::array<Vector, 14> system_vectors() {
  std::array<Vector, 14> v{};
  for (int n = 2; n < 16; ++n) {
    const bool reserved = (n >= 7 && n <= 10) || n == 13;
    v[n - 2] = reserved ? nullptr : mpc3_t41_fault;
  }
  return v;
}

constexpr std::array<Vector, 160> irq_vectors() {
  std::array<Vector, 160> v{};
  for (auto& e : v) e = mpc3_t41_fault;
  return v;
}

}  // namespace

extern "C" {
extern const Vectors mpc3_t41_vectors;
[[gnu::section(".vectors"), gnu::used]] const Vectors mpc3_t41_vectors = {__stack_top__, mpc3_t41_reset, system_vectors(), irq_vectors()};
}

extern "C" {

[[gnu::naked, gnu::section(".flashtext")]] void mpc3_t41_reset() {
  asm volatile(
      // FlexRAM split: GPR17 = bank kinds, GPR16 |= ITCM_EN | DTCM_EN | FLEXRAM_BANK_CFG_SEL
      // (use GPR17, not the fuses), GPR14 TCM size fields (bits 23:16) = the matching sizes.
      "ldr r0, =0x400AC000\n"
      "ldr r1, =mpc3_t41_flexram\n"
      "ldr r2, [r1]\n"
      "str r2, [r0, #0x44]\n"
      "ldr r2, [r0, #0x40]\n"
      "orr r2, r2, #7\n"
      "str r2, [r0, #0x40]\n"
      "ldr r2, [r0, #0x38]\n"
      "bic r2, r2, #0x00FF0000\n"
      "ldr r3, [r1, #4]\n"
      "orr r2, r2, r3\n"
      "str r2, [r0, #0x38]\n"
      "dsb\n"
      "isb\n"
      // The stack: the top of the DTCM.
      "ldr r0, =__stack_top__\n"
      "mov sp, r0\n"
      // FPU: SCB->CPACR CP10 and CP11 full access.
      "ldr r0, =0xE000ED88\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      // Copy ITCM code and DTCM data from flash, zero .bss (all word aligned by the linker script).
      "ldr r0, =__itcm_load__\n"
      "ldr r1, =__itcm_start__\n"
      "ldr r2, =__itcm_end__\n"
      "1: cmp r1, r2\n"
      "bhs 2f\n"
      "ldr r3, [r0], #4\n"
      "str r3, [r1], #4\n"
      "b 1b\n"
      "2: ldr r0, =__data_load__\n"
      "ldr r1, =__data_start__\n"
      "ldr r2, =__data_end__\n"
      "3: cmp r1, r2\n"
      "bhs 4f\n"
      "ldr r3, [r0], #4\n"
      "str r3, [r1], #4\n"
      "b 3b\n"
      "4: ldr r1, =__bss_start__\n"
      "ldr r2, =__bss_end__\n"
      "movs r3, #0\n"
      "5: cmp r1, r2\n"
      "bhs 6f\n"
      "str r3, [r1], #4\n"
      "b 5b\n"
      // The copied code is fetched through the instruction side: complete the writes first.
      "6: dsb\n"
      "isb\n"
      "ldr r0, =mpc3_t41_start\n"
      "bx r0\n"
      ".ltorg\n");
}

void mpc3_t41_start() {
  disable_rtwdog();
  reg(0xE000ED08) = reinterpret_cast<std::uintptr_t>(&mpc3_t41_vectors);  // SCB->VTOR
  // MemManage, BusFault and UsageFault get their own vectors instead of escalating (SHCSR).
  reg(0xE000ED24) |= (1u << 16) | (1u << 17) | (1u << 18);
  asm volatile("dsb\nisb" ::: "memory");
  t41::paint_stack();
  for (InitFunction* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (InitFunction* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  t41::run();
}

// Every exception but reset: report the exception number, the fault status registers and the
// stacked PC and LR on the UART (when it is up), then blink the LED fast forever.
[[gnu::naked]] void mpc3_t41_fault() {
  asm volatile(
      "mrs r0, msp\n"
      "b mpc3_t41_fault_report\n");
}

void mpc3_t41_fault_report(const std::uint32_t* frame) {
  std::uint32_t ipsr;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  if (t41::uart_ready()) {
    t41::print("\n[t41] exception ");
    t41::print_uint(ipsr & 0x1FF);
    t41::print(" pc ");
    t41::print_hex(frame[6]);
    t41::print(" lr ");
    t41::print_hex(frame[5]);
    t41::print(" CFSR ");
    t41::print_hex(reg(0xE000ED28));
    t41::print(" HFSR ");
    t41::print_hex(reg(0xE000ED2C));
    t41::print("\n");
  }
  t41::led_init();
  for (;;) {
    t41::led_toggle();
    for (volatile std::uint32_t i = 0; i < 2000000; ++i) {
    }
  }
}

}  // extern "C"
