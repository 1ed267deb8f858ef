// The control period (Options::control_period, applied_control): the sample-mean control is the
// plan's mean over [t0, t0 + Ts] (checked by an independent quadrature), hard limits hold on the
// applied control and on the velocity at t0 + Ts in a zero-order-hold loop, and the closed loop
// at Ts = 1 s with a heavy control weight no longer limit-cycles (it does with u(t0)). The default
// constraint points (kFlown) leave the velocity at the nodes within the first period free: what
// a hold flies there is linear from v0 to v(t0 + Ts).
#include <mpc3/controller.hpp>

#include <cmath>
#include <cstdio>
#include <limits>

#include "check.hpp"
#include "random.hpp"

namespace {

const double inf = std::numeric_limits<double>::infinity();

// mean_{[0, Ts]} u(t) = (v(Ts) - v0) / Ts, by quadrature of the planned control.
// Three axes, as no_limit_cycle's controller: one size less to compile.
template <int N>
void sample_mean_is_the_plans_mean() {
  static mpc3::Controller<N, 3> c;
  mpc3::Options<3> o;
  o.horizon = 7;
  o.control_period = 1.3;
  o.control_weight << 3, 0.2, 1;
  o.velocity_weight << 0.5, 0, 2;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(N);
  double worst = 0;
  for (int t = 0; t < 50; ++t) {
    Eigen::Vector3d x(rng.normal(), rng.normal(), rng.normal()), v(rng.normal(), rng.normal(), rng.normal()),
        xt(0, 1, -0.5);
    const auto r = c.step(x, v, xt);
    CHECK(r.status == mpc3::Status::kOptimal);
    for (int a = 0; a < 3; ++a) {
      const double mean =
          check::integrate([&](double s) { return c.plan().control(s)(a); }, 0, 1.3) / 1.3;
      const double dv = (c.plan().velocity(1.3)(a) - v(a)) / 1.3;
      worst = std::fmax(worst, std::fabs(r.control(a) - mean) / (1 + std::fabs(mean)));
      worst = std::fmax(worst, std::fabs(r.control(a) - dv) / (1 + std::fabs(dv)));
    }
  }
  std::printf("n=%d: sample-mean control against the quadrature of the plan: %.2e\n", N, worst);
  CHECK(worst < 1e-12);
}

// Zero-order-hold loop with hard |u| <= 0.3 and |v| <= 0.5 from random large errors: the held
// control and the sampled velocity never exceed the limits (the rows hold them exactly); the
// applied u(t0) of the start option does not bound the velocity at the sample.
template <int N>
void hard_limits_hold_on_the_samples(mpc3::AppliedControl applied, double& u_excess,
                                     double& v_excess, int& failures) {
  static mpc3::Controller<N, 1> c;
  mpc3::Options<1> o;
  o.horizon = 10;
  o.control_period = 1;
  o.applied_control = applied;
  o.u_min(0) = -0.3, o.u_max(0) = 0.3, o.v_min(0) = -0.5, o.v_max(0) = 0.5;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(3);
  u_excess = v_excess = -1;
  failures = 0;
  for (int run = 0; run < 30; ++run) {
    Eigen::Matrix<double, 1, 1> x(8 * rng.normal()), v(0.4 * rng.uniform(-1, 1)), xt(0.0);
    for (int k = 0; k < 40; ++k) {
      const auto r = c.step(x, v, xt);
      if (r.status != mpc3::Status::kOptimal) {
        ++failures;
        break;
      }
      u_excess = std::fmax(u_excess, std::fabs(r.control(0)) / 0.3 - 1);
      x(0) += v(0) + 0.5 * r.control(0);
      v(0) += r.control(0);
      v_excess = std::fmax(v_excess, std::fabs(v(0)) / 0.5 - 1);
    }
  }
}

void hard_limits() {
  for (int mean = 1; mean >= 0; --mean) {
    double u3, v3, u8, v8;
    int f3, f8;
    const auto applied = mean ? mpc3::AppliedControl::kSampleMean : mpc3::AppliedControl::kStart;
    hard_limits_hold_on_the_samples<3>(applied, u3, v3, f3);
    hard_limits_hold_on_the_samples<8>(applied, u8, v8, f8);
    std::printf("hard |u| <= 0.3, |v| <= 0.5, Ts = 1 s, %s: worst relative excess of the held "
                "control / sampled velocity: n=3 %+.2e / %+.2e, n=8 %+.2e / %+.2e (failures %d, "
                "%d)\n",
                mean ? "sample mean" : "u(t0)     ", u3, v3, u8, v8, f3, f8);
    if (mean) CHECK(f3 == 0 && f8 == 0 && u3 <= 1e-9 && u8 <= 1e-9 && v3 <= 1e-9 && v8 <= 1e-9);
  }
}

// Horizon 10 s and the docking limits: |u| <= 0.01 soft 0.01, |v| <= 0.02 soft 0.1.
mpc3::Options<3> docking(double control_period) {
  mpc3::Options<3> o;
  o.horizon = 10;
  o.control_period = control_period;
  o.u_min.setConstant(-0.01), o.u_max.setConstant(0.01), o.u_softness.setConstant(0.01);
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  return o;
}

// The loop of issue 9: a heavy control weight, docking limits, Ts = 1 s, a few target changes.
constexpr int kLeg = 300;  // steps per target

struct LoopStats {
  int sign_flips = 0;           // of the applied control, all axes, in steady transfer
  double max_speed = 0;         // max |v| per axis over the run
  double mean_iterations = 0;   // in steady transfer
  int max_iterations = 0;
  double final_error = 0;
};

template <int N>
LoopStats heavy_weight_loop(mpc3::AppliedControl applied) {
  static mpc3::Controller<N, 3> c;
  mpc3::Options<3> o = docking(1);
  o.applied_control = applied;
  o.control_weight.setConstant(100), o.position_weight.setConstant(1);
  o.velocity_weight.setConstant(10);
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector3d targets[3] = {{2.5, -1.5, 1.0}, {-1.0, 1.5, 0.0}, {0.5, 0.5, -2.0}};
  Eigen::Vector3d x = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(), last_u = v;
  LoopStats s;
  long iterations = 0, counted = 0;
  for (int k = 0; k < 3 * kLeg; ++k) {
    const Eigen::Vector3d& target = targets[k / kLeg];
    const auto r = c.step(x, v, target);
    CHECK(r.status == mpc3::Status::kOptimal);
    const bool steady = k % kLeg >= 5;  // the first steps after a target change re-plan
    if (steady) {
      iterations += r.iterations, ++counted;
      for (int a = 0; a < 3; ++a)
        if (r.control(a) * last_u(a) < 0 && std::fabs(r.control(a) - last_u(a)) > 0.005)
          ++s.sign_flips;
    }
    if (r.iterations > s.max_iterations) s.max_iterations = r.iterations;
    last_u = r.control;
    x += v + 0.5 * r.control;
    v += r.control;
    s.max_speed = std::fmax(s.max_speed, v.cwiseAbs().maxCoeff());
  }
  s.mean_iterations = double(iterations) / double(counted);
  s.final_error = (x - targets[2]).norm();
  return s;
}

template <int N>
void no_limit_cycle() {
  const LoopStats start = heavy_weight_loop<N>(mpc3::AppliedControl::kStart);
  const LoopStats mean = heavy_weight_loop<N>(mpc3::AppliedControl::kSampleMean);
  for (const auto* s : {&start, &mean})
    std::printf("n=%d Ts=1 s Wu=100 Wv=10, %s: sign flips %3d, max |v| %.4f, iterations mean "
                "%.2f max %d, final error %.1e m\n",
                N, s == &start ? "u(t0)      " : "sample mean", s->sign_flips, s->max_speed,
                s->mean_iterations, s->max_iterations, s->final_error);
  // The paper's u(t0) held for 1 s limit-cycles. The cycle grows from rounding noise, so how
  // soon it starts (the count in a run of fixed length) depends on the solver's accuracy: 157
  // flips at n = 3 before the certificate's refinement (active_set.hpp), 40 after it on the host
  // and 19 on the M7 (its fused multiply-adds round differently).
  CHECK(start.sign_flips >= 10);
  CHECK(start.max_speed > mean.max_speed);
  CHECK(mean.sign_flips <= 10);    // the period's mean does not
  CHECK(mean.max_speed <= 0.0225);  // within the softness allowance of |v| <= 0.02
  CHECK(mean.mean_iterations <= 1);
  CHECK(mean.final_error < 0.01);
}

// ConstraintPoints::kFlown: with the sample mean the velocity rows of the nodes within the first
// period, and only those, are withdrawn (an independent node formula: t_k = h (cos((k + 1/2) pi
// / (n + 1)) + 1)); without the sample mean (u(t0), or no period) the QP is kNodesAndStart's.
void flown_rows() {
  constexpr int N = 8;
  using C = mpc3::Controller<N, 1>;
  static C flown, start;
  constexpr int rb = C::kRowsPerAxis, nv = C::kVariables;
  const double pi = std::acos(-1.0);
  for (int variant = 0; variant < 3; ++variant) {
    mpc3::Options<1> o;
    o.horizon = 10;
    o.control_period = variant == 2 ? 0 : 1;
    o.applied_control = variant == 1 ? mpc3::AppliedControl::kStart : mpc3::AppliedControl::kSampleMean;
    o.u_min(0) = -0.3, o.u_max(0) = 0.3, o.v_min(0) = -0.5, o.v_max(0) = 0.4;
    o.constraint_points = mpc3::ConstraintPoints::kFlown;
    CHECK(flown.configure(o) == mpc3::Status::kOptimal);
    o.constraint_points = mpc3::ConstraintPoints::kNodesAndStart;
    CHECK(start.configure(o) == mpc3::Status::kOptimal);
    const Eigen::Matrix<double, 1, 1> x(2.0), v(0.1), t(0.0);
    double A[2][rb * nv], lo[2][rb], hi[2][rb];
    flown.assemble(x, v, t, t, nullptr, nullptr, A[0], lo[0], hi[0], nullptr);
    start.assemble(x, v, t, t, nullptr, nullptr, A[1], lo[1], hi[1], nullptr);
    int withdrawn = 0;
    for (int r = 0; r < rb; ++r) {
      for (int j = 0; j < nv; ++j) CHECK(A[0][r * nv + j] == A[1][r * nv + j]);
      const int k = r - C::Transcription::kVelocityRow0;  // a velocity node row's node
      const bool inside = k >= 0 && k <= N && 5 * (std::cos((k + 0.5) * pi / (N + 1)) + 1) < 1;
      if (variant == 0 && inside) {
        CHECK(std::isfinite(lo[1][r]) && std::isfinite(hi[1][r]));
        CHECK(lo[0][r] == -inf && hi[0][r] == inf);
        ++withdrawn;
      } else {
        CHECK(lo[0][r] == lo[1][r] && hi[0][r] == hi[1][r]);
      }
    }
    if (variant == 0) CHECK(withdrawn == 2);  // the nodes at 0.076 s and 0.670 s
  }
}

// bench/m7's loop (three axes, Ts 0.5 s, horizon 10 s, docking limits, a disturbance, a target
// change half-way) under each constraint-point set: kNodesAndStart's first-node velocity row takes
// turns with the one at t0 + Ts in the cruise at the limit; kFlown has a fraction of the changes,
// at no higher closed-loop cost and no larger speed excess.
struct CruiseStats {
  double changes = 0, cost = 0, v_excess = 0;
};

template <int N>
CruiseStats cruise(mpc3::ConstraintPoints points) {
  static mpc3::Controller<N, 3> c;
  mpc3::Options<3> o = docking(0.5);
  o.constraint_points = points;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(5);
  Eigen::Vector3d x(1.0, -0.6, 0.3), v(0, 0.01, 0), target = Eigen::Vector3d::Zero();
  CruiseStats s;
  long changes = 0;
  for (int k = 0; k < 400; ++k) {
    const auto r = c.step(x, v, target);
    CHECK(r.status == mpc3::Status::kOptimal);
    if (k > 0) changes += r.iterations;
    s.cost += 0.5 * (r.control.squaredNorm() + (x - target).squaredNorm());
    x += 0.5 * v + 0.125 * r.control;
    v += 0.5 * r.control;
    for (int a = 0; a < 3; ++a) v(a) += 1e-4 * rng.uniform(-1, 1);
    s.v_excess = std::fmax(s.v_excess, v.cwiseAbs().maxCoeff() - 0.02);
    if (k == 200) target = Eigen::Vector3d(0.5, -0.5, 0.5);
  }
  s.changes = double(changes) / 399;
  return s;
}

template <int N>
void flown_cruise() {
  const CruiseStats start = cruise<N>(mpc3::ConstraintPoints::kNodesAndStart);
  const CruiseStats flown = cruise<N>(mpc3::ConstraintPoints::kFlown);
  std::printf("n=%d bench/m7's loop, active-set changes a step / closed-loop cost / speed excess: "
              "nodes and start %.3f / %.6f / %.2e, flown %.3f / %.6f / %.2e\n",
              N, start.changes, start.cost, start.v_excess, flown.changes, flown.cost, flown.v_excess);
  CHECK(flown.changes <= 0.5 * start.changes);
  CHECK(flown.cost <= start.cost * (1 + 1e-4));
  CHECK(flown.v_excess <= start.v_excess + 2e-5);
}

// Where a transfer reaches its speed limit, the velocity row at t0 + Ts takes over from the
// sample-mean control row of the same axis (the two bound the same functional of alpha), and the
// other way round when the speed falls: one active-set change per axis (ActiveSetSolver's
// replacement of a parallel member), not an addition and then a removal (6 changes here before),
// with the cold solve's plan.
void speed_limit_takes_over_in_one_change() {
  static mpc3::Controller<3, 3> warm, cold;
  const mpc3::Options<3> o = docking(0.5);
  CHECK(warm.configure(o) == mpc3::Status::kOptimal);
  CHECK(cold.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector3d x(1, -1, 0.8), towards(-1, 1, -1), target = Eigen::Vector3d::Zero();
  // the speed on every axis, and the changes the step may take (3: one per axis)
  const double speeds[] = {0, 0.005, 0.018, 0.02, 0.005, 0.018};
  const int changes[] = {12, 0, 3, 0, 3, 3};
  for (int k = 0; k < 6; ++k) {
    const auto r = warm.step(x, speeds[k] * towards, target);
    cold.reset();
    const auto rc = cold.step(x, speeds[k] * towards, target);
    CHECK(r.status == mpc3::Status::kOptimal && rc.status == mpc3::Status::kOptimal);
    CHECK(r.iterations <= changes[k]);
    CHECK((warm.plan().alpha - cold.plan().alpha).norm() <= 1e-12);
    CHECK((r.control - rc.control).norm() <= 1e-14);
  }
}

void invalid_periods() {
  static mpc3::Controller<3, 1> c;
  mpc3::Options<1> o;
  o.horizon = 2;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  for (double ts : {-0.1, 2.5, std::nan(""), 1.0 / 0.0}) {
    mpc3::Options<1> b = o;
    b.control_period = ts;
    CHECK(c.configure(b) == mpc3::Status::kInvalidData);
  }
  mpc3::Options<1> b = o;
  b.applied_control = static_cast<mpc3::AppliedControl>(2);
  CHECK(c.configure(b) == mpc3::Status::kInvalidData);
  b = o, b.control_period = 2;  // the whole horizon is allowed
  CHECK(c.configure(b) == mpc3::Status::kOptimal);
  // Ts = 0 is u(t0) whatever applied_control says
  b = o, b.control_period = 0, b.applied_control = mpc3::AppliedControl::kSampleMean;
  CHECK(c.configure(b) == mpc3::Status::kOptimal);
  const Eigen::Matrix<double, 1, 1> x(1.0), v(0.2), t(0.0);
  const auto r = c.step(x, v, t);
  CHECK_NEAR(r.control(0), c.plan().control(0)(0), 1e-13);
}

}  // namespace

int main() {
  sample_mean_is_the_plans_mean<3>();
  sample_mean_is_the_plans_mean<8>();
  hard_limits();
  no_limit_cycle<3>();
  no_limit_cycle<8>();
  flown_rows();
  flown_cruise<3>();
  flown_cruise<8>();
  speed_limit_takes_over_in_one_change();
  invalid_periods();
  return check::summary("test_sample_period");
}
