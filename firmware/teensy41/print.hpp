// Console text on the UART without printf (newlib's allocates): strings, integers, fixed point.
#pragma once

#include <cstdint>

namespace t41 {

void print(const char* s);
void print_uint(std::uint32_t v);
void print_int(std::int32_t v);
void print_hex(std::uint32_t v);  // 8 digits
// v rounded to `decimals` (0..6) digits after the point; |v| must be below 2^31 / 10^decimals,
// larger values print as "ovf".
void print_fixed(double v, int decimals);

}  // namespace t41
