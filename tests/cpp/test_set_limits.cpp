// Controller::set_limits, the bounds-only update: the same step as configure() with those limits
// (to the bit, from a cold start), invalid limits change nothing, limits changed every step hold
// in a zero-order-hold loop, and a speed limit that shrinks with the distance, refreshed every
// step, is followed where a stale one is not; with the exact slack penalty a soft limit holds.
#include <mpc3/controller.hpp>

#include <cmath>
#include <cstdio>
#include <limits>

#include "check.hpp"
#include "random.hpp"

namespace {

using Ctl = mpc3::Controller<4, 3>;
using Axes = Eigen::Vector3d;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double kTs = 1.0;

mpc3::Options<3> docking() {
  mpc3::Options<3> o;
  o.horizon = 12;
  o.control_period = kTs;
  o.u_min.setConstant(-0.01), o.u_max.setConstant(0.01), o.u_softness.setConstant(0.01);
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  return o;
}

bool same(const Ctl::Result& a, const Ctl::Result& b) {
  return a.status == b.status && a.iterations == b.iterations && (a.control.array() == b.control.array()).all();
}

void same_as_configure() {
  static Ctl a, b;
  mpc3::Options<3> o = docking();
  CHECK(a.configure(o) == mpc3::Status::kOptimal);
  const Axes umin(-0.005, -0.02, -0.01), umax(0.004, 0.03, inf);
  const Axes vmin(-0.01, -inf, -0.03), vmax(0.015, 0.02, 0.03);
  CHECK(a.set_limits(umin, umax, vmin, vmax) == mpc3::Status::kOptimal);
  o.u_min = umin, o.u_max = umax, o.v_min = vmin, o.v_max = vmax;
  CHECK(b.configure(o) == mpc3::Status::kOptimal);
  CHECK(a.options().u_max(2) == inf && a.options().v_min(1) == -inf);
  check::Random rng(3);
  for (int t = 0; t < 40; ++t) {
    const Axes x(rng.normal(), rng.normal(), rng.normal()), v = 0.01 * Axes(rng.normal(), rng.normal(), rng.normal());
    a.reset(), b.reset();
    const auto ra = a.step(x, v, Axes::Zero()), rb = b.step(x, v, Axes::Zero());
    if (!CHECK(same(ra, rb))) std::printf("    state %d: %g vs %g\n", t, ra.control(0), rb.control(0));
    CHECK((a.plan().alpha.array() == b.plan().alpha.array()).all());
  }
}

void invalid_limits_change_nothing() {
  static Ctl a, b;
  CHECK(a.configure(docking()) == mpc3::Status::kOptimal);
  CHECK(b.configure(docking()) == mpc3::Status::kOptimal);
  const Axes x(0.4, -0.2, 0.1), v(0.01, 0, -0.005), lo = Axes::Constant(-0.01), hi = Axes::Constant(0.01);
  CHECK(same(a.step(x, v, Axes::Zero()), b.step(x, v, Axes::Zero())));
  const Axes nan = Axes(0.0, std::nan(""), 0.0) + lo;
  CHECK(a.set_limits(nan, hi, lo, hi) == mpc3::Status::kInvalidData);  // NaN
  CHECK(a.set_limits(lo, hi, hi, lo) == mpc3::Status::kInvalidData);   // v_min > v_max
  CHECK(a.set_limits(Axes::Constant(inf), Axes::Constant(inf), lo, hi) == mpc3::Status::kInvalidData);
  CHECK(a.set_limits(lo, hi, Axes::Constant(-inf), Axes::Constant(-inf)) == mpc3::Status::kInvalidData);
  CHECK(a.options().u_min == b.options().u_min && a.options().v_max == b.options().v_max);
  for (int k = 0; k < 5; ++k) CHECK(same(a.step(x, v, Axes::Zero()), b.step(x, v, Axes::Zero())));
}

// Hard limits drawn anew every step (always containing the current speed, so that the problem
// stays feasible): the held control and the velocity at the next sample keep that step's limits.
void changing_hard_limits_hold() {
  static Ctl c;
  mpc3::Options<3> o = docking();
  o.u_softness.setZero(), o.v_softness.setZero();
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(11);
  Axes x(1.0, -0.6, 0.3), v = Axes::Zero();
  double worst_u = -inf, worst_v = -inf;
  int failures = 0, iterations = 0;
  for (int k = 0; k < 200; ++k) {
    if (k % 50 == 25) x += Axes(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
    Axes ulim, vlim;
    for (int a = 0; a < 3; ++a)
      ulim(a) = rng.uniform(0.004, 0.02), vlim(a) = std::fmax(std::fabs(v(a)) + 2e-3, rng.uniform(0.01, 0.03));
    CHECK(c.set_limits(-ulim, ulim, -vlim, vlim) == mpc3::Status::kOptimal);
    const auto r = c.step(x, v, Axes::Zero());
    if (r.status != mpc3::Status::kOptimal) {
      ++failures;
      continue;
    }
    iterations += r.iterations;
    const Axes u = r.control;
    x += kTs * v + 0.5 * kTs * kTs * u;
    v += kTs * u;
    for (int a = 0; a < 3; ++a) {
      worst_u = std::fmax(worst_u, (std::fabs(u(a)) - ulim(a)) / ulim(a));
      worst_v = std::fmax(worst_v, (std::fabs(v(a)) - vlim(a)) / vlim(a));
    }
  }
  std::printf("hard limits drawn every step: worst relative excess of the held control %+.1e, of "
              "the sampled velocity %+.1e; %d failures, %.2f active-set changes a step\n",
              worst_u, worst_v, failures, iterations / 200.0);
  CHECK(failures == 0);
  CHECK(worst_u <= 1e-12 && worst_v <= 1e-12);
  CHECK(x.norm() < 1e-2);
}

// A speed limit that shrinks with the distance d to the goal (the CWH docking benchmarks'
// v <= 0.2 + 2n(d - 0.5), here |v| <= 0.003 + 0.02 d per axis for a 1 m approach), soft as in the
// paper: refreshed every step by set_limits the velocity follows it; configured once at the
// start, the controller keeps the far limit and arrives at speed.
double shrinking_limit_loop(bool refresh, double& arrival_speed) {
  static Ctl c;
  CHECK(c.configure(docking()) == mpc3::Status::kOptimal);
  const auto limit = [](const Axes& x) { return 0.003 + 0.02 * x.norm(); };
  Axes x(1.0, -0.6, 0.3), v = Axes::Zero();
  const double far = limit(x);
  CHECK(c.set_limits(Axes::Constant(-0.01), Axes::Constant(0.01), Axes::Constant(-far), Axes::Constant(far)) ==
        mpc3::Status::kOptimal);
  double worst = 0;
  arrival_speed = 0;
  for (int k = 0; k < 250; ++k) {
    const double lim = limit(x);
    if (refresh)
      CHECK(c.set_limits(Axes::Constant(-0.01), Axes::Constant(0.01), Axes::Constant(-lim), Axes::Constant(lim)) ==
            mpc3::Status::kOptimal);
    const auto r = c.step(x, v, Axes::Zero());
    CHECK(r.status == mpc3::Status::kOptimal);
    x += kTs * v + 0.5 * kTs * kTs * r.control;
    v += kTs * r.control;
    worst = std::fmax(worst, v.cwiseAbs().maxCoeff() - limit(x));  // against the limit where it arrives
    if (x.norm() < 0.05 && arrival_speed == 0) arrival_speed = v.norm();
  }
  CHECK(x.norm() < 1e-2);
  return worst;
}

void shrinking_speed_limit() {
  double fresh_arrival = 0, stale_arrival = 0;
  const double fresh = shrinking_limit_loop(true, fresh_arrival);
  const double stale = shrinking_limit_loop(false, stale_arrival);
  std::printf("speed limit 0.003 + 0.02 d: worst excess %.2f mm/s refreshed every step, %.2f mm/s "
              "configured once; speed 5 cm out %.2f and %.2f mm/s\n",
              1e3 * fresh, 1e3 * stale, 1e3 * fresh_arrival, 1e3 * stale_arrival);
  CHECK(fresh < 0.25 * stale);
  CHECK(fresh_arrival < stale_arrival);
}

// The exact penalty (slack_linear_weight mu > 0: mu s beside rho/2 s^2, with s >= 0). The loop
// above with a tracking weight of 100: the quadratic penalty alone trades the soft speed limit
// against tracking and exceeds the limit in force by half of it; mu = 1e4 keeps the limit
// wherever it can be met (here: always), to rounding, at the same convergence.
double exact_penalty_loop(double mu, int& steps_over, int& failures) {
  static Ctl c;
  mpc3::Options<3> o = docking();
  o.position_weight.setConstant(100);
  o.slack_linear_weight = mu;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  CHECK(c.rows() == Ctl::kRows + (mu > 0 ? 1 : 0));
  const auto limit = [](const Axes& x) { return 0.003 + 0.02 * x.norm(); };
  Axes x(1.0, -0.6, 0.3), v = Axes::Zero();
  double worst = 0;
  steps_over = failures = 0;
  for (int k = 0; k < 250; ++k) {
    const double lim = limit(x);
    CHECK(c.set_limits(Axes::Constant(-0.01), Axes::Constant(0.01), Axes::Constant(-lim), Axes::Constant(lim)) ==
          mpc3::Status::kOptimal);
    const auto r = c.step(x, v, Axes::Zero());
    failures += r.status != mpc3::Status::kOptimal;
    x += kTs * v + 0.5 * kTs * kTs * r.control;
    v += kTs * r.control;
    const double excess = (v.cwiseAbs().maxCoeff() - lim) / lim;  // the limit in force this step
    worst = std::fmax(worst, excess);
    steps_over += excess > 1e-9;
  }
  CHECK(x.norm() < 1e-2);
  return worst;
}

void exact_penalty_holds_soft_limits() {
  int over_q = 0, over_e = 0, fail_q = 0, fail_e = 0;
  const double quadratic = exact_penalty_loop(0, over_q, fail_q), exact = exact_penalty_loop(1e4, over_e, fail_e);
  std::printf("soft speed limit, position weight 100: worst excess %.1e of the limit with the quadratic "
              "slack penalty (%d of 250 steps over), %.1e with the exact penalty (%d over)\n",
              quadratic, over_q, exact, over_e);
  CHECK(quadratic > 0.1 && over_q > 20);
  CHECK(exact <= 1e-9 && over_e == 0);
  CHECK(fail_q == 0 && fail_e == 0);
}

// A soft limit that cannot be met (at 0.05 m/s against a 0.02 limit, the control limited to 0.01
// and hard): the exact penalty still gives a plan, with the slack it needs; configured back to mu = 0, the controller steps as one that never had the penalty.
void exact_penalty_when_the_limit_cannot_hold() {
  static Ctl c, fresh;
  mpc3::Options<3> o = docking();
  o.u_softness.setZero();
  o.slack_linear_weight = 1e4;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Axes x(0.5, 0.2, -0.1), v(0.05, 0, 0);
  const auto r = c.step(x, v, Axes::Zero());
  CHECK(r.status == mpc3::Status::kOptimal);
  CHECK(c.plan().slack > 1e-3);
  CHECK(r.control.cwiseAbs().maxCoeff() <= 0.01 * (1 + 1e-9));  // the hard control limit, to the
                                                                 // certificate's tolerance
  o.slack_linear_weight = -1;
  CHECK(c.configure(o) == mpc3::Status::kInvalidData);
  o.slack_linear_weight = 0;
  CHECK(c.configure(o) == mpc3::Status::kOptimal && fresh.configure(o) == mpc3::Status::kOptimal);
  CHECK(c.rows() == Ctl::kRows);
  const auto a = c.step(x, v, Axes::Zero()), b = fresh.step(x, v, Axes::Zero());
  CHECK(same(a, b) && c.plan().slack == fresh.plan().slack);
}

}  // namespace

int main() {
  same_as_configure();
  invalid_limits_change_nothing();
  changing_hard_limits_hold();
  shrinking_speed_limit();
  exact_penalty_holds_soft_limits();
  exact_penalty_when_the_limit_cannot_hold();
  return check::summary("test_set_limits");
}
