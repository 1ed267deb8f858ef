// The dense active-set solver against the KKT conditions, which certify the optimum of a strictly
// convex QP independently of how it was found; infeasibility, warm start, the iteration cap,
// the cold reset after a failure, and invalid data. Then the solver's screening of BlockRows'
// blocks and the gap it relies on.
#include <mpc3/block_qp.hpp>
#include <mpc3/dense_qp.hpp>

#include <cmath>
#include <cstring>
#include <limits>

#include "check.hpp"
#include "random.hpp"

namespace {

constexpr int kV = 24, kR = 60;
using Qp = mpc3::DenseQp<kV, kR, double>;
const double inf = std::numeric_limits<double>::infinity();

struct Problem {
  int n = 0, m = 0;
  double H[kV * kV], A[kR * kV], f[kV], lo[kR], hi[kR];
};

void random_problem(check::Random& rng, Problem& p, bool degenerate) {
  p.n = rng.integer(1, kV);
  p.m = rng.integer(0, kR);
  double B[kV * kV];
  for (int i = 0; i < p.n * p.n; ++i) B[i] = rng.normal();
  for (int i = 0; i < p.n; ++i)
    for (int j = 0; j < p.n; ++j) {
      double s = i == j ? 0.1 : 0;
      for (int k = 0; k < p.n; ++k) s += B[i * p.n + k] * B[j * p.n + k];
      p.H[i * p.n + j] = s;
    }
  for (int j = 0; j < p.n; ++j) p.f[j] = rng.normal() * 3;
  for (int i = 0; i < p.m; ++i) {
    for (int j = 0; j < p.n; ++j) p.A[i * p.n + j] = rng.normal();
    p.lo[i] = -rng.uniform() * 2;
    p.hi[i] = rng.uniform() * 2;
    const double k = rng.uniform();
    if (k < 0.25) p.lo[i] = -inf;
    else if (k < 0.45) p.hi[i] = inf;
    else if (k < 0.5) p.lo[i] = p.hi[i] = rng.uniform(-0.5, 0.5);
  }
  if (degenerate && p.m >= 4) {  // repeated and scaled rows, rows through the same vertex
    for (int j = 0; j < p.n; ++j) {
      p.A[1 * p.n + j] = p.A[j];
      p.A[2 * p.n + j] = -2 * p.A[j];
    }
    p.lo[1] = p.lo[0], p.hi[1] = p.hi[0];
    p.lo[2] = -2 * p.hi[0], p.hi[2] = -2 * p.lo[0];
  }
}

// Max over stationarity, primal feasibility and complementarity, relative to the data's scale.
double kkt_residual(const Problem& p, const double* x, const double* lam) {
  double r = 0, scale = 1;
  for (int i = 0; i < p.n; ++i) {
    double g = p.f[i];
    for (int j = 0; j < p.n; ++j) g += p.H[i * p.n + j] * x[j];
    for (int k = 0; k < p.m; ++k) g += p.A[k * p.n + i] * lam[k];
    r = std::fmax(r, std::fabs(g));
    scale = std::fmax(scale, std::fabs(p.f[i]));
  }
  r /= scale;
  for (int k = 0; k < p.m; ++k) {
    double ax = 0;
    for (int j = 0; j < p.n; ++j) ax += p.A[k * p.n + j] * x[j];
    r = std::fmax(r, ax - p.hi[k]);
    r = std::fmax(r, p.lo[k] - ax);
    if (lam[k] > 0) r = std::fmax(r, std::fabs(ax - p.hi[k]) * std::fmin(1.0, lam[k] * 1e6));
    if (lam[k] < 0) r = std::fmax(r, std::fabs(ax - p.lo[k]) * std::fmin(1.0, -lam[k] * 1e6));
  }
  return r;
}

Qp qp, qp2;  // static: too large for some stacks
Problem prob;

void random_qps() {
  check::Random rng(1);
  int optimal = 0, infeasible = 0;
  double worst = 0;
  for (int t = 0; t < 3000; ++t) {
    random_problem(rng, prob, t % 3 == 0);
    CHECK(qp.setup(prob.n, prob.m, prob.H, prob.A) == mpc3::Status::kOptimal);
    double x[kV], lam[kR];
    const mpc3::Status s = qp.solve(prob.f, prob.lo, prob.hi, x, lam);
    if (s == mpc3::Status::kOptimal) {
      ++optimal;
      const double r = kkt_residual(prob, x, lam);
      worst = std::fmax(worst, r);
      if (!CHECK(r < 1e-8)) std::printf("    problem %d: KKT residual %g\n", t, r);
    } else {
      // Only infeasibility is an acceptable failure here; it is confirmed below by construction
      // tests. Random box-like rows are usually feasible.
      if (!CHECK(s == mpc3::Status::kInfeasible)) std::printf("    problem %d: status %d after %d iterations\n", t, int(s), qp.iterations());
      ++infeasible;
    }
  }
  std::printf("random QPs: %d optimal (worst KKT residual %.2e), %d infeasible\n", optimal, worst,
              infeasible);
}

void infeasible_is_never_optimal() {
  check::Random rng(2);
  for (int t = 0; t < 500; ++t) {
    random_problem(rng, prob, false);
    if (prob.m < 2) continue;
    // Rows 0 and 1 the same vector with disjoint ranges: infeasible whatever the rest.
    for (int j = 0; j < prob.n; ++j) prob.A[prob.n + j] = prob.A[j];
    prob.lo[0] = 1, prob.hi[0] = 2, prob.lo[1] = -2, prob.hi[1] = -1;
    CHECK(qp.setup(prob.n, prob.m, prob.H, prob.A) == mpc3::Status::kOptimal);
    double x[kV];
    CHECK(qp.solve(prob.f, prob.lo, prob.hi, x) == mpc3::Status::kInfeasible);
  }
}

void warm_start_gives_cold_solution() {
  check::Random rng(3);
  for (int t = 0; t < 200; ++t) {
    random_problem(rng, prob, t % 2 == 0);
    CHECK(qp.setup(prob.n, prob.m, prob.H, prob.A) == mpc3::Status::kOptimal);
    CHECK(qp2.setup(prob.n, prob.m, prob.H, prob.A) == mpc3::Status::kOptimal);
    for (int k = 0; k < 10; ++k) {
      for (int j = 0; j < prob.n; ++j) prob.f[j] += 0.3 * rng.normal();
      double xw[kV], xc[kV];
      const mpc3::Status sw = qp.solve(prob.f, prob.lo, prob.hi, xw);
      qp2.reset();
      const mpc3::Status sc = qp2.solve(prob.f, prob.lo, prob.hi, xc);
      CHECK(sw == sc);
      if (sw != mpc3::Status::kOptimal) continue;
      double d = 0;
      for (int j = 0; j < prob.n; ++j) d = std::fmax(d, std::fabs(xw[j] - xc[j]));
      CHECK(d < 1e-8);
    }
  }
}

void iteration_cap_and_cold_reset() {
  // min |x - c|^2 with c far outside the box |x_i| <= 1: every bound becomes active.
  Problem& p = prob;
  p.n = 10, p.m = 10;
  for (int i = 0; i < 100; ++i) p.H[i] = (i % 11 == 0) ? 2 : 0;
  for (int i = 0; i < 100; ++i) p.A[i] = (i % 11 == 0) ? 1 : 0;
  for (int i = 0; i < 10; ++i) p.f[i] = -20, p.lo[i] = -1, p.hi[i] = 1;
  CHECK(qp.setup(p.n, p.m, p.H, p.A) == mpc3::Status::kOptimal);
  double x[kV];
  qp.set_max_iterations(3);
  CHECK(qp.solve(p.f, p.lo, p.hi, x) == mpc3::Status::kIterationLimit);
  CHECK(qp.iterations() == 3);
  qp.set_max_iterations(1000);
  CHECK(qp.solve(p.f, p.lo, p.hi, x) == mpc3::Status::kOptimal);
  CHECK(qp.iterations() == 10);  // cold again after the failure: one addition per bound
  for (int i = 0; i < 10; ++i) CHECK_NEAR(x[i], 1, 1e-14);
  CHECK(qp.solve(p.f, p.lo, p.hi, x) == mpc3::Status::kOptimal);
  CHECK(qp.iterations() == 0);  // warm: nothing to change
}

void invalid_data_changes_nothing() {
  Problem& p = prob;
  p.n = 2, p.m = 1;
  const double H[4] = {2, 0, 0, 2}, A[2] = {1, 1};
  CHECK(qp.setup(2, 1, H, A) == mpc3::Status::kOptimal);
  double f[2] = {-4, -4}, lo[1] = {-inf}, hi[1] = {1}, x[2];
  CHECK(qp.solve(f, lo, hi, x) == mpc3::Status::kOptimal);
  CHECK_NEAR(x[0], 0.5, 1e-14);
  double bad_f[2] = {std::nan(""), 0};
  CHECK(qp.solve(bad_f, lo, hi, x) == mpc3::Status::kInvalidData);
  double bad_lo[1] = {2};
  CHECK(qp.solve(f, bad_lo, hi, x) == mpc3::Status::kInvalidData);
  const double not_pd[4] = {1, 2, 2, 1}, asym[4] = {2, 1, 0, 2}, nan_h[4] = {2, 0, 0, std::nan("")};
  CHECK(qp.setup(2, 1, not_pd, A) == mpc3::Status::kInvalidData);
  CHECK(qp.setup(2, 1, asym, A) == mpc3::Status::kInvalidData);
  CHECK(qp.setup(2, 1, nan_h, A) == mpc3::Status::kInvalidData);
  CHECK(qp.setup(kV + 1, 1, H, A) == mpc3::Status::kInvalidData);
  // the earlier problem and its warm start are intact
  CHECK(qp.solve(f, lo, hi, x) == mpc3::Status::kOptimal);
  CHECK(qp.iterations() == 0);
  CHECK_NEAR(x[0], 0.5, 1e-14);
  CHECK_NEAR(x[1], 0.5, 1e-14);
}

// setup accepts an asymmetry within rounding (1e3 eps max|H|) and solves with the lower triangle:
// the fuzz input fuzz_dense_qp regression-asymmetric-h (H_01 - H_10 = -2.9e-6 of max|H| = 1.3e8,
// x_1 = 7e229, x_0 held at 0 by a row) was stationary only for that H. The same shape here at a
// moderate scale: the row's multiplier absorbs H_01 x_1, which the asymmetry moves by 1e-6.
void asymmetric_h_uses_the_lower_triangle() {
  const double H[4] = {1.3e8, 3 - 2.9e-6, 3, 3}, lower[4] = {1.3e8, 3, 3, 3};
  const double A[2] = {8.7e6, 0}, f[2] = {-4, -2.1}, lo[1] = {-inf}, hi[1] = {1e-6};
  double x[2], xl[2], lam[1], laml[1];
  static Qp sym;
  CHECK(qp.setup(2, 1, H, A) == mpc3::Status::kOptimal);
  CHECK(sym.setup(2, 1, lower, A) == mpc3::Status::kOptimal);
  CHECK(qp.solve(f, lo, hi, x, lam) == mpc3::Status::kOptimal);
  CHECK(sym.solve(f, lo, hi, xl, laml) == mpc3::Status::kOptimal);
  CHECK(std::memcmp(x, xl, sizeof x) == 0 && lam[0] == laml[0] && lam[0] > 0);
  // column 0 is stationary with H_10 (the upper triangle's H_01 would leave 2e-6)
  CHECK(std::fabs(lower[0] * x[0] + lower[2] * x[1] + f[0] + A[0] * lam[0]) <= 1e-14);
}

void redundant_equalities() {
  // x0 + x1 = 1 given twice (consistent) is fine; given with different values it is infeasible.
  const double H[4] = {1, 0, 0, 1}, A[4] = {1, 1, 2, 2};
  double f[2] = {0, 0}, lo[2] = {1, 2}, hi[2] = {1, 2}, x[2];
  CHECK(qp.setup(2, 2, H, A) == mpc3::Status::kOptimal);
  CHECK(qp.solve(f, lo, hi, x) == mpc3::Status::kOptimal);
  CHECK_NEAR(x[0], 0.5, 1e-14);
  lo[1] = hi[1] = 3;
  CHECK(qp.solve(f, lo, hi, x) == mpc3::Status::kInfeasible);
}

// A provider with fewer rows than variables: the solver's residual vectors (a dependent row's,
// the Farkas combination's) need vars() entries, more than the search's products hold, so they
// get storage of their own there (ActiveSetSolver::scratch), a layout no other test compiles.
// Dependent rows, consistent and not, in 4 variables with 2 rows: the same answers, to the bit,
// as with room for 8 rows.
void few_rows_have_their_own_scratch() {
  mpc3::DenseQp<4, 2, double> small;
  mpc3::DenseQp<4, 8, double> roomy;
  const double H[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const double A[8] = {1, 1, 0, 0, 1, 1, 0, 0};  // the same row twice
  CHECK(small.setup(4, 2, H, A) == mpc3::Status::kOptimal);
  CHECK(roomy.setup(4, 2, H, A) == mpc3::Status::kOptimal);
  const double f[4] = {-5, -5, 1, 0};
  struct Case {
    double lo[2], hi[2];
    mpc3::Status expected;
  } cases[] = {
      {{1, 1}, {1, 1}, mpc3::Status::kOptimal},       // x0 + x1 = 1, twice
      {{1, 2}, {1, 2}, mpc3::Status::kInfeasible},    // = 1 and = 2
      {{-inf, 2}, {1, inf}, mpc3::Status::kInfeasible},  // <= 1 and >= 2
      {{-inf, 0.5}, {1, inf}, mpc3::Status::kOptimal},   // <= 1 and >= 0.5
  };
  for (const Case& c : cases) {
    double xs[4] = {}, xr[4] = {};
    const mpc3::Status ss = small.solve(f, c.lo, c.hi, xs), sr = roomy.solve(f, c.lo, c.hi, xr);
    CHECK(ss == c.expected && sr == c.expected);
    if (ss == mpc3::Status::kOptimal) {
      CHECK_NEAR(xs[0] + xs[1], 1.0, 1e-14);
      for (int j = 0; j < 4; ++j) CHECK(xs[j] == xr[j]);
    }
  }
}

// Found by fuzz/fuzz_dense_qp (each was kOptimal with a bound broken, or kInfeasible for a
// feasible problem, before the fix named).

// A multiplier past double's range (fuzz seed regression-multiplier-overflow): f = 1e300 against
// a row of 1e-10 at its lower bound needs lambda = -1e310. kNumericalFailure, and neither x nor
// lambda is written (they had been, in part, before the multipliers were checked).
void multiplier_overflow_writes_nothing() {
  const double H[1] = {1}, A[1] = {1e-10}, f[1] = {1e300}, lo[1] = {-1}, hi[1] = {inf};
  double x[1] = {7}, lam[1] = {7};
  CHECK(qp.setup(1, 1, H, A) == mpc3::Status::kOptimal);
  CHECK(qp.solve(f, lo, hi, x, lam) == mpc3::Status::kNumericalFailure);
  CHECK(x[0] == 7 && lam[0] == 7);
  CHECK(qp.solve(f, lo, hi, x) == mpc3::Status::kOptimal);  // without multipliers: x = -1e10
  CHECK_NEAR(x[0], -1e10, 1e-6);
}

// H = 1e-300: the transformed rows have entries of 1e154, whose squared norms overflowed to inf,
// so a violated row weighed 0 and x = 3.1e-12 broke 44593 x <= 1e-12. Rows are now stored
// normalised (norms computed without overflow).
void fuzz_overflowing_row_norms() {
  const double H[1] = {1.020325243473053e-300}, f[1] = {-1.1058823531493545};
  const double A[4] = {0, 0.32156862691044807, 0.32156862691044807, 44592.524434847292};
  const double lo[4] = {-inf, -inf, -inf, -inf}, hi[4] = {1e-12, 1e-12, 1e-12, 1e-12};
  double x[1];
  CHECK(qp.setup(1, 4, H, A) == mpc3::Status::kOptimal);
  CHECK(qp.solve(f, lo, hi, x) == mpc3::Status::kOptimal);
  CHECK(44592.524434847292 * x[0] <= 1e-12 * (1 + 1e-9));
  CHECK_NEAR(x[0], 1e-12 / 44592.524434847292, 1e-26);
}

// f = 7.6e237, H = 4.9e-258: scaled down by 2^790, the bound 1.51 of the equality -1.05e-11 x =
// 1.51 underflowed to 0 and x = 0 was "optimal". A bound that underflows is now refused.
void fuzz_underflowing_bound() {
  const double H[1] = {4.9375029043294485e-258}, f[1] = {7.5696668238373441e+237};
  const double A[1] = {-1.0525970626622438e-11}, b[1] = {1.5137254893779755};
  double x[1];
  CHECK(qp.setup(1, 1, H, A) == mpc3::Status::kOptimal);
  const mpc3::Status s = qp.solve(f, b, b, x);
  CHECK(s != mpc3::Status::kOptimal || std::fabs(A[0] * x[0] - b[0]) <= 1e-9 * b[0]);
  // A solve refused before the solver runs counts no iterations (fuzz_dense_qp saw the previous
  // solve's count, over its own cap): first one that adds the row, then the refused one.
  const double free_lo[1] = {-inf}, below[1] = {-1}, zero_f[1] = {0};
  CHECK(qp.solve(zero_f, free_lo, below, x) == mpc3::Status::kOptimal && qp.iterations() > 0);
  if (s != mpc3::Status::kOptimal) {
    CHECK(qp.solve(f, b, b, x) == s);
    CHECK(qp.iterations() == 0);
  }
}

// Rows 5e-9 rad apart with bounds 3e-5 apart: a fixed pivot tolerance (1e-12, an angle of 1e-6)
// made them parallel, hence infeasible, although points 4e3 out hold both. A row is now
// dependent only within the rounding of its distance from the others.
void fuzz_nearly_parallel_rows_are_not_infeasible() {
  const double H[4] = {0.5282660504572898, 0.42826605045728983, 0.42826605045728983, 0.5282660504572898};
  const double f[2] = {0.46274509746581316, 0.46274509746581316};
  const double A[4] = {0.4627451, 0.4627451, 0.4627451, 0.46274497};
  // the same rows as the fuzzer's, to the digits it printed: feasible with a margin of 3e-5
  const double lo[2] = {0.46270772, -inf}, hi[2] = {0.462745097, 1e-12};
  double x[2];
  CHECK(qp.setup(2, 2, H, A) == mpc3::Status::kOptimal);
  const mpc3::Status s = qp.solve(f, lo, hi, x);
  CHECK(s != mpc3::Status::kInfeasible);
  if (s == mpc3::Status::kOptimal) {
    const double r0 = A[0] * x[0] + A[1] * x[1], r1 = A[2] * x[0] + A[3] * x[1];
    CHECK(r0 >= lo[0] - 1e-9 && r0 <= hi[0] + 1e-9 && r1 <= 1e-12 + 1e-9);
  }
}

// f = 1e192 (scaled down by 2^638, the bounds become 1e-192 against a shift of about 1): a row
// violated only by the rounding of u was found dependent with no blocking member, and a
// feasible problem was "infeasible". Infeasibility now needs the Farkas combination of the
// bounds themselves to be negative.
void fuzz_false_infeasible_with_large_f() {
  const double H[4] = {4.5650928073034382, -2.0178892863831068, -2.0178892863831068, 8.099999992549419};
  const double f[2] = {0.13333320803940296, 1.070654754061252e+192};
  const double A[6] = {1.9999999990686774, 1.9999999990686774, 0.90196078363806009,
                       0.89585726801306009, 1035.136399557814, 0};
  const double lo[3] = {-2195312.4979045242, -0.98437500093132257, 1.999961375258863};
  const double hi[3] = {1.9999999990686774, 1.9999997643753886, inf};
  double x[2];
  CHECK(qp.setup(2, 3, H, A) == mpc3::Status::kOptimal);
  const mpc3::Status s = qp.solve(f, lo, hi, x);
  CHECK(s != mpc3::Status::kInfeasible);  // x = (107.8, -108.2) holds every row with margin
  // The optimum is a vertex at |x| = 1.6e8 where row 1's terms (1.45e8) cancel to its bound 2: a
  // row holds to 1e-9 of its bound plus the rounding of its own product (8 eps |terms|, 5e-7
  // there; the M7's fused multiply-adds land 7.7e-9 over the bound, inside it).
  if (s == mpc3::Status::kOptimal)
    for (int i = 0; i < 3; ++i) {
      const double r = A[2 * i] * x[0] + A[2 * i + 1] * x[1];
      const double rounding = 8 * 2.2204460492503131e-16 * (std::fabs(A[2 * i] * x[0]) + std::fabs(A[2 * i + 1] * x[1]));
      CHECK(r >= lo[i] - 1e-9 * std::fabs(lo[i]) - rounding && r <= hi[i] + 1e-9 * std::fabs(hi[i]) + rounding);
    }
}

// H nearly singular (cond 2e8) and f = 1e110: x has components of 1e117 in the near-null
// directions, and x = L^-T w mixes them into x0, which one row bounds: x0 = -6e101 against
// -1.53 x0 <= 1e-12 was kOptimal (the row held in w to the rounding of m . w). The rows are now
// also checked as given, after x is formed: kNumericalFailure, or an x that holds them.
void fuzz_row_broken_by_the_back_transformation() {
  const double H[16] = {7.9414108944832567, -5.1470548664912696, -5.1470548664902802, -6.0100341252368921,
                        -5.1470548664912696, 6.8623452740983275, 6.8623187095749492, 8.0129181099769848,
                        -5.1470548664902802, 6.8623187095749492, 6.8622921866387347, 8.0128871155616999,
                        -6.0100341252368921, 8.0129181099769848, 8.0128871155616999, 9.3564014060118694};
  const double f[4] = {0, 1.1060142924543471e-179, 1.1567396653884003e+110, 1e-300};
  const double A[4] = {-1.5294117648154497, 0, 0, 0}, lo[1] = {-inf}, hi[1] = {1e-12};
  double x[4];
  CHECK(qp.setup(4, 1, H, A) == mpc3::Status::kOptimal);
  const mpc3::Status s = qp.solve(f, lo, hi, x);
  CHECK(s != mpc3::Status::kOptimal || A[0] * x[0] <= 1e-12 * (1 + 1e-9));
}


// f = 1e199 and rows 2e-11 rad apart (three of the four nearly parallel in w): the rows hold
// together with a margin of 8e-6 at x = (0.70, 3.0e5, -6.3e9) (HiGHS, scipy), yet the Farkas
// combination's residual of 7e-14 was read as zero and the problem was "infeasible". A residual
// now limits how far out the combination proves anything (kFarkasReach), and that point lies
// within it: kNumericalFailure (or an optimum that holds the rows), never kInfeasible.
void fuzz_false_infeasible_with_a_far_feasible_point() {
  const double H[9] = {0x1.92f860686369cp+1, -0x1.373106bb7c6e8p+1, 0x1.87041db751f8ep+8,
                       -0x1.373106bb7c6e8p+1, 0x1.84580b9da5b6cp+2, 0x1.856a199b3b647p+10,
                       0x1.87041db751f8ep+8, 0x1.856a199b3b647p+10, 0x1.e8587580bb3a8p+19};
  const double A[12] = {0x1.a1f0198427e8p+19, -0x1p+1, 0, 0x1.213295fafb41bp+21, -0x1.6248fd11p+2, 0,
                        -0x1.e554827p-2, -0x1.4ae886778acp+15, -0x1.ff900098p+0, -0x1.1a8f2424p+0, 0, 0};
  const double f[3] = {0x1.19af8eac489b3p+663, -0x1.6ac9cbfce23dbp+662, -0x1.4979a3dc5ce76p+663};
  const double lo[4] = {-inf, -inf, -0x1.08e4f9bp-2, -0x1.29ec5728p+0};
  const double hi[4] = {0x1.9d28cf747ae15p-5, 0x1.8898e418p-1, 0x1.cd2178p-2, -0x1.892c215p-1};
  double x[3];
  CHECK(qp.setup(3, 4, H, A) == mpc3::Status::kOptimal);
  // the point holds every row (checked here, so that the test cannot pass on a wrong premise)
  const double p[3] = {0.6957430325261285, 297759.5882327688, -6311384577.356163};
  for (int i = 0; i < 4; ++i) {
    const double r = A[3 * i] * p[0] + A[3 * i + 1] * p[1] + A[3 * i + 2] * p[2];
    CHECK(r >= lo[i] && r <= hi[i]);
  }
  const mpc3::Status s = qp.solve(f, lo, hi, x);
  CHECK(s != mpc3::Status::kInfeasible);
  if (s == mpc3::Status::kOptimal)
    for (int i = 0; i < 4; ++i) {
      const double r = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2];
      CHECK(r >= lo[i] - 1e-6 && r <= hi[i] + 1e-6);
    }
}

// The certificate's compensated dot (CompensatedDot) against sums whose terms cancel: exact where
// the plain sum loses everything, and within a few eps of the value on random cancelling data.
void compensated_dot_survives_cancellation() {
  mpc3::CompensatedDot<double> d;
  const double a[4] = {1e16, 1, -1e16, 0x1p-30}, b[4] = {1, 1, 1, 1};
  double plain = 0;
  for (int j = 0; j < 4; ++j) d.add(a[j], b[j]), plain += a[j] * b[j];
  CHECK(plain != 1 + 0x1p-30);  // the plain sum loses the small terms
  CHECK(d.value() == 1 + 0x1p-30);
  check::Random rng(7);
  int plain_wrong = 0;
  for (int t = 0; t < 200; ++t) {
    // 3 big_j for each j, then -3 big_j for each j, then r: the value is r (each product's
    // rounding is undone by its negative), the terms are 2^40 times larger
    double big[8];
    for (double& x : big) x = std::ldexp(rng.normal(), 40);
    const double r = rng.normal();
    mpc3::CompensatedDot<double> e;
    double sum = 0;
    for (const double x : big) e.add(x, 3.0), sum += x * 3.0;
    for (const double x : big) e.add(-x, 3.0), sum += -x * 3.0;
    e.add(r, 1.0), sum += r;
    CHECK(std::fabs(e.value() - r) <= 4 * std::numeric_limits<double>::epsilon() * std::fabs(r));
    plain_wrong += std::fabs(sum - r) > 1e-6 * std::fabs(r) ? 1 : 0;
  }
  CHECK(plain_wrong > 100);  // the data do cancel beyond what a plain sum resolves
}

// The screening of blocks (ActiveSetSolver::block_holds) on BlockRows built here: one block's
// unconstrained minimiser just outside one of its rows, by (1 + eps) of a bound that every row
// of the block shares. Its norm is then above the gap, so the block must be scanned, and the
// solution must keep the row; a screen that held the block (a looser test than |w| < gap) would
// return the minimiser itself and break the row by eps of its bound.
void screened_block_keeps_a_row_just_violated() {
  using Rows = mpc3::BlockRows<4, 10, 3, double>;
  static Rows rows;
  static mpc3::ActiveSetSolver<Rows> solver;
  check::Random rng(5);
  double lo[Rows::kMaxRows], hi[Rows::kMaxRows], v[Rows::kMaxVars];
  double worst = 0;
  for (int t = 0; t < 400; ++t) {
    const double bound = std::pow(10.0, rng.uniform(-6, 6)), excess = std::pow(10.0, rng.uniform(-12, 0));
    for (int a = 0; a < 3; ++a) {
      for (int r = 0; r < 10; ++r) {
        Eigen::Vector4d g;
        for (int j = 0; j < 4; ++j) g(j) = rng.normal();
        rows.g_[a].row(r) = g.normalized().transpose();  // hard rows of norm 1
        rows.soft_[a * 10 + r] = 0;
        lo[a * 10 + r] = -bound, hi[a * 10 + r] = bound;
      }
      rows.gap_[a] = bound;  // exact: every row's min(hi, -lo)
    }
    for (double& x : v) x = 0;
    const int a = t % 3, r = int(rng.uniform() * 10);
    const double side = rng.uniform() < 0.5 ? -1 : 1;
    for (int j = 0; j < 4; ++j) v[a * 4 + j] = -side * (1 + excess) * bound * rows.g_[a](r, j);
    if (t % 2) solver.reset();  // cold, or warm from the last problem's set
    CHECK(solver.solve(rows, v, lo, hi) == mpc3::Status::kOptimal);
    const double value = rows.dot(a * 10 + r, 1, solver.w());
    worst = std::fmax(worst, (std::fabs(value) - bound) / bound);
  }
  std::printf("screening: a row broken by 1e-12..1 of its bound, after the solve at most %.1e of it\n", worst);
  CHECK(worst <= 1e-9);
}

// screening_gap never exceeds the gap of the bounds BlockQp::solve forms, fl(hi + fl(s v0)) and
// fl(lo + fl(s v0)): over magnitudes from 1e-30 to 1e30 and shifts that nearly close the gap.
template <typename S>
void screening_gap_is_a_lower_bound() {
  check::Random rng(sizeof(S));
  int violations = 0, positive = 0;
  for (int t = 0; t < 20000; ++t) {
    const double scale = std::pow(10.0, rng.uniform(-30, 30));
    S lo[10], hi[10], s[10];
    double least = 1e300, largest_s = 0;
    for (int r = 0; r < 10; ++r) {
      hi[r] = S(scale * (1 + rng.uniform())), lo[r] = -S(scale * (1 + rng.uniform()));
      s[r] = S(rng.uniform() < 0.3 ? 0.0 : rng.normal());
      least = std::fmin(least, std::fmin(double(hi[r]), -double(lo[r])));
      largest_s = std::fmax(largest_s, std::fabs(double(s[r])));
    }
    // moves of the bounds up to 1.2 times the gap, or within 1e-9 .. 1e-1 of closing it
    const double f = rng.uniform() < 0.5 ? 1.2 * rng.uniform() : 1 - std::pow(10.0, rng.uniform(-9, -1));
    const S v0 = S((rng.uniform() < 0.5 ? -1 : 1) * f * least / largest_s);
    S gap0 = std::numeric_limits<S>::infinity(), move = 0;
    for (int r = 0; r < 10; ++r) {
      gap0 = std::fmin(gap0, std::fmin(hi[r], -lo[r]));
      move = std::fmax(move, std::fabs(s[r]) * std::fabs(v0));
    }
    S gap = std::numeric_limits<S>::infinity();
    for (int r = 0; r < 10; ++r) {
      const S shift = s[r] * v0, b_hi = hi[r] + shift, b_lo = lo[r] + shift;
      gap = std::fmin(gap, std::fmin(b_hi, -b_lo));
    }
    const S below = mpc3::screening_gap(gap0, move);
    violations += below > 0 && below > gap ? 1 : 0;  // 0 says nothing (the block is never held)
    positive += below > 0 ? 1 : 0;
  }
  std::printf("screening_gap (%s): %d of 20000 positive, %d of them above the formed gap\n",
              sizeof(S) == 4 ? "float" : "double", positive, violations);
  CHECK(violations == 0);
  CHECK(positive > 1000);  // it is not vacuous
}

// The BlockRows of the unconstrained-step tests, and what they share.
using UnconstrainedRows = mpc3::BlockRows<4, 10, 3, double>;
using UnconstrainedSolver = mpc3::ActiveSetSolver<UnconstrainedRows>;

// Row r of axis a: a random direction of norm sqrt(1 - s^2) beside the slack's s, hard (s = 0) or
// soft, as BlockQp normalises its rows.
void random_block_row(UnconstrainedRows& rows, check::Random& rng, int a, int r) {
  Eigen::Vector4d g;
  for (int j = 0; j < 4; ++j) g(j) = rng.normal();
  const double soft = rng.uniform() < 0.5 ? 0.0 : rng.uniform();
  rows.g_[a].row(r) = std::sqrt(1 - soft * soft) * g.normalized().transpose();
  rows.soft_[a * 10 + r] = soft;
}

// Where a minimiser is placed, as a factor of its limit: 1 +- 1e-12 .. 1e-1 (just inside, just
// outside) or anywhere out to 1.5.
double placement(check::Random& rng) {
  return rng.uniform() < 0.5 ? 1 + (rng.uniform() < 0.5 ? -1 : 1) * std::pow(10.0, rng.uniform(-12, -1))
                             : 1.5 * rng.uniform();
}

// An answer of solve_unconstrained (fast) beside solve() (full) on the same problem: wrong unless
// solve() gave the same w to the bit with W empty and fast took no iteration; broken counts the
// rows beyond their bounds by more than rel of them (apart from the solver's own checks: with W
// empty, every row within its bounds is the KKT conditions).
struct UnconstrainedTally {
  int answered = 0, wrong = 0, broken = 0;
  void add(const UnconstrainedSolver& fast, const UnconstrainedSolver& full, const UnconstrainedRows& rows,
           const double* lo, const double* hi, double rel) {
    ++answered;
    bool same = full.num_active() == 0 && fast.iterations() == 0;
    for (int j = 0; j < 13; ++j) same = same && std::memcmp(&fast.w()[j], &full.w()[j], sizeof(double)) == 0;
    wrong += same ? 0 : 1;
    for (int i = 0; i < UnconstrainedRows::kBlockRows; ++i) {
      const double up = rows.dot(i, 1, fast.w()) - hi[i], dn = rows.dot(i, -1, fast.w()) + lo[i];
      broken += up > rel * hi[i] || dn > -rel * lo[i] ? 1 : 0;
    }
  }
};

// solve_unconstrained answers only what solve() would: w = -v, bit for bit, with W empty. An
// unconstrained minimiser placed along one row at 1 +- 1e-12 .. 1e-1 of the block's gap (just
// inside, just outside) or anywhere out to 1.5 times it; soft and hard rows; cold and warm.
void unconstrained_step_is_the_solve() {
  static UnconstrainedRows rows;
  static UnconstrainedSolver fast, full;
  check::Random rng(9);
  double lo[UnconstrainedRows::kMaxRows], hi[UnconstrainedRows::kMaxRows], v[UnconstrainedRows::kMaxVars];
  UnconstrainedTally tally;
  int outside = 0;
  for (int t = 0; t < 4000; ++t) {
    const double scale = std::pow(10.0, rng.uniform(-6, 6));
    for (int a = 0; a < 3; ++a) {
      double gap = 1e300;
      for (int r = 0; r < 10; ++r) {
        random_block_row(rows, rng, a, r);
        lo[a * 10 + r] = -scale * (1 + rng.uniform()), hi[a * 10 + r] = scale * (1 + rng.uniform());
        gap = std::fmin(gap, std::fmin(hi[a * 10 + r], -lo[a * 10 + r]));
      }
      rows.gap_[a] = gap;
    }
    // each axis's minimiser along one of its rows, at f times the gap
    for (int a = 0; a < 3; ++a) {
      const double f = placement(rng);
      const int r = int(rng.uniform() * 10);
      const double g2 = rows.g_[a].row(r).squaredNorm();
      for (int j = 0; j < 4; ++j) v[a * 4 + j] = -f * rows.gap_[a] * rows.g_[a](r, j) / std::sqrt(g2);
      outside += f > 1 ? 1 : 0;
    }
    v[12] = rng.uniform() < 0.5 ? 0 : 0.3 * scale * rng.normal();  // the slack's
    if (t % 2) fast.reset(), full.reset();  // cold, or warm from the last problem's set
    const bool was_empty = fast.num_active() == 0;
    const bool answer = fast.solve_unconstrained(rows, v);
    CHECK(answer || fast.solve(rows, v, lo, hi) == mpc3::Status::kOptimal);
    CHECK(full.solve(rows, v, lo, hi) == mpc3::Status::kOptimal);
    if (!answer) continue;
    CHECK(was_empty);
    tally.add(fast, full, rows, lo, hi, 1e-10);
  }
  std::printf("solve_unconstrained: %d of 4000 answered (%d axes placed outside their gap), %d unlike solve(), "
              "%d rows broken\n", tally.answered, outside, tally.wrong, tally.broken);
  CHECK(tally.wrong == 0);
  CHECK(tally.broken == 0);
  CHECK(tally.answered > 400);  // not vacuous
  // Another row in use (the slack row) or a working set: never answered.
  rows.first_coupled_ = UnconstrainedRows::kBlockRows + 1;
  rows.soft_[UnconstrainedRows::kSlackRow] = 1;
  for (double& x : v) x = 0;
  fast.reset();
  CHECK(!fast.solve_unconstrained(rows, v));
  rows.first_coupled_ = UnconstrainedRows::kBlockRows;
  CHECK(fast.solve_unconstrained(rows, v));
}

// The same with the bounds known (BlockQp's case): a block whose norm cannot show it may still be
// proven by its rows' products against each row's own bound (rows_hold_by_products), and then too
// only what solve() would answer. Each axis's minimiser in a random direction, scaled so that its
// worst row is at 1 +- 1e-12 .. 1e-1 of that row's room, or anywhere out to 1.5 times it; bounds
// lo + shift v0 .. hi + shift v0 as BlockQp forms them, shifts on half of the rows.
void unconstrained_step_by_products_is_the_solve() {
  using Bounds = Eigen::Matrix<double, 10, 1>;
  static UnconstrainedRows rows;
  static UnconstrainedSolver fast, full;
  check::Random rng(10);
  double lo[UnconstrainedRows::kMaxRows], hi[UnconstrainedRows::kMaxRows], v[UnconstrainedRows::kMaxVars];
  Bounds lo0[3], hi0[3], shift[3];
  double v0[3];
  const auto rows_hold = [&](int a, const double* w) {
    return mpc3::rows_hold_by_products(rows.g_[a], rows.soft_ + a * 10, lo0[a], hi0[a], shift[a], v0[a], w + a * 4, w[12]);
  };
  UnconstrainedTally tally;
  int beyond_norm = 0;
  for (int t = 0; t < 4000; ++t) {
    const double scale = std::pow(10.0, rng.uniform(-6, 6));
    for (int a = 0; a < 3; ++a) {
      double gap = 1e300;
      v0[a] = scale * rng.normal();
      for (int r = 0; r < 10; ++r) {
        random_block_row(rows, rng, a, r);
        shift[a](r) = rng.uniform() < 0.5 ? 0.0 : 0.5 * rng.normal();
        lo0[a](r) = -scale * (1 + rng.uniform()) - shift[a](r) * v0[a];
        hi0[a](r) = scale * (1 + rng.uniform()) - shift[a](r) * v0[a];
        lo[a * 10 + r] = lo0[a](r) + shift[a](r) * v0[a], hi[a * 10 + r] = hi0[a](r) + shift[a](r) * v0[a];
        gap = std::fmin(gap, std::fmin(hi[a * 10 + r], -lo[a * 10 + r]));
      }
      rows.gap_[a] = mpc3::screening_gap(gap, 0.0);
    }
    v[12] = rng.uniform() < 0.5 ? 0 : 0.1 * scale * rng.normal();  // the slack's
    for (int a = 0; a < 3; ++a) {  // a direction, then its worst row at f times its room
      for (int j = 0; j < 4; ++j) v[a * 4 + j] = rng.normal();
      double worst = 0;
      for (int r = 0; r < 10; ++r) {
        const double e = std::fabs(rows.g_[a].row(r).dot(Eigen::Map<Eigen::Vector4d>(v + a * 4))) +
                         rows.soft_[a * 10 + r] * std::fabs(v[12]);
        worst = std::fmax(worst, e / std::fmin(hi[a * 10 + r], -lo[a * 10 + r]));
      }
      const double f = placement(rng);
      for (int j = 0; j < 4; ++j) v[a * 4 + j] *= f / worst;
    }
    if (t % 2) fast.reset(), full.reset();
    const bool answer = fast.solve_unconstrained(rows, v, rows_hold);
    CHECK(answer || fast.solve(rows, v, lo, hi) == mpc3::Status::kOptimal);
    const mpc3::Status s = full.solve(rows, v, lo, hi);
    if (!answer) continue;
    CHECK(s == mpc3::Status::kOptimal);
    for (int a = 0; a < 3; ++a)
      beyond_norm += rows.block_norm2(a, fast.w()) >= rows.gap_[a] * rows.gap_[a] ? 1 : 0;
    tally.add(fast, full, rows, lo, hi, 0);
  }
  std::printf("solve_unconstrained with the bounds: %d of 4000 answered (%d blocks beyond their norm's reach), "
              "%d unlike solve(), %d rows broken\n", tally.answered, beyond_norm, tally.wrong, tally.broken);
  CHECK(tally.wrong == 0);
  CHECK(tally.broken == 0);
  CHECK(tally.answered > 200 && beyond_norm > 200);  // not vacuous: the products proved what the norm could not
}

}  // namespace

int main() {
  random_qps();
  infeasible_is_never_optimal();
  warm_start_gives_cold_solution();
  iteration_cap_and_cold_reset();
  invalid_data_changes_nothing();
  asymmetric_h_uses_the_lower_triangle();
  redundant_equalities();
  few_rows_have_their_own_scratch();
  multiplier_overflow_writes_nothing();
  fuzz_overflowing_row_norms();
  fuzz_underflowing_bound();
  fuzz_nearly_parallel_rows_are_not_infeasible();
  fuzz_false_infeasible_with_large_f();
  fuzz_row_broken_by_the_back_transformation();
  fuzz_false_infeasible_with_a_far_feasible_point();
  compensated_dot_survives_cancellation();
  screened_block_keeps_a_row_just_violated();
  screening_gap_is_a_lower_bound<double>();
  screening_gap_is_a_lower_bound<float>();
  unconstrained_step_is_the_solve();
  unconstrained_step_by_products_is_the_solve();
  return check::summary("test_active_set");
}
