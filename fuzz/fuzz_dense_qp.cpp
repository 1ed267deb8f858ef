// libFuzzer target: the dense active-set QP solver (DenseQp over ActiveSetSolver). From the bytes:
// a problem of up to 8 variables and 16 rows with data of every magnitude (H = B B' + delta I, or
// raw and possibly indefinite, asymmetric or non-finite), then a few solves with moving f and
// bounds (warm starts), some of them invalid. Properties:
//  * kOptimal satisfies the KKT conditions in long double: primal feasibility and complementarity
//    to 1e-9 of each row's bound plus the rounding of its value, stationarity relative to the size
//    of its terms (and to the conditioning of H and of the working set's rows, which bounds the
//    multipliers' accuracy), multipliers of the right sign;
//  * kInfeasible is confirmed by an independent Phase-1 LP (no point within 1e-7 of every row);
//  * an invalid setup or solve returns kInvalidData and changes nothing: a twin solver that never
//    saw it gives bitwise the same results afterwards;
//  * at most max_iterations active-set changes (the cap holds).
#include <mpc3/dense_qp.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <initializer_list>

#include "fuzz_support.hpp"

namespace {

constexpr int kV = 8, kR = 16;
using Qp = mpc3::DenseQp<kV, kR, double>;
const double inf = std::numeric_limits<double>::infinity();

struct Problem {
  int n = 0, m = 0;
  double H[kV * kV], A[kR * kV], f[kV], lo[kR], hi[kR];
};

void make_h(fuzz::Input& in, Problem& p) {
  if (in.chance(20)) {  // raw: anything, the setup must judge it
    for (int i = 0; i < p.n * p.n; ++i) p.H[i] = in.chance(8) ? in.real(-300, 300, true) : in.moderate(3);
    return;
  }
  double B[kV * kV];
  const double scale = in.chance(32) ? in.real(-100, 100) : 1.0;
  for (int i = 0; i < p.n * p.n; ++i) B[i] = in.moderate(2);
  const double delta = in.chance(32) ? in.real(-12, 0) : 0.1;
  for (int i = 0; i < p.n; ++i)
    for (int j = 0; j < p.n; ++j) {
      double s = i == j ? delta : 0;
      for (int k = 0; k < p.n; ++k) s += B[i * p.n + k] * B[j * p.n + k];
      p.H[i * p.n + j] = scale * s;
    }
}

void make_rows(fuzz::Input& in, Problem& p) {
  for (int i = 0; i < p.m; ++i) {
    const int copy = in.chance(24) && i > 0 ? in.range(0, i - 1) : -1;  // a repeated or scaled row
    const double c = copy >= 0 ? in.moderate(3) : 0;
    for (int j = 0; j < p.n; ++j)
      p.A[i * p.n + j] = copy >= 0 ? c * p.A[copy * p.n + j] : (in.chance(40) ? 0.0 : in.moderate(2));
  }
}

void make_bounds(fuzz::Input& in, Problem& p) {
  const double mag = in.chance(48) ? in.real(-12, 300) : 2.0;
  for (int j = 0; j < p.n; ++j) p.f[j] = in.chance(8) ? in.real(-300, 300) : mag * (2 * in.unit() - 1);
  for (int i = 0; i < p.m; ++i) {
    double a = in.moderate(2), b = in.moderate(2);
    if (a > b) std::swap(a, b);
    const int kind = in.range(0, 9);
    p.lo[i] = kind == 0 ? -inf : a;
    p.hi[i] = kind == 1 ? inf : b;
    if (kind == 2) p.hi[i] = p.lo[i];  // an equality
    if (kind == 3) p.lo[i] = p.hi[i] = 0;
    if (kind == 4) p.lo[i] = -inf, p.hi[i] = in.real(-12, 12) * (in.chance(128) ? -1 : 1);
  }
}

// One of: NaN in f or a bound, lo > hi, lo = +inf, hi = -inf.
void spoil_solve(fuzz::Input& in, Problem& p, double* f, double* lo, double* hi) {
  for (int j = 0; j < p.n; ++j) f[j] = p.f[j];
  for (int i = 0; i < p.m; ++i) lo[i] = p.lo[i], hi[i] = p.hi[i];
  const int kind = in.range(0, p.m > 0 ? 4 : 0);
  if (kind == 0) f[in.range(0, p.n - 1)] = in.chance(128) ? std::nan("") : inf;
  if (kind > 0) {
    const int i = in.range(0, p.m - 1);
    if (kind == 1) lo[i] = std::nan("");
    if (kind == 2) lo[i] = hi[i] + 1 + std::fabs(hi[i]);
    if (kind == 3) lo[i] = inf;
    if (kind == 4) hi[i] = -inf;
    if (kind == 2 && !std::isfinite(lo[i])) lo[i] = std::nan("");  // hi = inf: any NaN will do
  }
}

// H = L L' in long double (false if not positive definite).
bool cholesky(const Problem& p, long double* l) {
  for (int i = 0; i < p.n * p.n; ++i) l[i] = p.H[i];
  for (int j = 0; j < p.n; ++j) {
    long double d = l[j * p.n + j];
    for (int k = 0; k < j; ++k) d -= l[j * p.n + k] * l[j * p.n + k];
    if (!(d > 0)) return false;
    d = std::sqrt(d);
    l[j * p.n + j] = d;
    for (int i = j + 1; i < p.n; ++i) {
      long double s = l[i * p.n + j];
      for (int k = 0; k < j; ++k) s -= l[i * p.n + k] * l[j * p.n + k];
      l[i * p.n + j] = s / d;
    }
    for (int k = j + 1; k < p.n; ++k) l[j * p.n + k] = 0;
  }
  return true;
}

void check_kkt(const Problem& p, const double* x, const double* lam) {
  using L = long double;
  // The solver certifies row i as m_i . w in the transformed variable w = L'x (m_i = L^-1 a_i),
  // to 1e-9 of the bound plus the rounding of sum_j |m_ij w_j|; x = L^-T w adds the rounding of
  // that solve, about eps cond(L) |x|. Both are allowed (with room), nothing else.
  L l[kV * kV], w[kV];
  L spread = 1, dmin = 1;
  if (cholesky(p, l)) {
    L dmax = 0;
    dmin = std::numeric_limits<L>::infinity();
    for (int j = 0; j < p.n; ++j) dmax = std::fmax(dmax, l[j * p.n + j]), dmin = std::fmin(dmin, l[j * p.n + j]);
    spread = dmax / dmin;
  } else {
    spread = 1e16L;
  }
  for (int j = 0; j < p.n; ++j) {  // w = L' x
    w[j] = 0;
    for (int k = j; k < p.n; ++k) w[j] += l[k * p.n + j] * x[k];
  }
  const L eps = std::numeric_limits<double>::epsilon();
  // DenseQp scales data beyond kLarge down by 2^e: the absolute rounding of its subnormal
  // arithmetic (a few denorm_min) grows by 2^e
  double big = 0;
  for (int j = 0; j < p.n; ++j) big = std::fmax(big, std::fabs(p.f[j]));
  for (int i = 0; i < p.m; ++i)
    for (double b : {p.lo[i], p.hi[i]})
      if (std::isfinite(b)) big = std::fmax(big, std::fabs(b));
  const L tiny = 64 * (p.n + 2) * std::ldexp((L)std::numeric_limits<double>::denorm_min(), mpc3::power_of_two_exponent(big));
  L fmax = 0, hx = 0;
  for (int j = 0; j < p.n; ++j) fmax = std::fmax(fmax, std::fabs((L)p.f[j]));
  // rows m_i of W with a multiplier, for the Gram condition (fixed capacity: no heap per input)
  Eigen::Matrix<L, Eigen::Dynamic, Eigen::Dynamic, 0, kR, kV> active(p.m, p.n);
  int num_active = 0;
  for (int i = 0; i < p.m; ++i) {
    L ax = 0, mag = 0, mt = 0, m[kV];
    for (int j = 0; j < p.n; ++j) ax += (L)p.A[i * p.n + j] * x[j], mag += std::fabs((L)p.A[i * p.n + j] * x[j]);
    for (int j = 0; j < p.n; ++j) {  // m = L^-1 a_i
      m[j] = p.A[i * p.n + j];
      for (int k = 0; k < j; ++k) m[j] -= l[j * p.n + k] * m[k];
      m[j] /= l[j * p.n + j];
      mt += std::fabs(m[j] * w[j]);
    }
    if (lam[i] != 0) {
      for (int j = 0; j < p.n; ++j) active(num_active, j) = m[j];
      ++num_active;
    }
    const L scale = std::fmax(std::isfinite(p.lo[i]) ? std::fabs(p.lo[i]) : 0.0, std::isfinite(p.hi[i]) ? std::fabs(p.hi[i]) : 0.0);
    L arow = 0;
    for (int j = 0; j < p.n; ++j) arow += std::fabs((L)p.A[i * p.n + j]);
    const L tol = 2e-9L * scale + 64 * eps * (p.n + 2) * (mt + spread * mag) +
                  arow * tiny * (1 + 1 / dmin);  // x, w = L'x underflow
    FUZZ_CHECK(ax <= p.hi[i] + tol && ax >= p.lo[i] - tol, "row %d: %.17Lg not in [%.17g, %.17g]", i, ax, p.lo[i], p.hi[i]);
    FUZZ_CHECK(!(lam[i] > 0) || std::isfinite(p.hi[i]), "row %d: multiplier %g > 0 at hi = inf", i, lam[i]);
    FUZZ_CHECK(!(lam[i] < 0) || std::isfinite(p.lo[i]), "row %d: multiplier %g < 0 at lo = -inf", i, lam[i]);
    // Complementarity: an active row is at its bound in w; x = L^-T w then moves each x_j by up
    // to about eps cond(L) max|x| (the solve mixes the components), which a large a_ij turns into
    // a gap: 2.8e-5 for a_i0 = 2.9e8, x_0 = 1e-9 next to x_1 = 0.12, cond(L) = 4e4. (Feasibility
    // is checked above without it: DenseQp checks the rows as given after the back transformation.)
    L xmax = 0;
    for (int j = 0; j < p.n; ++j) xmax = std::fmax(xmax, std::fabs((L)x[j]));
    const L gap = tol + 64 * eps * (p.n + 2) * spread * arow * xmax + 1e-7L * (p.hi[i] - p.lo[i]);
    if (lam[i] > 0 && p.lo[i] != p.hi[i]) FUZZ_CHECK(ax >= p.hi[i] - gap, "row %d: lambda > 0 off the upper bound", i);
    if (lam[i] < 0 && p.lo[i] != p.hi[i]) FUZZ_CHECK(ax <= p.lo[i] + gap, "row %d: lambda < 0 off the lower bound", i);
  }
  // stationarity, column by column and normwise (the multipliers of nearly parallel active rows
  // are only as accurate as their conditioning allows, and their error spreads across columns)
  L g[kV], mag[kV], under[kV];
  for (int j = 0; j < p.n; ++j) {
    L hrow = 0, acol = 0;
    g[j] = p.f[j], mag[j] = std::fabs((L)p.f[j]);
    for (int k = 0; k < p.n; ++k) {
      // the H that DenseQp solves with: its lower triangle (setup accepts an asymmetry up to
      // 1e3 eps max|H|, which at x = 7e229 is 2e224 of stationarity on its own)
      const L h = p.H[std::max(j, k) * p.n + std::min(j, k)];
      g[j] += h * x[k], mag[j] += std::fabs(h * x[k]);
      hrow += std::fabs(h);
    }
    for (int i = 0; i < p.m; ++i) {
      g[j] += (L)p.A[i * p.n + j] * lam[i], mag[j] += std::fabs((L)p.A[i * p.n + j] * lam[i]);
      acol += std::fabs((L)p.A[i * p.n + j]);
    }
    // x and the multipliers themselves are subnormal (absolute error) below that: a multiplier of
    // 9.5e-321 (f of 1e-300, a row of norm 5e19) is 2.6e-4 off by its representation alone
    under[j] = (hrow * (1 + 1 / dmin) + acol) * tiny;
    hx = std::fmax(hx, mag[j]);
  }
  // Normwise the attainable accuracy is eps cond(H) of the largest term (cond(H) ~ spread^2): H
  // of cond 5e9 with f = 1e189 left 1.1e-6 of a column's terms, and a fixed 1e-12 failed that.
  // The multipliers solve the Gram system of W's unit rows in w, so they are accurate to eps
  // times its condition: rows 0.07 and 42,356 through an H of 1.6e14 made that 1e-3, and a
  // multiplier 4.6e-3 off (of f = 1e89) was all the solver could give (fuzz/README.md).
  // Computed only for a column that the bound without it does not cover (rare: an eigenvalue
  // solve for every optimum had tripled the run time).
  const auto gram_cond = [&]() -> L {
    if (num_active == 0) return 1;
    auto rows = active.topRows(num_active);
    rows.rowwise().normalize();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<L, Eigen::Dynamic, Eigen::Dynamic>> es(
        rows * rows.transpose(), Eigen::EigenvaluesOnly);
    const L lo_ev = es.eigenvalues().minCoeff(), hi_ev = es.eigenvalues().maxCoeff();
    return lo_ev > 0 ? hi_ev / lo_ev : 1 / eps;
  };
  L normwise = std::fmax(1e-12L, eps * spread * spread) * hx;
  bool widened = false;
  for (int j = 0; j < p.n; ++j) {
    if (!widened && !(std::fabs(g[j]) <= 1e-7L * (mag[j] + fmax) + normwise + under[j])) {
      normwise = std::fmax(normwise, 64 * eps * gram_cond() * hx);
      widened = true;
    }
    FUZZ_CHECK(std::fabs(g[j]) <= 1e-7L * (mag[j] + fmax) + normwise + under[j], "stationarity %d: %.3Lg of %.3Lg", j, g[j], mag[j]);
  }
}

// Reported infeasible: no point holds every row with a margin within the reach that the solver's
// Farkas test proves (active_set.hpp): in w = L'x, the metric of the cost, rows lo <= m_i w <= hi
// with m_i = L^-1 a_i, out to 1e5 (the solver's 1e6, less its rounding) times the problem's size
// there, |v|_1 + max |b_i| / |m_i| with v = L^-1 f the unconstrained minimiser. Farther out a
// point would cost 1e10 times the problem's scale. (If H is not positive definite in long double,
// the box is |x| <= 1e6 times the bounds over their row norms, in x.)
void check_infeasible(const Problem& p) {
  using L = long double;
  L l[kV * kV], m[kR * kV], scale = 0;  // scale: the largest bound over its row norm
  const bool in_w = cholesky(p, l);
  for (int i = 0; i < p.m; ++i) {
    L nrm = 0;
    for (int j = 0; j < p.n; ++j) {  // m_i = L^-1 a_i (or a_i itself)
      L e = p.A[i * p.n + j];
      if (in_w) {
        for (int k = 0; k < j; ++k) e -= l[j * p.n + k] * m[i * p.n + k];
        e /= l[j * p.n + j];
      }
      m[i * p.n + j] = e;
      nrm += e * e;
    }
    nrm = std::sqrt(nrm);
    for (double b : {p.lo[i], p.hi[i]})
      if (std::isfinite(b) && nrm > 0) scale = std::fmax(scale, std::fabs((L)b) / nrm);
  }
  L size = scale;
  if (in_w) {
    L v[kV], v_norm = 0;
    for (int j = 0; j < p.n; ++j) {  // v = L^-1 f
      v[j] = p.f[j];
      for (int k = 0; k < j; ++k) v[j] -= l[j * p.n + k] * v[k];
      v[j] /= l[j * p.n + j];
      v_norm += std::fabs(v[j]);
    }
    size += v_norm;
  }
  const L t = fuzz::least_violation<kV, kR, L>(p.n, p.m, m, p.lo, p.hi, (in_w ? 1e5L : 1e6L) * std::fmax(size, L(1e-300)));
  FUZZ_CHECK(!(t < -1e-7L * scale), "reported infeasible, but every row holds with margin %.3Lg", -t);
}

Qp qp, twin;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  static Problem p;
  p.n = in.range(1, kV);
  p.m = in.range(0, kR);
  make_h(in, p);
  make_rows(in, p);
  const mpc3::Status setup = qp.setup(p.n, p.m, p.H, p.A);
  if (setup != mpc3::Status::kOptimal) {
    FUZZ_CHECK(setup == mpc3::Status::kInvalidData, "setup: status %d", int(setup));
    return 0;
  }
  twin.setup(p.n, p.m, p.H, p.A);
  const int cap = in.chance(32) ? in.range(1, 20) : 1000;
  qp.set_max_iterations(cap);
  twin.set_max_iterations(cap);
  double x[kV], lam[kR], xt[kV], lt[kR], f[kV], lo[kR], hi[kR];
  for (int s = 0; s < 4 && !in.empty(); ++s) {
    make_bounds(in, p);
    if (in.chance(40)) {  // an invalid solve changes nothing (the twin does not see it)
      spoil_solve(in, p, f, lo, hi);
      FUZZ_CHECK(qp.solve(f, lo, hi, x, lam) == mpc3::Status::kInvalidData, "invalid solve accepted");
    }
    if (in.chance(16)) {  // an invalid setup changes nothing either
      double bad[kV * kV];
      for (int i = 0; i < p.n * p.n; ++i) bad[i] = p.H[i];
      bad[in.range(0, p.n * p.n - 1)] = std::nan("");
      FUZZ_CHECK(qp.setup(p.n, p.m, bad, p.A) == mpc3::Status::kInvalidData, "invalid setup accepted");
    }
    const mpc3::Status st = qp.solve(p.f, p.lo, p.hi, x, lam);
    const mpc3::Status tw = twin.solve(p.f, p.lo, p.hi, xt, lt);
    FUZZ_CHECK(st == tw, "status %d, twin %d", int(st), int(tw));
    FUZZ_CHECK(qp.iterations() <= cap, "%d iterations over the cap %d", qp.iterations(), cap);
    if (st == mpc3::Status::kOptimal) {
      FUZZ_CHECK(std::memcmp(x, xt, sizeof(double) * p.n) == 0, "twin's x differs");
      check_kkt(p, x, lam);
    } else if (st == mpc3::Status::kInfeasible) {
      check_infeasible(p);
    } else {
      FUZZ_CHECK(st == mpc3::Status::kIterationLimit || st == mpc3::Status::kStalled ||
                     st == mpc3::Status::kNumericalFailure,
                 "status %d", int(st));
    }
  }
  return 0;
}
