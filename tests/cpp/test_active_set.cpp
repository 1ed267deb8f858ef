// The dense active-set solver against the KKT conditions, which certify the optimum of a strictly
// convex QP independently of how it was found; infeasibility, warm start, the iteration cap,
// the cold reset after a failure, and invalid data.
#include <mpc3/dense_qp.hpp>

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

}  // namespace

int main() {
  random_qps();
  infeasible_is_never_optimal();
  warm_start_gives_cold_solution();
  iteration_cap_and_cold_reset();
  invalid_data_changes_nothing();
  redundant_equalities();
  return check::summary("test_active_set");
}
