// Shared by the libFuzzer targets (fuzz/README in docs/robustness.md): a reader that turns the
// fuzzer's bytes into sizes and numbers of every magnitude (with zeros, infinities and NaNs), the
// property check that aborts with a message, and an independent Phase-1 LP in long double that
// confirms (or refutes) a reported infeasibility.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace fuzz {

// A property failed: print and abort (libFuzzer keeps the input as a crash artefact).
#define FUZZ_CHECK(cond, ...)                                                \
  do {                                                                       \
    if (!(cond)) {                                                           \
      std::fprintf(stderr, "property failed: %s (%s:%d)\n  ", #cond, __FILE__, __LINE__); \
      std::fprintf(stderr, __VA_ARGS__);                                     \
      std::fprintf(stderr, "\n");                                            \
      std::abort();                                                          \
    }                                                                        \
  } while (0)

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  bool empty() const { return n_ == 0; }
  std::uint8_t byte() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = v << 8 | byte();
    return v;
  }
  int range(int lo, int hi) { return lo + int(u32() % std::uint32_t(hi - lo + 1)); }  // [lo, hi]
  bool chance(int in256) { return byte() < in256; }
  double unit() { return double(u32()) / 4294967296.0; }  // [0, 1)
  // A number of any size: sign, a mantissa in [1, 10) and a decimal exponent in
  // [min_exp, max_exp]; or (rarely) 0, +-inf, NaN when specials is set.
  double real(int min_exp, int max_exp, bool specials = false) {
    const std::uint8_t kind = byte();
    if (specials) {
      if (kind == 0) return std::numeric_limits<double>::quiet_NaN();
      if (kind == 1) return std::numeric_limits<double>::infinity();
      if (kind == 2) return -std::numeric_limits<double>::infinity();
    }
    if (kind == 3) return 0;
    const double m = 1 + 9 * unit();
    const int e = range(min_exp, max_exp);
    const double v = m * std::pow(10.0, e);
    return (kind & 0x80) ? -v : v;
  }
  // Mostly moderate numbers in [-a, a], now and then any size.
  double moderate(double a) {
    if (chance(16)) return real(-12, 12);
    return a * (2 * unit() - 1);
  }
  // Copies raw bytes (for the C API target's arrays); zero-filled past the end.
  void raw(void* out, std::size_t bytes) {
    auto* o = static_cast<std::uint8_t*>(out);
    for (std::size_t i = 0; i < bytes; ++i) o[i] = byte();
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

// The least t with g_i . x - t <= h_i for every row i (rows of G: n entries, scaled by the
// caller to unit norm, so t is a distance) and t >= -1: positive iff the rows have no common
// point. A primal active-set (simplex) method in long double with Bland's rule, from the
// feasible start x = 0, t = max(-1, max_i -h_i); the working rows are orthogonalised from scratch
// at each step (sizes here are small). Independent of mpc3's solvers. What it returns is the
// worst violation recomputed at the x it ends with, max(-1, max_i g_i . x - h_i): an upper bound
// on the optimum whatever rounding did on the way, so a negative value is a verified point that
// holds every row with that margin.
template <int MaxN, int MaxRows>
long double phase1(int n, int m, const long double* G, const long double* h) {
  using L = long double;
  const int d = n + 1;           // x, then t
  const int rows = m + 1;        // the rows, then -t <= 1
  static_assert(MaxN + 1 <= 64 && MaxRows + 1 <= 512, "sizes of the harness");
  auto row = [&](int i, int j) -> L {  // coefficient j of row i in (x, t)
    if (i == m) return j == n ? L(-1) : L(0);
    return j == n ? L(-1) : G[i * n + j];
  };
  auto rhs = [&](int i) -> L { return i == m ? L(1) : h[i]; };
  L z[MaxN + 1] = {};
  L t0 = -1;
  int start = m;
  for (int i = 0; i < m; ++i)
    if (-h[i] > t0) t0 = -h[i], start = i;
  z[n] = t0;
  int w[MaxN + 1], k = 0;
  w[k++] = start;
  bool in_w[MaxRows + 1] = {};
  in_w[start] = true;
  const L eps = 64 * std::numeric_limits<L>::epsilon();
  auto worst_at = [&]() {
    L t = -1;
    for (int i = 0; i < m; ++i) {
      L v = -h[i];
      for (int j = 0; j < n; ++j) v += G[i * n + j] * z[j];
      if (v > t) t = v;
    }
    return t;
  };
  for (int iter = 0; iter < 20000; ++iter) {
    // Orthonormal basis q of the working rows (modified Gram-Schmidt, twice), R in r.
    L q[MaxN + 1][MaxN + 1], r[MaxN + 1][MaxN + 1] = {};
    for (int a = 0; a < k; ++a) {
      for (int j = 0; j < d; ++j) q[a][j] = row(w[a], j);
      for (int pass = 0; pass < 2; ++pass)
        for (int b = 0; b < a; ++b) {
          L s = 0;
          for (int j = 0; j < d; ++j) s += q[b][j] * q[a][j];
          r[b][a] += s;
          for (int j = 0; j < d; ++j) q[a][j] -= s * q[b][j];
        }
      L nrm = 0;
      for (int j = 0; j < d; ++j) nrm += q[a][j] * q[a][j];
      nrm = std::sqrt(nrm);
      r[a][a] = nrm;
      for (int j = 0; j < d; ++j) q[a][j] /= nrm;
    }
    // p = -(I - Q'Q) c with c = e_t
    L p[MaxN + 1];
    for (int j = 0; j < d; ++j) p[j] = j == n ? L(-1) : L(0);
    for (int pass = 0; pass < 2; ++pass)
      for (int a = 0; a < k; ++a) {
        L s = 0;
        for (int j = 0; j < d; ++j) s += q[a][j] * p[j];
        for (int j = 0; j < d; ++j) p[j] -= s * q[a][j];
      }
    L pn = 0;
    for (int j = 0; j < d; ++j) pn += p[j] * p[j];
    if (std::sqrt(pn) > 1e-12L) {  // else stationary (a tiny direction is rounding)
      int block = -1;
      L step = std::numeric_limits<L>::infinity();
      for (int i = 0; i < rows; ++i) {
        if (in_w[i]) continue;
        L gp = 0, gz = 0;
        for (int j = 0; j < d; ++j) gp += row(i, j) * p[j], gz += row(i, j) * z[j];
        if (!(gp > eps * std::sqrt(pn))) continue;
        L s = (rhs(i) - gz) / gp;
        if (s < 0) s = 0;
        if (s < step) step = s, block = i;  // lowest index among ties: Bland
      }
      if (block < 0) return worst_at();  // no blocking row within rounding: stop here
      for (int j = 0; j < d; ++j) z[j] += step * p[j];
      w[k++] = block;
      in_w[block] = true;
      continue;
    }
    // Stationary: c + sum mu_a g_a = 0, i.e. R mu = -Q c; drop the lowest-index negative one.
    L qc[MaxN + 1], mu[MaxN + 1];
    for (int a = 0; a < k; ++a) qc[a] = q[a][n];
    for (int a = k - 1; a >= 0; --a) {
      L s = -qc[a];
      for (int b = a + 1; b < k; ++b) s -= r[a][b] * mu[b];
      mu[a] = s / r[a][a];
    }
    int drop = -1;
    for (int a = 0; a < k; ++a)
      if (mu[a] < -eps && (drop < 0 || w[a] < w[drop])) drop = a;
    if (drop < 0) return worst_at();
    in_w[w[drop]] = false;
    for (int a = drop; a + 1 < k; ++a) w[a] = w[a + 1];
    --k;
  }
  return worst_at();
}

// Phase-1 of lo <= A x <= hi (rows of A: n entries, row-major, +-inf bounds allowed) within the
// box |x_j| <= radius (infinite: none): the least worst violation in distance (rows scaled to
// unit norm), floored at -1. Zero rows are checked directly (a violated one gives +inf).
template <int MaxN, int MaxRows, typename T = double>
long double least_violation(int n, int m, const T* A, const double* lo, const double* hi,
                            long double radius = std::numeric_limits<long double>::infinity()) {
  static long double G[(2 * MaxRows + 2 * MaxN) * MaxN], h[2 * MaxRows + 2 * MaxN];
  int k = 0;
  if (radius < std::numeric_limits<long double>::infinity())
    for (int j = 0; j < n; ++j)
      for (int s = -1; s <= 1; s += 2) {
        for (int c = 0; c < n; ++c) G[k * n + c] = c == j ? s : 0;
        h[k++] = radius;
      }
  for (int i = 0; i < m; ++i) {
    long double nrm = 0;
    for (int j = 0; j < n; ++j) nrm += (long double)A[i * n + j] * A[i * n + j];
    nrm = std::sqrt(nrm);
    if (!(nrm > 0)) {
      if (lo[i] > 0 || hi[i] < 0) return std::numeric_limits<long double>::infinity();
      continue;
    }
    if (std::isfinite(hi[i])) {
      for (int j = 0; j < n; ++j) G[k * n + j] = A[i * n + j] / nrm;
      h[k++] = hi[i] / nrm;
    }
    if (std::isfinite(lo[i])) {
      for (int j = 0; j < n; ++j) G[k * n + j] = -A[i * n + j] / nrm;
      h[k++] = -lo[i] / nrm;
    }
  }
  return phase1<MaxN, 2 * MaxRows + 2 * MaxN>(n, k, G, h);
}

}  // namespace fuzz
