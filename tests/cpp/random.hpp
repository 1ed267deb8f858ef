// A small deterministic generator (xorshift64*) so tests give the same problems on every target.
#pragma once

#include <cmath>
#include <cstdint>

namespace check {

class Random {
 public:
  explicit Random(std::uint64_t seed) : s_(seed * 2654435761u + 1) {}
  double uniform() {  // [0, 1)
    s_ ^= s_ >> 12;
    s_ ^= s_ << 25;
    s_ ^= s_ >> 27;
    return double((s_ * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
  }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {  // Box-Muller
    const double u = uniform() + 1e-300, v = uniform();
    return std::sqrt(-2 * std::log(u)) * std::cos(6.283185307179586 * v);
  }
  int integer(int lo, int hi) { return lo + int(uniform() * (hi - lo + 1)); }  // [lo, hi]

 private:
  std::uint64_t s_;
};

}  // namespace check
