// printf and friends for the emulator target, without newlib's stdio (whose printf allocates
// through _malloc_r, and whose floating-point conversion allocates through Balloc).
//
// Supported: flags - + space # 0, width and precision (also *), length hh h l ll z j t L,
// conversions d i u o x X c s p % f F e E g G. Floating-point values are converted in double
// arithmetic: up to 17 significant digits, the last of them may be off by one unit (this is for
// test and benchmark output, not for round-tripping). %n and %a are not supported.
#include <cmath>
#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "semihosting.hpp"

namespace {

struct Sink {
  char* buf;        // null: console
  std::size_t cap;  // capacity of buf including the terminating NUL
  std::size_t n = 0;
  void put(char c) {
    if (buf) {
      if (n + 1 < cap) buf[n] = c;
    } else {
      mpc3_qemu::write(&c, 1);
    }
    ++n;
  }
  void put(const char* s, std::size_t len) {
    for (std::size_t i = 0; i < len; ++i) put(s[i]);
  }
  void pad(char c, int count) {
    for (int i = 0; i < count; ++i) put(c);
  }
};

struct Spec {
  bool left = false, plus = false, space = false, alt = false, zero = false;
  int width = 0, precision = -1;
};

// Emits prefix (sign, 0x) and body with width padding: zero padding goes between the two.
void emit(Sink& out, const Spec& sp, const char* prefix, int plen, const char* body, int blen,
          bool zero_ok) {
  const int padding = sp.width > plen + blen ? sp.width - plen - blen : 0;
  if (sp.left) {
    out.put(prefix, plen), out.put(body, blen), out.pad(' ', padding);
  } else if (sp.zero && zero_ok) {
    out.put(prefix, plen), out.pad('0', padding), out.put(body, blen);
  } else {
    out.pad(' ', padding), out.put(prefix, plen), out.put(body, blen);
  }
}

void format_integer(Sink& out, const Spec& sp, unsigned long long mag, bool negative, int base,
                    bool upper, bool is_signed, bool pointer) {
  char digits[32];
  int nd = 0;
  const char* set = upper ? "0123456789ABCDEF" : "0123456789abcdef";
  while (mag) digits[nd++] = set[mag % base], mag /= base;
  const int min_digits = sp.precision >= 0 ? sp.precision : 1;
  char body[64];
  int blen = 0;
  for (int i = nd; i < min_digits && blen < 32; ++i) body[blen++] = '0';
  for (int i = nd - 1; i >= 0; --i) body[blen++] = digits[i];
  if (base == 8 && sp.alt && (blen == 0 || body[0] != '0')) {
    for (int i = blen; i > 0; --i) body[i] = body[i - 1];
    body[0] = '0', ++blen;
  }
  char prefix[3];
  int plen = 0;
  if (is_signed) {
    if (negative) prefix[plen++] = '-';
    else if (sp.plus) prefix[plen++] = '+';
    else if (sp.space) prefix[plen++] = ' ';
  }
  if (base == 16 && (pointer || (sp.alt && nd > 0))) prefix[plen++] = '0', prefix[plen++] = upper ? 'X' : 'x';
  emit(out, sp, prefix, plen, body, blen, sp.precision < 0);
}

// v * 10^k in double arithmetic (exact powers up to 1e22; division for negative k).
double scale10(double v, int k) {
  static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  while (k > 22) v *= 1e22, k -= 22;
  while (k < -22) v /= 1e22, k += 22;
  return k >= 0 ? v * p10[k] : v / p10[-k];
}

// Nearest integer of 0 <= s < 2^63, ties to even (as printf does for exactly representable ties).
unsigned long long round_even(double s) {
  const auto r = static_cast<unsigned long long>(s);
  const double frac = s - static_cast<double>(r);
  return r + ((frac > 0.5 || (frac == 0.5 && (r & 1))) ? 1 : 0);
}

unsigned long long pow10u(int k) {
  unsigned long long p = 1;
  while (k-- > 0) p *= 10;
  return p;
}

// The first nd (1..17) significant decimal digits of v > 0 (finite), rounded, as characters, and
// the decimal exponent x: v ~ d0.d1d2... * 10^x.
void significant(double v, int nd, char* d, int& x) {
  x = static_cast<int>(std::floor(std::log10(v)));
  unsigned long long r = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const double s = scale10(v, nd - 1 - x);
    r = round_even(s);
    if (r >= pow10u(nd)) {
      ++x;  // estimate too low (or rounded up to the next power of ten)
      continue;
    }
    if (r < pow10u(nd - 1)) {
      --x;
      continue;
    }
    break;
  }
  if (r >= pow10u(nd)) r /= 10;
  for (int i = nd - 1; i >= 0; --i) d[i] = char('0' + r % 10), r /= 10;
}

