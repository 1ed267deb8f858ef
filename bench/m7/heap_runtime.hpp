// The counted heap of the M7 benchmark images of allocating peers (heap_runtime.cpp).
#pragma once

#include <cstddef>

namespace m7_heap {
extern unsigned long calls;  // malloc, calloc and realloc calls so far (operator new included)
std::size_t high_water();    // bytes of RAM the heap has taken so far (newlib malloc's break)
}  // namespace m7_heap
