// Stack painting: the free DTCM between the end of .bss and the stack pointer is filled with a
// pattern at start-up; the lowest word that lost it bounds the deepest stack use since.
#pragma once

#include <cstdint>

namespace t41 {

void paint_stack();                 // called once, early, from the start-up code
std::uint32_t stack_high_water();  // bytes below the stack top ever written
std::uint32_t stack_capacity();    // bytes from the end of .bss to the stack top

}  // namespace t41