// Digits 0..count-1 of a digit string padded with zeros beyond its length.
char digit_at(const char* d, int nd, int i) { return i < nd ? d[i] : '0'; }

void format_float(Sink& out, const Spec& sp, double v, char conv) {
  const bool upper = conv == 'E' || conv == 'G' || conv == 'F';
  char prefix[2];
  int plen = 0;
  if (std::signbit(v)) prefix[plen++] = '-';
  else if (sp.plus) prefix[plen++] = '+';
  else if (sp.space) prefix[plen++] = ' ';
  v = std::fabs(v);
  if (!std::isfinite(v)) {
    const char* s = std::isnan(v) ? (upper ? "NAN" : "nan") : (upper ? "INF" : "inf");
    emit(out, sp, prefix, plen, s, 3, false);
    return;
  }
  int precision = sp.precision < 0 ? 6 : sp.precision;
  if (precision > 60) precision = 60;
  char body[400];
  int blen = 0;
  char d[80];
  const char lc = char(conv | 0x20);
  bool strip = false;  // %g without '#': remove trailing zeros
  char style = lc;     // 'f' or 'e'
  int nd = 0, x = 0;
  if (lc == 'g') {
    const int p = precision == 0 ? 1 : precision;
    nd = p > 17 ? 17 : p;
    if (v == 0) {
      for (int i = 0; i < nd; ++i) d[i] = '0';
      x = 0;
    } else {
      significant(v, nd, d, x);
    }
    style = (x < p && x >= -4) ? 'f' : 'e';
    precision = style == 'f' ? p - 1 - x : p - 1;
    strip = !sp.alt;
  } else if (lc == 'e') {
    nd = precision + 1 > 17 ? 17 : precision + 1;
    if (v == 0) {
      for (int i = 0; i < nd; ++i) d[i] = '0';
      x = 0;
    } else {
      significant(v, nd, d, x);
    }
  } else {  // 'f': round v 10^precision to an integer when it fits, else 17 significant digits
    const double s = scale10(v, precision);
    if (s < 9.0e18) {
      unsigned long long r = round_even(s);
      char rev[80];
      int n = 0;
      do rev[n++] = char('0' + r % 10), r /= 10; while (r);
      while (n < precision + 1) rev[n++] = '0';  // at least one digit before the point
      for (int i = 0; i < n; ++i) d[i] = rev[n - 1 - i];
      nd = n, x = n - 1 - precision;
    } else {
      nd = 17;
      significant(v, nd, d, x);
    }
  }
  if (style == 'f') {
    // integer part: digits 0..x (x >= 0), fraction: precision digits after that
    if (x < 0) {
      body[blen++] = '0';
    } else {
      for (int i = 0; i <= x && blen < 340; ++i) body[blen++] = digit_at(d, nd, i);
    }
    if (precision > 0 || sp.alt) body[blen++] = '.';
    for (int i = 0; i < precision; ++i) {
      const int idx = x + 1 + i;  // index in the digit string of 10^-(i+1)
      body[blen++] = idx < 0 ? '0' : digit_at(d, nd, idx);
    }
  } else {
    body[blen++] = d[0];
    if (precision > 0 || sp.alt) body[blen++] = '.';
    for (int i = 1; i <= precision; ++i) body[blen++] = digit_at(d, nd, i);
  }
  if (strip) {
    bool has_point = false;
    for (int i = 0; i < blen; ++i) has_point |= body[i] == '.';
    if (has_point) {
      while (blen > 0 && body[blen - 1] == '0') --blen;
      if (blen > 0 && body[blen - 1] == '.') --blen;
    }
  }
  if (style == 'e') {
    body[blen++] = upper ? 'E' : 'e';
    body[blen++] = x < 0 ? '-' : '+';
    const int ax = x < 0 ? -x : x;
    if (ax >= 100) body[blen++] = char('0' + ax / 100);
    body[blen++] = char('0' + ax / 10 % 10);
    body[blen++] = char('0' + ax % 10);
  }
  emit(out, sp, prefix, plen, body, blen, true);
}

