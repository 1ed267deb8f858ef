// The application's entry (main.cpp), called by the start-up code once the C++ runtime is up.
// Not `main`: C++ forbids calling main, and the start-up code has to.
#pragma once

namespace t41 {

[[noreturn]] void run();

}  // namespace t41
