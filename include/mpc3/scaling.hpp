// Power-of-two scaling of a step's data. The transformed QP of active_set.hpp is homogeneous in
// its data (the linear term and the bounds): scaling both by 2^-e scales the solution and the
// multipliers by 2^-e, exactly (a power of two changes no rounding, short of underflow). Data
// beyond kLarge is brought to about 1 so that nothing derived from it (R^-T f, the multipliers,
// the row products) overflows; data of ordinary size is left alone (e = 0). Beside it, the
// step's two scans of its data: the largest magnitude (for e) and the finiteness test.
#pragma once

#include <cmath>
#include <limits>

namespace mpc3 {

// 2^(max_exponent / 4): about 1e77 in double, 4e9 in float.
template <typename S>
constexpr S kLarge = S(1) * S(std::numeric_limits<S>::max_exponent == 1024 ? 1.157920892373162e77
                                                                              : 4294967296.0);

// e with big = m 2^e, m in [0.5, 1), if big > kLarge; 0 otherwise (also for NaN and inf).
template <typename S>
int power_of_two_exponent(S big) {
  int e = 0;
  if (big > kLarge<S> && big <= std::numeric_limits<S>::max()) std::frexp(big, &e);
  return e;
}

// The largest |x_i|. A NaN entry is skipped (fmax takes the other operand); callers check
// finiteness apart. fmax is one instruction on the M7 (vmaxnm), where Eigen's
// cwiseAbs().maxCoeff() compares and branches: 76 against about 30 instructions for 9 entries.
template <typename D>
typename D::Scalar largest_magnitude(const D& x) {
  typename D::Scalar big = 0;
  for (int j = 0; j < x.cols(); ++j)
    for (int i = 0; i < x.rows(); ++i) big = std::fmax(big, std::fabs(x(i, j)));
  return big;
}

// True if every entry is finite: 0 x is (+-)0 for a finite x and NaN otherwise, and a NaN stays
// NaN through the sum (Eigen's allFinite compares and branches per entry, 6 M7 instructions an
// entry against about 2).
template <typename D>
bool all_finite(const D& x) {
  typename D::Scalar sum = 0;
  for (int j = 0; j < x.cols(); ++j)
    for (int i = 0; i < x.rows(); ++i) sum += x(i, j) * 0;
  return sum == 0;
}

// 2^e; 1 without a libm call for e = 0, the ordinary step (two ldexp calls were 3 % of a warm
// Controller<3,3> step on the M7).
template <typename S>
S power_of_two(int e) {
  return e == 0 ? S(1) : std::ldexp(S(1), e);
}

}  // namespace mpc3
