// Semihosting calls: BKPT 0xAB with the operation in r0 and its argument in r1 (ARM's "Semihosting
// for AArch32 and AArch64", version 2). Output is buffered per line and written with SYS_WRITE0.
#include "semihosting.hpp"

#include <cstdint>

namespace mpc3_qemu {
namespace {

enum : int { kSysWrite0 = 0x04, kSysExit = 0x18, kSysExitExtended = 0x20 };
constexpr std::uint32_t kApplicationExit = 0x20026;  // ADP_Stopped_ApplicationExit

int call(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

char line[257];
std::size_t used = 0;

void flush() {
  if (used == 0) return;
  line[used] = '\0';
  call(kSysWrite0, line);
  used = 0;
}

}  // namespace

void write(const char* s, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const char c = s[i];
    if (c == '\0') continue;  // SYS_WRITE0 cannot carry a NUL
    line[used++] = c;
    if (c == '\n' || used == sizeof(line) - 1) flush();
  }
}

void write(const char* s) {
  std::size_t n = 0;
  while (s[n]) ++n;
  write(s, n);
}

void exit(int code) {
  flush();
  const std::uint32_t block[2] = {kApplicationExit, static_cast<std::uint32_t>(code)};
  call(kSysExitExtended, block);
  // Only reached if the host ignored SYS_EXIT_EXTENDED: plain SYS_EXIT (status 0 or 1 at best).
  call(kSysExit, reinterpret_cast<const void*>(code == 0 ? kApplicationExit : 0x20024u));
  for (;;) asm volatile("wfi");
}

}  // namespace mpc3_qemu
