// ARM semihosting for the QEMU emulator target (mps2-an500, Cortex-M7): console output and the
// exit status. QEMU must run with -semihosting-config enable=on; without it BKPT 0xAB faults.
#pragma once

#include <cstddef>

namespace mpc3_qemu {

// Exit codes of the emulator target (the test's own code when main returns).
enum ExitCode : int {
  kExitMallocTrap = 3,  // malloc/free/new or friends were called
  kExitFault = 4,       // HardFault or another unexpected exception
  kExitAbort = 5,       // abort(), a failed assert(), a pure virtual call
};

// Writes n bytes to the host console (QEMU's stderr).
void write(const char* s, std::size_t n);
// Writes a NUL-terminated string.
void write(const char* s);
// Ends the emulation with this exit status (SYS_EXIT_EXTENDED): never returns.
[[noreturn]] void exit(int code);

}  // namespace mpc3_qemu
