// Images that must fail, to prove each failure path reaches CTest as a non-zero exit status:
//   MPC3_TRAP_KIND 1  a failing CHECK   -> check::summary returns 1 -> exit 1
//                  2  malloc            -> the malloc trap          -> exit 3
//                  3  operator new      -> the malloc trap          -> exit 3
//                  4  an undefined instruction -> the fault handler -> exit 4
#include <cstdlib>
#include <new>

#include "check.hpp"

#ifndef MPC3_TRAP_KIND
#error "define MPC3_TRAP_KIND"
#endif

namespace {
void* volatile sink;
}

int main() {
  CHECK(1 + 1 == 2);
#if MPC3_TRAP_KIND == 1
  CHECK(1 + 1 == 3);  // deliberately false
#elif MPC3_TRAP_KIND == 2
  sink = std::malloc(24);
#elif MPC3_TRAP_KIND == 3
  sink = new int[6];
#elif MPC3_TRAP_KIND == 4
  asm volatile("udf #0");  // a permanently undefined instruction: UsageFault
#endif
  return check::summary("traps");
}
