// A minimal test harness: printf only (it also runs on the bare-metal M7 target), no exceptions.
// Each test program ends with check::summary(), which prints "N passed, N failed" and returns the
// process exit code.
#pragma once

#include <cmath>
#include <cstdio>
#include <type_traits>

namespace check {

inline int& passed() { static int n = 0; return n; }
inline int& failed() { static int n = 0; return n; }

inline bool report(bool ok, const char* what, const char* file, int line) {
  if (ok) {
    ++passed();
  } else {
    ++failed();
    std::printf("FAILED %s:%d: %s\n", file, line, what);
  }
  return ok;
}

inline bool near(double a, double b, double tol) { return std::fabs(a - b) <= tol; }

// int_a^b g by composite 5-point Gauss-Legendre (exact to degree 9 on each panel): an independent
// integrator for checking polynomial trajectories. g may return a double or any value that a
// double scales and += adds (test_chebyshev: a table of integrands from one evaluation per node).
template <typename G>
auto integrate(G g, double a, double b, int panels = 200) {
  const double x[5] = {0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                       0.9061798459386640};
  const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                       0.2369268850561891, 0.2369268850561891};
  const double h = (b - a) / panels;
  std::decay_t<decltype(g(a))> s = w[0] * g(a + 0.5 * h);  // the first panel's centre
  for (int p = 0; p < panels; ++p) {
    const double c = a + (p + 0.5) * h;
    for (int i = p == 0; i < 5; ++i) s += w[i] * g(c + 0.5 * h * x[i]);
  }
  return (0.5 * h) * s;  // = s * 0.5 * h exactly (0.5 h is exact)
}

inline int summary(const char* name) {
  std::printf("%s: %d passed, %d failed\n", name, passed(), failed());
  return failed() == 0 ? 0 : 1;
}

}  // namespace check

#define CHECK(cond) ::check::report((cond), #cond, __FILE__, __LINE__)
#define CHECK_NEAR(a, b, tol)                                                                    \
  do {                                                                                           \
    const double check_a_ = (a), check_b_ = (b);                                                 \
    if (!::check::report(::check::near(check_a_, check_b_, (tol)), #a " ~ " #b, __FILE__,       \
                         __LINE__))                                                              \
      std::printf("    %.17g vs %.17g (tol %g)\n", check_a_, check_b_, double(tol));             \
  } while (0)