int format(Sink& out, const char* f, va_list ap) {
  while (*f) {
    if (*f != '%') {
      out.put(*f++);
      continue;
    }
    ++f;
    Spec sp;
    for (;; ++f) {
      if (*f == '-') sp.left = true;
      else if (*f == '+') sp.plus = true;
      else if (*f == ' ') sp.space = true;
      else if (*f == '#') sp.alt = true;
      else if (*f == '0') sp.zero = true;
      else break;
    }
    if (*f == '*') {
      sp.width = va_arg(ap, int), ++f;
      if (sp.width < 0) sp.left = true, sp.width = -sp.width;
    } else {
      while (*f >= '0' && *f <= '9') sp.width = sp.width * 10 + (*f++ - '0');
    }
    if (*f == '.') {
      ++f;
      sp.precision = 0;
      if (*f == '*') {
        sp.precision = va_arg(ap, int), ++f;
        if (sp.precision < 0) sp.precision = -1;
      } else {
        while (*f >= '0' && *f <= '9') sp.precision = sp.precision * 10 + (*f++ - '0');
      }
    }
    int len = 0;  // -2 hh, -1 h, 0 int, 1 long, 2 long long, 3 size_t/ptrdiff_t/intmax_t
    for (;; ++f) {
      if (*f == 'h') len = len == -1 ? -2 : -1;
      else if (*f == 'l') len = len == 1 ? 2 : 1;
      else if (*f == 'z' || *f == 't') len = 1;  // 32-bit target: size_t is unsigned int/long
      else if (*f == 'j') len = 2;
      else if (*f == 'L') len = 0;
      else break;
    }
    const char conv = *f ? *f++ : '\0';
    switch (conv) {
      case 'd':
      case 'i': {
        long long v = len == 2 ? va_arg(ap, long long) : len == 1 ? va_arg(ap, long) : va_arg(ap, int);
        if (len == -1) v = static_cast<short>(v);
        if (len == -2) v = static_cast<signed char>(v);
        const unsigned long long mag = v < 0 ? 0ull - static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v);
        format_integer(out, sp, mag, v < 0, 10, false, true, false);
        break;
      }
      case 'u':
      case 'o':
      case 'x':
      case 'X': {
        unsigned long long v = len == 2 ? va_arg(ap, unsigned long long)
                               : len == 1 ? va_arg(ap, unsigned long) : va_arg(ap, unsigned);
        if (len == -1) v = static_cast<unsigned short>(v);
        if (len == -2) v = static_cast<unsigned char>(v);
        const int base = conv == 'u' ? 10 : conv == 'o' ? 8 : 16;
        format_integer(out, sp, v, false, base, conv == 'X', false, false);
        break;
      }
      case 'p': {
        const auto v = reinterpret_cast<std::uintptr_t>(va_arg(ap, void*));
        format_integer(out, sp, v, false, 16, false, false, true);
        break;
      }
      case 'c': {
        const char c = static_cast<char>(va_arg(ap, int));
        emit(out, sp, "", 0, &c, 1, false);
        break;
      }
      case 's': {
        const char* s = va_arg(ap, const char*);
        if (!s) s = "(null)";
        int n = 0;
        while (s[n] && (sp.precision < 0 || n < sp.precision)) ++n;
        emit(out, sp, "", 0, s, n, false);
        break;
      }
      case 'f':
      case 'F':
      case 'e':
      case 'E':
      case 'g':
      case 'G':
        format_float(out, sp, va_arg(ap, double), conv);
        break;
      case '%':
        out.put('%');
        break;
      case '\0':
        return static_cast<int>(out.n);
      default:  // unsupported: show it
        out.put('%'), out.put(conv);
        break;
    }
  }
  return static_cast<int>(out.n);
}

}  // namespace

extern "C" {

int vsnprintf(char* buf, std::size_t cap, const char* f, va_list ap) {
  Sink out{buf, cap};
  const int n = format(out, f, ap);
  if (buf && cap > 0) buf[out.n < cap ? out.n : cap - 1] = '\0';
  return n;
}

int snprintf(char* buf, std::size_t cap, const char* f, ...) {
  va_list ap;
  va_start(ap, f);
  const int n = vsnprintf(buf, cap, f, ap);
  va_end(ap);
  return n;
}

int vprintf(const char* f, va_list ap) {
  Sink out{nullptr, 0};
  return format(out, f, ap);
}

int printf(const char* f, ...) {
  va_list ap;
  va_start(ap, f);
  const int n = vprintf(f, ap);
  va_end(ap);
  return n;
}

// GCC turns printf("text\n") into puts and printf("%c", c) into putchar.
int puts(const char* s) {
  mpc3_qemu::write(s);
  mpc3_qemu::write("\n", 1);
  return 1;
}

int putchar(int c) {
  const char ch = static_cast<char>(c);
  mpc3_qemu::write(&ch, 1);
  return c;
}

}  // extern "C"
