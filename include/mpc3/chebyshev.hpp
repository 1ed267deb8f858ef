// Chebyshev operators of Integral Chebyshev Collocation (ICC) for order N, computed once.
//
// x''(tau) = T(tau) alpha with alpha in R^(N+1). beta and gamma are the *definite* integrals from
// tau = -1 (DESIGN.md section 2): x'(tau) = beta(tau) alpha + x'(-1) and
// x(tau) = gamma(tau) alpha + x'(-1)(tau + 1) + x(-1), so beta(-1) = gamma(-1) = 0 and the
// initial conditions are built in. Everything is built in double and stored in Scalar.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace mpc3 {

namespace cheb {

// Chebyshev-Gauss node k of an (n+1)-point set: cos((k + 1/2) pi / (n+1)), descending in k.
inline double node(int k, int num_nodes) {
  const double pi = 3.14159265358979323846;
  return std::cos((k + 0.5) * pi / num_nodes);
}

// T_0(tau) ... T_{size-1}(tau) by the three-term recurrence.
template <typename Row>
void basis(double tau, Row& out) {
  const int size = static_cast<int>(out.size());
  if (size > 0) out(0) = 1;
  if (size > 1) out(1) = tau;
  for (int j = 2; j < size; ++j) out(j) = 2 * tau * out(j - 1) - out(j - 2);
}

// Value at tau of the Chebyshev series with coefficients c (Clenshaw's recurrence).
template <typename Coeffs>
typename Coeffs::Scalar evaluate(const Coeffs& c, typename Coeffs::Scalar tau) {
  using S = typename Coeffs::Scalar;
  S b1 = 0, b2 = 0;
  for (int j = static_cast<int>(c.size()) - 1; j >= 1; --j) {
    const S b0 = 2 * tau * b1 - b2 + c(j);
    b2 = b1;
    b1 = b0;
  }
  return tau * b1 - b2 + (c.size() > 0 ? c(0) : S(0));
}

// Coefficients (degree <= size(c)) of int_{-1}^{tau} of the series c: the recurrence
// int T0 = T1 + T0, int T1 = T2/4 - T0/4,
// int Tk = T(k+1)/(2(k+1)) - T(k-1)/(2(k-1)) - (-1)^k/(k^2-1) T0.
template <typename In, typename Out>
void integrate(const In& c, Out& out) {
  using S = typename Out::Scalar;
  out.setZero();
  for (int k = 0; k < static_cast<int>(c.size()); ++k) {
    const S ck = c(k);
    if (k == 0) {
      out(0) += ck;
      out(1) += ck;
    } else if (k == 1) {
      out(2) += ck / 4;
      out(0) -= ck / 4;
    } else {
      out(k + 1) += ck / S(2 * (k + 1));
      out(k - 1) -= ck / S(2 * (k - 1));
      out(0) -= ck * ((k % 2 == 0) ? S(1) : S(-1)) / S(k * k - 1);
    }
  }
}

// int_{-1}^{1} T_j dtau.
inline double integral(int j) { return (j % 2 == 1) ? 0.0 : 2.0 / (1.0 - double(j) * j); }

}  // namespace cheb

template <int N, typename Scalar = double>
struct ChebyshevOperators {
  static_assert(N >= 1, "Chebyshev order N must be at least 1");
  static constexpr int kCoeffs = N + 1;  // coefficients of x'' (and number of nodes)
  static constexpr int kSeries = N + 3;  // coefficients of x (degree N + 2)

  using Square = Eigen::Matrix<Scalar, kCoeffs, kCoeffs, Eigen::RowMajor>;
  using Row = Eigen::Matrix<Scalar, 1, kCoeffs>;
  using Nodes = Eigen::Matrix<Scalar, kCoeffs, 1>;
  // Column j: the Chebyshev coefficients of x'' (padded), x', x for alpha = e_j.
  using SeriesMap = Eigen::Matrix<Scalar, kSeries, kCoeffs>;
  using SeriesForm = Eigen::Matrix<Scalar, kSeries, kSeries>;

  Nodes nodes;          // Chebyshev-Gauss nodes, descending
  Square T;             // row k: T(tau_k)
  Row T_start;          // T(-1) = (-1)^j
  Square beta, gamma;   // row k: beta(tau_k), gamma(tau_k)
  Nodes fejer_weights;  // Fejer's first rule at the nodes (exact to degree N, N+1 for even N)
  SeriesMap control_series, velocity_series, position_series;
  SeriesForm exact_form;  // (c, d) -> int_{-1}^{1} c(tau) d(tau) dtau on Chebyshev coefficients
  SeriesForm fejer_form;  // the same integral by Fejer's rule at the nodes

  // beta(tau) for any tau (the rows at t0 + Ts): x'(tau) - x'(-1) = beta(tau) alpha.
  Row beta_at(double tau) const {
    Eigen::Matrix<double, 1, kSeries> b;
    cheb::basis(tau, b);
    return (b * velocity_series.template cast<double>()).template cast<Scalar>();
  }

  ChebyshevOperators() {
    using D = Eigen::Matrix<double, kSeries, kCoeffs>;
    D ctrl = D::Zero(), vel = D::Zero(), pos = D::Zero();
    for (int j = 0; j < kCoeffs; ++j) {
      Eigen::Matrix<double, kSeries, 1> c = Eigen::Matrix<double, kSeries, 1>::Zero(), v, x;
      c(j) = 1;
      cheb::integrate(c.head(kSeries - 1).eval(), v);
      cheb::integrate(v.head(kSeries - 1).eval(), x);
      ctrl.col(j) = c;
      vel.col(j) = v;
      pos.col(j) = x;
    }
    control_series = ctrl.template cast<Scalar>();
    velocity_series = vel.template cast<Scalar>();
    position_series = pos.template cast<Scalar>();

    Eigen::Matrix<double, kCoeffs, kSeries> phi;  // T_0..T_{N+2} at the nodes
    for (int k = 0; k < kCoeffs; ++k) {
      const double tau = cheb::node(k, kCoeffs);
      nodes(k) = Scalar(tau);
      Eigen::Matrix<double, 1, kSeries> b;
      cheb::basis(tau, b);
      phi.row(k) = b;
      T.row(k) = b.head(kCoeffs).template cast<Scalar>();
      beta.row(k) = (b * vel).template cast<Scalar>();
      gamma.row(k) = (b * pos).template cast<Scalar>();
    }
    for (int j = 0; j < kCoeffs; ++j) T_start(j) = Scalar((j % 2 == 0) ? 1 : -1);

    const double pi = 3.14159265358979323846;
    Eigen::Matrix<double, kCoeffs, 1> w;
    for (int k = 0; k < kCoeffs; ++k) {
      const double theta = (k + 0.5) * pi / kCoeffs;
      double sum = 0;
      for (int j = 1; j <= kCoeffs / 2; ++j) sum += std::cos(2 * j * theta) / (4.0 * j * j - 1);
      w(k) = (2.0 / kCoeffs) * (1 - 2 * sum);
    }
    fejer_weights = w.template cast<Scalar>();
    fejer_form = (phi.transpose() * w.asDiagonal() * phi).template cast<Scalar>();

    // int T_i T_j = (int T_{i+j} + int T_{|i-j|}) / 2
    for (int i = 0; i < kSeries; ++i)
      for (int j = 0; j < kSeries; ++j)
        exact_form(i, j) = Scalar(0.5 * (cheb::integral(i + j) + cheb::integral(i > j ? i - j : j - i)));
  }
};

}  // namespace mpc3
