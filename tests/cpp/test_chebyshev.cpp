// Chebyshev/ICC operators against independent computations: T_{n+1} vanishes at the nodes, Fejer's
// weights integrate T_j exactly for j <= n, beta and gamma equal composite Gauss-Legendre integrals of the
// series from -1, and the exact integral form equals a fine numerical integral.
#include <mpc3/chebyshev.hpp>

#include "check.hpp"

namespace {

double cheb_t(int j, double x) { return std::cos(j * std::acos(std::fmax(-1.0, std::fmin(1.0, x)))); }

// Many integrands at once, so that each T_j(s) is evaluated once per quadrature node (the M7
// runs this test in QEMU, where cos and acos dominate): a plain table, which check::integrate
// can scale and sum (cheaper to compile than Eigen's fixed-size expressions).
template <int R, int C>
struct Table {
  double v[R][C];
  Table& operator+=(const Table& o) {
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < C; ++j) v[i][j] += o.v[i][j];
    return *this;
  }
  friend Table operator*(double w, Table t) {
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < C; ++j) t.v[i][j] *= w;
    return t;
  }
};
// T_j(s) and (tau - s) T_j(s), j < m: the integrands of beta and gamma.
template <int m>
Table<m, 2> beta_gamma_integrands(double tau, double s) {
  Table<m, 2> r;
  for (int j = 0; j < m; ++j) r.v[j][0] = cheb_t(j, s), r.v[j][1] = (tau - s) * r.v[j][0];
  return r;
}
// T_i(s) T_j(s), i, j < ns: the integrands of the exact form.
template <int ns>
Table<ns, ns> product_integrands(double s) {
  double t[ns];
  for (int j = 0; j < ns; ++j) t[j] = cheb_t(j, s);
  Table<ns, ns> r;
  for (int i = 0; i < ns; ++i)
    for (int j = 0; j < ns; ++j) r.v[i][j] = t[i] * t[j];
  return r;
}

template <int N>
void check_order() {
  const mpc3::ChebyshevOperators<N, double> ops;
  constexpr int m = N + 1;
  for (int k = 0; k < m; ++k) {
    CHECK(std::fabs(cheb_t(m, ops.nodes(k))) < 1e-13);
    if (k > 0) CHECK(ops.nodes(k) < ops.nodes(k - 1));
    for (int j = 0; j < m; ++j) CHECK_NEAR(ops.T(k, j), cheb_t(j, ops.nodes(k)), 1e-13);
  }
  for (int j = 0; j <= N; ++j) {  // Fejer's first rule is exact to degree n
    double q = 0;
    for (int k = 0; k < m; ++k) q += ops.fejer_weights(k) * cheb_t(j, ops.nodes(k));
    CHECK_NEAR(q, mpc3::cheb::integral(j), 1e-14);
  }
  for (int j = 0; j < m; ++j) CHECK_NEAR(ops.T_start(j), cheb_t(j, -1), 0);
  // composite Gauss-Legendre integrals from -1
  for (int k = 0; k < m; ++k) {
    const double tau = ops.nodes(k);
    const Table<m, 2> bg =
        check::integrate([&](double s) { return beta_gamma_integrands<m>(tau, s); }, -1.0, tau);
    for (int j = 0; j < m; ++j) {
      CHECK_NEAR(ops.beta(k, j), bg.v[j][0], 1e-13);
      CHECK_NEAR(ops.gamma(k, j), bg.v[j][1], 1e-13);
    }
  }
  constexpr int ns = N + 3;
  const Table<ns, ns> e = check::integrate(product_integrands<ns>, -1.0, 1.0, 2000);
  for (int i = 0; i < ns; ++i)
    for (int j = 0; j < ns; ++j) CHECK_NEAR(ops.exact_form(i, j), e.v[i][j], 1e-13);
}

template <int... Ns>
void check_orders(std::integer_sequence<int, Ns...>) {
  (check_order<Ns + 1>(), ...);
}

}  // namespace

int main() {
  check_orders(std::make_integer_sequence<int, 16>());
  return check::summary("test_chebyshev");
}
