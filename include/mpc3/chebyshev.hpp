// Chebyshev operators of Integral Chebyshev Collocation (ICC) for order N, computed once.
//
// x''(tau) = T(tau) alpha with alpha in R^(N+1). beta and gamma are the *definite* integrals from
// tau = -1 (DESIGN.md section 2): x'(tau) = beta(tau) alpha + x'(-1) and
// x(tau) = gamma(tau) alpha + x'(-1)(tau + 1) + x(-1), so beta(-1) = gamma(-1) = 0 and the
// initial conditions are built in. Everything is built in double and stored in Scalar.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <type_traits>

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

// The operators of order n at runtime size, in double, row-major, into caller storage:
// nodes (n+1), T, beta, gamma ((n+1) x (n+1), row k at node k), T_start (n+1), Fejer weights
// (n+1), the control, velocity and position series ((n+3) x (n+1), column j the Chebyshev
// coefficients of x'', x', x for alpha = e_j), and the exact and Fejer forms ((n+3) x (n+3)).
// Set-up code with runtime bounds on purpose: one body serves every order, where fixed-size
// loops unrolled per order cost seconds of compile time each (README, "Build times").
struct OperatorArrays {
  double *nodes, *T, *T_start, *beta, *gamma, *fejer_weights;
  double *control_series, *velocity_series, *position_series, *exact_form, *fejer_form;
};

inline void build_operators(int n, const OperatorArrays& out) {
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1>;  // maps only: nothing is allocated
  using RowMap = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
  const int m = n + 1, ms = n + 3;
  const double pi = 3.14159265358979323846;
  RowMap ctrl(out.control_series, ms, m), vel(out.velocity_series, ms, m),
      pos(out.position_series, ms, m);
  ctrl.setZero();
  using Column = Eigen::Map<Vec, 0, Eigen::InnerStride<>>;
  for (int j = 0; j < m; ++j) {  // column j: e_j integrated once and twice
    ctrl(j, j) = 1;
    const Column c(out.control_series + j, ms, Eigen::InnerStride<>(m));
    Column v(out.velocity_series + j, ms, Eigen::InnerStride<>(m));
    Column x(out.position_series + j, ms, Eigen::InnerStride<>(m));
    cheb::integrate(c.head(ms - 1), v);
    cheb::integrate(v.head(ms - 1), x);
  }
  // phi_k = T_0..T_{n+2} at node k, by the recurrence, kept in row k of exact_form until the
  // Fejer form is built (exact_form has n+3 >= n+1 rows of n+3).
  RowMap phi(out.exact_form, ms, ms);
  for (int k = 0; k < m; ++k) {
    const double tau = cheb::node(k, m), theta = (k + 0.5) * pi / m;
    out.nodes[k] = tau;
    auto row = phi.row(k);
    cheb::basis(tau, row);
    double w = 0;
    for (int j = 1; j <= m / 2; ++j) w += std::cos(2 * j * theta) / (4.0 * j * j - 1);
    out.fejer_weights[k] = (2.0 / m) * (1 - 2 * w);
    for (int j = 0; j < m; ++j) {
      out.T[k * m + j] = phi(k, j);
      out.beta[k * m + j] = phi.row(k).dot(vel.col(j));
      out.gamma[k * m + j] = phi.row(k).dot(pos.col(j));
    }
  }
  for (int j = 0; j < m; ++j) out.T_start[j] = (j % 2 == 0) ? 1 : -1;
  for (int i = 0; i < ms; ++i)
    for (int j = 0; j < ms; ++j) {
      double f = 0;  // sum_k w_k T_i(tau_k) T_j(tau_k)
      for (int k = 0; k < m; ++k) f += out.fejer_weights[k] * phi(k, i) * phi(k, j);
      out.fejer_form[i * ms + j] = f;
    }
  for (int i = 0; i < ms; ++i)  // int T_i T_j = (int T_{i+j} + int T_{|i-j|}) / 2
    for (int j = 0; j < ms; ++j)
      out.exact_form[i * ms + j] = 0.5 * (cheb::integral(i + j) + cheb::integral(i > j ? i - j : j - i));
}

template <int N, typename Scalar = double>
struct ChebyshevOperators {
  static_assert(N >= 1, "Chebyshev order N must be at least 1");
  static constexpr int kCoeffs = N + 1;  // coefficients of x'' (and number of nodes)
  static constexpr int kSeries = N + 3;  // coefficients of x (degree N + 2)

  using Square = Eigen::Matrix<Scalar, kCoeffs, kCoeffs, Eigen::RowMajor>;
  using Row = Eigen::Matrix<Scalar, 1, kCoeffs>;
  using Nodes = Eigen::Matrix<Scalar, kCoeffs, 1>;
  // Column j: the Chebyshev coefficients of x'' (padded), x', x for alpha = e_j.
  using SeriesMap = Eigen::Matrix<Scalar, kSeries, kCoeffs, Eigen::RowMajor>;
  using SeriesForm = Eigen::Matrix<Scalar, kSeries, kSeries, Eigen::RowMajor>;

  Nodes nodes;          // Chebyshev-Gauss nodes, descending
  Square T;             // row k: T(tau_k)
  Row T_start;          // T(-1) = (-1)^j
  Square beta, gamma;   // row k: beta(tau_k), gamma(tau_k)
  Nodes fejer_weights;  // Fejer's first rule at the nodes (exact to degree N, N+1 for even N)
  SeriesMap control_series, velocity_series, position_series;
  SeriesForm exact_form;  // (c, d) -> int_{-1}^{1} c(tau) d(tau) dtau on Chebyshev coefficients
  SeriesForm fejer_form;  // the same integral by Fejer's rule at the nodes

  ChebyshevOperators() {
    if constexpr (std::is_same<Scalar, double>::value) {
      build_operators(N, {nodes.data(), T.data(), T_start.data(), beta.data(), gamma.data(),
                          fejer_weights.data(), control_series.data(), velocity_series.data(),
                          position_series.data(), exact_form.data(), fejer_form.data()});
    } else {
      const ChebyshevOperators<N, double> d;
      nodes = d.nodes.template cast<Scalar>(), T = d.T.template cast<Scalar>();
      T_start = d.T_start.template cast<Scalar>(), beta = d.beta.template cast<Scalar>();
      gamma = d.gamma.template cast<Scalar>(), fejer_weights = d.fejer_weights.template cast<Scalar>();
      control_series = d.control_series.template cast<Scalar>();
      velocity_series = d.velocity_series.template cast<Scalar>();
      position_series = d.position_series.template cast<Scalar>();
      exact_form = d.exact_form.template cast<Scalar>(), fejer_form = d.fejer_form.template cast<Scalar>();
    }
  }

  // beta(tau) for any tau (the rows at t0 + Ts): x'(tau) - x'(-1) = beta(tau) alpha.
  Row beta_at(double tau) const {
    Eigen::Matrix<double, 1, kSeries> b;
    cheb::basis(tau, b);
    return (b * velocity_series.template cast<double>()).template cast<Scalar>();
  }
};

}  // namespace mpc3
