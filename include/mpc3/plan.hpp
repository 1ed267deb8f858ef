// The trajectory planned by one controller step: x''(tau) = T(tau) alpha per axis in the tau domain,
// with the initial conditions it was planned from. Evaluates position, velocity and control (all
// physical) at any time t in [0, dt] after the step.
#pragma once

#include <Eigen/Core>

#include "chebyshev.hpp"

namespace mpc3 {

template <int N, int Q, typename Scalar = double>
struct Plan {
  using Axes = Eigen::Matrix<Scalar, Q, 1>;
  Eigen::Matrix<Scalar, N + 1, Q> alpha = Eigen::Matrix<Scalar, N + 1, Q>::Zero();
  Scalar slack = 0;
  Scalar half_horizon = 1;  // h = dt/2
  Axes x0 = Axes::Zero(), v0 = Axes::Zero();
  bool valid = false;  // false until a step succeeded

  Scalar tau(Scalar t) const { return t / half_horizon - 1; }

  Axes control(Scalar t) const {
    Axes out;
    const Scalar s = tau(t);
    for (int a = 0; a < Q; ++a)
      out(a) = cheb::evaluate(alpha.col(a), s) / (half_horizon * half_horizon);
    return out;
  }
  Axes velocity(Scalar t) const {
    Axes out;
    const Scalar s = tau(t);
    for (int a = 0; a < Q; ++a) {
      Eigen::Matrix<Scalar, N + 2, 1> v;
      cheb::integrate(alpha.col(a), v);
      out(a) = cheb::evaluate(v, s) / half_horizon + v0(a);
    }
    return out;
  }
  Axes position(Scalar t) const {
    Axes out;
    const Scalar s = tau(t);
    for (int a = 0; a < Q; ++a) {
      Eigen::Matrix<Scalar, N + 2, 1> v;
      Eigen::Matrix<Scalar, N + 3, 1> x;
      cheb::integrate(alpha.col(a), v);
      cheb::integrate(v, x);
      out(a) = cheb::evaluate(x, s) + half_horizon * v0(a) * (s + 1) + x0(a);
    }
    return out;
  }
};

}  // namespace mpc3
