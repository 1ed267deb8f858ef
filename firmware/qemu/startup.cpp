// Start-up of the emulator target (QEMU mps2-an500, Cortex-M7 with FPv5-D16): the vector table,
// the reset handler (FPU on before any floating-point instruction, .data copied, .bss zeroed,
// the stack painted, static constructors run), main, then the exit status through semihosting.
// Faults and unexpected exceptions print their state and exit with code 4; abort() and friends
// exit with 5. Nothing here comes from a vendor's start-up code.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "semihosting.hpp"

extern "C" {
// From the linker script (mps2_an500.ld).
extern std::uint32_t __data_load__[], __data_start__[], __data_end__[];
extern std::uint32_t __bss_start__[], __bss_end__[];
extern std::uint32_t __stack_limit__[], __stack_top__[];
using InitFunction = void (*)();
extern InitFunction __preinit_array_start[], __preinit_array_end[];
extern InitFunction __init_array_start[], __init_array_end[];

int main();
void mpc3_qemu_reset();
[[noreturn]] void mpc3_qemu_start();
void mpc3_qemu_fault();
[[noreturn]] void mpc3_qemu_fault_report(const std::uint32_t* frame);
}

namespace {

constexpr std::uint32_t kPaint = 0xC5AC5AC5u;  // stack painting pattern

volatile std::uint32_t& reg(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// Bytes of the stack region ever written (the lowest word that lost its paint).
std::size_t stack_high_water() {
  const std::uint32_t* p = __stack_limit__;
  while (p < __stack_top__ && *p == kPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<const char*>(__stack_top__) -
                                  reinterpret_cast<const char*>(p));
}

}  // namespace

extern "C" {

// Entered from the vector table. Naked: no compiler-generated code (which could use an FP
// register) runs before CPACR grants CP10/CP11 full access.
[[gnu::naked]] void mpc3_qemu_reset() {
  asm volatile(
      "movw r0, #0xED88\n"  // SCB->CPACR = 0xE000ED88
      "movt r0, #0xE000\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "b mpc3_qemu_start\n");
}

void mpc3_qemu_start() {
  // MemManage, BusFault and UsageFault get their own vectors instead of escalating (SHCSR).
  reg(0xE000ED24) |= (1u << 16) | (1u << 17) | (1u << 18);
  for (std::uint32_t *s = __data_load__, *d = __data_start__; d < __data_end__;) *d++ = *s++;
  for (std::uint32_t* d = __bss_start__; d < __bss_end__;) *d++ = 0;
  {  // paint the stack below the current frame
    std::uint32_t sp;
    asm volatile("mov %0, sp" : "=r"(sp));
    std::uint32_t* end = reinterpret_cast<std::uint32_t*>(sp) - 64;
    for (std::uint32_t* p = __stack_limit__; p < end; ++p) *p = kPaint;
  }
  for (InitFunction* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (InitFunction* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int code = main();
  std::printf("[m7] exit %d, stack high-water %u of %u bytes\n", code,
              static_cast<unsigned>(stack_high_water()),
              static_cast<unsigned>(reinterpret_cast<char*>(__stack_top__) -
                                    reinterpret_cast<char*>(__stack_limit__)));
  mpc3_qemu::exit(code);
}

// Every exception but reset: report the exception number, the fault status registers and the
// PC and LR stacked by the hardware, then exit with code 4. Naked: the frame is at MSP on entry.
[[gnu::naked]] void mpc3_qemu_fault() {
  asm volatile(
      "mrs r0, msp\n"
      "b mpc3_qemu_fault_report\n");
}

[[noreturn]] void mpc3_qemu_fault_report(const std::uint32_t* frame) {
  std::uint32_t ipsr;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  std::printf("\n[m7] exception %u at pc %08x (lr %08x): CFSR %08x HFSR %08x MMFAR %08x BFAR %08x\n",
              static_cast<unsigned>(ipsr & 0x1FF), static_cast<unsigned>(frame[6]),
              static_cast<unsigned>(frame[5]), static_cast<unsigned>(reg(0xE000ED28)),
              static_cast<unsigned>(reg(0xE000ED2C)), static_cast<unsigned>(reg(0xE000ED34)),
              static_cast<unsigned>(reg(0xE000ED38)));
  mpc3_qemu::exit(mpc3_qemu::kExitFault);
}

// The vector table: initial stack pointer, reset, then every system exception and the 32 device
// interrupts of the mps2-an500 on the fault handler (nothing here enables an interrupt).
using Vector = void (*)();
[[gnu::section(".isr_vector"), gnu::used]] const Vector mpc3_qemu_vectors[16 + 32] = {
    reinterpret_cast<Vector>(__stack_top__),
    mpc3_qemu_reset,
    // 2 NMI .. 15 SysTick, 16.. device interrupts
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    nullptr, nullptr, nullptr, nullptr,  // reserved
    mpc3_qemu_fault, mpc3_qemu_fault, nullptr, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault, mpc3_qemu_fault,
    mpc3_qemu_fault, mpc3_qemu_fault,
};

// ---- what the C and C++ runtimes expect of a hosted system, reduced to this target -------------

[[noreturn]] void _exit(int code) { mpc3_qemu::exit(code); }
[[noreturn]] void exit(int code) { mpc3_qemu::exit(code); }
[[noreturn]] void abort() {
  std::printf("\n[m7] abort()\n");
  mpc3_qemu::exit(mpc3_qemu::kExitAbort);
}
[[noreturn]] void __assert_func(const char* file, int line, const char* func, const char* expr) {
  std::printf("\n[m7] assertion failed: %s:%d: %s: %s\n", file, line, func ? func : "?", expr);
  mpc3_qemu::exit(mpc3_qemu::kExitAbort);
}
[[noreturn]] void __cxa_pure_virtual() {
  std::printf("\n[m7] pure virtual call\n");
  mpc3_qemu::exit(mpc3_qemu::kExitAbort);
}
// Static destructors never run (main's return ends the emulation): registering them is a no-op,
// which also keeps newlib's atexit table (and its allocation beyond 32 entries) out.
int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }
int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
int atexit(void (*)()) { return 0; }
void* __dso_handle = nullptr;
// Guards of function-local statics, single-threaded (ARM EABI: a 32-bit guard, bit 0 set once
// initialised). libstdc++'s own versions would pull in its exception machinery, whose emergency
// pool allocates from the heap in a static constructor (the malloc trap fires before main).
int __cxa_guard_acquire(int* guard) { return (*guard & 1) == 0; }
void __cxa_guard_release(int* guard) { *guard = 1; }
void __cxa_guard_abort(int*) {}

}  // extern "C"
