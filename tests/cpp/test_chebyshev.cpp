// Chebyshev/ICC operators against independent computations: T_{n+1} vanishes at the nodes, Fejer's
// weights integrate T_j exactly for j <= n, beta and gamma equal composite Gauss-Legendre integrals of the
// series from -1, and the exact integral form equals a fine numerical integral.
#include <mpc3/chebyshev.hpp>

#include "check.hpp"

namespace {

// int_{-1}^{b} g, by check.hpp's composite Gauss-Legendre rule.
template <typename G>
double integrate(G g, double b, int panels = 200) {
  return check::integrate(g, -1.0, b, panels);
}

double cheb_t(int j, double x) { return std::cos(j * std::acos(std::fmax(-1.0, std::fmin(1.0, x)))); }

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
  for (int k = 0; k < m; ++k) {
    const double tau = ops.nodes(k);
    for (int j = 0; j < m; ++j) {
      const double b = integrate([&](double s) { return cheb_t(j, s); }, tau);
      const double g = integrate([&](double s) { return (tau - s) * cheb_t(j, s); }, tau);
      CHECK_NEAR(ops.beta(k, j), b, 1e-13);
      CHECK_NEAR(ops.gamma(k, j), g, 1e-13);
    }
  }
  constexpr int ns = N + 3;
  for (int i = 0; i < ns; ++i)
    for (int j = 0; j < ns; ++j) {
      const double e = integrate([&](double s) { return cheb_t(i, s) * cheb_t(j, s); }, 1.0, 2000);
      CHECK_NEAR(ops.exact_form(i, j), e, 1e-13);
    }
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
