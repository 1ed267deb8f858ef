#include "print.hpp"

#include "lpuart6.hpp"

namespace t41 {

void print(const char* s) {
  std::size_t n = 0;
  while (s[n]) ++n;
  uart_write(s, n);
}

void print_uint(std::uint32_t v) {
  char buf[10];
  int n = 0;
  do buf[n++] = static_cast<char>('0' + v % 10), v /= 10; while (v);
  char out[10];
  for (int i = 0; i < n; ++i) out[i] = buf[n - 1 - i];
  uart_write(out, static_cast<std::size_t>(n));
}

void print_int(std::int32_t v) {
  if (v < 0) {
    uart_write("-", 1);
    print_uint(0u - static_cast<std::uint32_t>(v));
  } else {
    print_uint(static_cast<std::uint32_t>(v));
  }
}

void print_hex(std::uint32_t v) {
  char out[8];
  for (int i = 7; i >= 0; --i, v >>= 4) out[i] = "0123456789abcdef"[v & 0xF];
  uart_write(out, 8);
}

void print_fixed(double v, int decimals) {
  if (decimals < 0) decimals = 0;
  if (decimals > 6) decimals = 6;
  std::uint32_t scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10;
  const bool negative = v < 0;
  const double mag = (negative ? -v : v) * scale + 0.5;
  if (!(mag < 2147483648.0)) {  // also NaN
    print("ovf");
    return;
  }
  const auto r = static_cast<std::uint32_t>(mag);
  if (negative && r != 0) uart_write("-", 1);
  print_uint(r / scale);
  if (decimals == 0) return;
  uart_write(".", 1);
  char frac[6];
  std::uint32_t f = r % scale;
  for (int i = decimals - 1; i >= 0; --i, f /= 10) frac[i] = static_cast<char>('0' + f % 10);
  uart_write(frac, static_cast<std::size_t>(decimals));
}

}  // namespace t41
