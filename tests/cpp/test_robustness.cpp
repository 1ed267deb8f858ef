// Worst inputs (docs/robustness.md): never a wrong optimum. Large finite state errors against small
// hard limits (the magnitude sweep 1e-12 ... 1e300), a nearly infeasible hard set whose multipliers
// diverge (it was reported optimal with the limit broken tenfold), the fallback control after a
// solver failure, and invalid options.
#include <mpc3/controller.hpp>

#include <limits>

#include "check.hpp"
#include "random.hpp"

namespace {

const double inf = std::numeric_limits<double>::infinity();

// Worst violation of the hard limits of options o by the controller's last plan, relative to
// the limit, at its constraint points: the nodes (u and v; under kFlown with the sample mean no v
// within the first period), and unless kNodes the applied control and the velocity at t0 + Ts.
template <int N, int Q>
double hard_violation(const mpc3::Controller<N, Q>& c, const mpc3::Options<Q>& o,
                      const typename mpc3::Controller<N, Q>::Result& r) {
  const mpc3::ChebyshevOperators<N, double> ops;
  const auto& p = c.plan();
  const double h = o.horizon / 2;
  double worst = -inf;
  auto excess = [&](double value, double lo, double hi) {
    const double scale = std::fmax(std::isfinite(lo) ? std::fabs(lo) : 0, std::isfinite(hi) ? std::fabs(hi) : 0);
    return std::fmax(value - hi, lo - value) / scale;
  };
  for (int a = 0; a < Q; ++a) {
    const bool hard_u = o.u_softness(a) == 0, hard_v = o.v_softness(a) == 0;
    const bool flown = o.constraint_points == mpc3::ConstraintPoints::kFlown && o.sample_mean();
    for (int k = 0; k <= N; ++k) {
      const double t = h * (ops.nodes(k) + 1);
      if (hard_u) worst = std::fmax(worst, excess(p.control(t)(a), o.u_min(a), o.u_max(a)));
      // within the first period a hold flies a linear velocity, not the plan's (kFlown)
      if (hard_v && !(flown && t < o.control_period))
        worst = std::fmax(worst, excess(p.velocity(t)(a), o.v_min(a), o.v_max(a)));
    }
    if (o.constraint_points != mpc3::ConstraintPoints::kNodes) {
      if (hard_u) worst = std::fmax(worst, excess(r.control(a), o.u_min(a), o.u_max(a)));
      if (hard_v && o.control_period > 0)
        worst = std::fmax(worst, excess(p.velocity(o.control_period)(a), o.v_min(a), o.v_max(a)));
    }
  }
  return worst;
}

// The lead's report: Controller<8, 1>, horizon 10, Ts = 1, u(t0) applied, hard |u| <= 0.3,
// |v| <= 0.5, from x = 0.6964, v = -0.6775 (1.35 times the speed limit: it cannot be met by the
// first node, 0.076 s away; HiGHS's Phase-1 LP puts the least possible worst violation at 0.144).
// Cold or warm it came back kOptimal with u(t0) = 3.05 after 12 iterations: a tenth hard row was
// let into the 9-dimensional span of the others (pivot 6e-11), the multipliers reached 1e16 and
// the rounding-noise tolerance accepted anything.
void nearly_infeasible_hard_set() {
  static mpc3::Controller<8, 1> c;
  mpc3::Options<1> o;
  o.horizon = 10;
  o.control_period = 1;
  o.applied_control = mpc3::AppliedControl::kStart;
  o.u_min(0) = -0.3, o.u_max(0) = 0.3, o.v_min(0) = -0.5, o.v_max(0) = 0.5;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Matrix<double, 1, 1> x(0.69640234738544338), v(-0.6775004787986032), t(0.0);
  for (int k = 0; k < 3; ++k) {  // cold each time (a failure forgets the warm start)
    const auto r = c.step(x, v, t);
    if (!CHECK(r.status == mpc3::Status::kInfeasible))
      std::printf("    step %d: %s, u = %g\n", k, mpc3::status_name(r.status), r.control(0));
    CHECK(r.control(0) == 0 && r.source == mpc3::ControlSource::kZero);
  }
  // Warm, from the zero-order-hold loop that led there: every step is optimal within the
  // limits or a failure, never a limit broken.
  Eigen::Matrix<double, 1, 1> xs(5.0), vs(0.0);
  int failures = 0;
  for (int k = 0; k < 60; ++k) {
    const auto r = c.step(xs, vs, t);
    if (r.status == mpc3::Status::kOptimal) CHECK(hard_violation(c, o, r) <= 1e-9);
    else ++failures;
    xs(0) += vs(0) + 0.5 * r.control(0);
    vs(0) += r.control(0);
  }
  CHECK(failures > 0);  // the held u(t0) overshoots |v| <= 0.5, which then cannot be met
}

// The cases: large finite errors against small hard limits were kOptimal with the limit
// broken (u = 1.086e-3, 0.0178, 290 for |u| <= 1e-3; u = -9764 for |u| <= 0.01). The solution
// saturates: it is the same vertex for every error that large (checked against HiGHS: u(t0) =
// -9.80558e-4, the LP limit of this QP).
void large_errors_small_limits() {
  static mpc3::Controller<8, 3> c;
  mpc3::Options<3> o;
  o.horizon = 10;
  o.u_min.setConstant(-1e-3), o.u_max.setConstant(1e-3);
  o.v_min.setConstant(-1), o.v_max.setConstant(1), o.v_softness.setConstant(0.1);
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  for (double m : {4e10, 4e12, 4e16, 4e100, 4e300}) {
    const auto r = c.step(Eigen::Vector3d(m, 0, 0), zero, zero);
    if (!CHECK(r.status == mpc3::Status::kOptimal)) std::printf("    x = %g: %s\n", m, mpc3::status_name(r.status));
    CHECK_NEAR(r.control(0), -9.80558075e-4, 1e-12);
    CHECK(hard_violation(c, o, r) <= 1e-9);
  }
  static mpc3::Controller<3, 3> c3;
  mpc3::Options<3> o3;
  o3.horizon = 2;
  o3.u_min.setConstant(-0.01), o3.u_max.setConstant(0.01);
  CHECK(c3.configure(o3) == mpc3::Status::kOptimal);
  const auto r = c3.step(Eigen::Vector3d::Constant(1e20), zero, zero);
  CHECK(r.status == mpc3::Status::kOptimal);
  CHECK(hard_violation(c3, o3, r) <= 1e-9);
  for (int a = 0; a < 3; ++a) CHECK_NEAR(r.control(a), -0.01, 1e-9 * 0.01);
}

// The magnitude sweep: states of size 1e-12 ... 1e300 (random directions) against hard limits,
// for several sizes and limit sets. Whatever the status, a kOptimal plan keeps every hard limit
// in the original units; past saturation, optimal plans agree (the QP's solution is constant
// there). Prints the largest magnitude at which every case still solved.
struct Sweep {
  double largest_all_optimal = 0;  // every magnitude up to this solved
  int optimal = 0, failed = 0, broken = 0;
  double worst = -inf;  // worst relative excess over a hard limit of any optimal plan
};

template <int N, int Q>
void sweep_case(const mpc3::Options<Q>& o, bool moving, std::uint64_t seed, Sweep& s) {
  static mpc3::Controller<N, Q> c;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(seed);
  using Axes = Eigen::Matrix<double, Q, 1>;
  Axes dir, vdir;
  for (int a = 0; a < Q; ++a) dir(a) = rng.uniform(-1, 1), vdir(a) = rng.uniform(-1, 1);
  bool all = true;
  Axes saturated = Axes::Zero();
  bool have_saturated = false;
  for (int e = -12; e <= 300; e += 4) {
    const double m = std::pow(10.0, e);
    const Axes x = m * dir, v = moving ? Axes(m * vdir) : Axes::Zero();
    for (int warm = 0; warm < 2; ++warm) {
      if (!warm) c.reset();
      const auto r = c.step(x, v, Axes::Zero());
      CHECK(r.status != mpc3::Status::kInvalidData);
      if (r.status != mpc3::Status::kOptimal) {
        ++s.failed;
        all = false;
        CHECK(r.control.isZero());
        continue;
      }
      ++s.optimal;
      const double viol = hard_violation(c, o, r);
      s.worst = std::fmax(s.worst, viol);
      if (!CHECK(viol <= 1e-9)) {
        ++s.broken;
        std::printf("    n=%d q=%d |x| = 1e%d: a hard limit broken by %.3g of it\n", N, Q, e, viol);
      }
      if (!moving && e >= 20) {  // saturated: the same control for every larger error, to the
        // certificate's tolerance (1e-9 of the limit) each
        if (have_saturated) CHECK((r.control - saturated).cwiseAbs().maxCoeff() <= 2e-9 * 1e-3);
        saturated = r.control;
        have_saturated = true;
      }
    }
    if (all) s.largest_all_optimal = m;
  }
}

template <int N, int Q>
void sweep_size(Sweep& total) {
  mpc3::Options<Q> hard_u, hard_uv, soft_v;
  for (mpc3::Options<Q>* o : {&hard_u, &hard_uv, &soft_v}) {
    o->horizon = 10;
    o->u_min.setConstant(-1e-3), o->u_max.setConstant(1e-3);
  }
  hard_uv.v_min.setConstant(-0.5), hard_uv.v_max.setConstant(0.5);
  soft_v.v_min.setConstant(-1), soft_v.v_max.setConstant(1), soft_v.v_softness.setConstant(0.1);
  soft_v.control_period = 1;
  Sweep s[4];
  sweep_case<N, Q>(hard_u, false, 11, s[0]);
  sweep_case<N, Q>(hard_uv, false, 12, s[1]);
  sweep_case<N, Q>(soft_v, false, 13, s[2]);
  sweep_case<N, Q>(soft_v, true, 14, s[3]);  // velocity as large as the position error
  const char* names[4] = {"hard u", "hard u, v", "hard u, soft v", "soft v, moving"};
  for (int i = 0; i < 4; ++i) {
    std::printf("sweep n=%d q=%d %-15s: solved up to |x| = %.0e, %d optimal, %d failures, "
                "worst excess %+.1e\n", N, Q, names[i], s[i].largest_all_optimal, s[i].optimal,
                s[i].failed, s[i].worst);
    total.optimal += s[i].optimal, total.failed += s[i].failed, total.broken += s[i].broken;
  }
  // Position errors saturate the hard limits: the certificate's refinement makes them exact at
  // any size (before it they broke the limit from 1e10 on; without its repeated passes they
  // failed from 1e28 on). Speeds as large need the soft rows' slack as large and solve to 1e12.
  // Where the certificate gives up past 1e12 depends on the rounding (a failure reported, never
  // a limit broken): on the host the soft |v| with the sampled-velocity row (control_period = 1,
  // nearly parallel to the first node's row) fails at 1e16 alone; on the M7, whose fused
  // multiply-adds round differently, hard u and v at n = 8 fail from 1e16 on. 1e12 m or m/s is
  // past any physical state.
  CHECK(s[0].largest_all_optimal >= 1e300);
  for (int i = 1; i < 4; ++i) CHECK(s[i].largest_all_optimal >= 1e12);
}

void magnitude_sweep() {
  Sweep total;
  sweep_size<3, 1>(total);
  sweep_size<3, 3>(total);
  sweep_size<8, 3>(total);
  sweep_size<8, 6>(total);
  std::printf("sweep: %d optimal, %d failures, %d optimal with a hard limit broken\n", total.optimal,
              total.failed, total.broken);
  CHECK(total.broken == 0);
}

// A hard limit of exactly 0 (u_min = u_max = 0) has no size for a relative tolerance: the
// certificate polishes its rows until their values are within the rounding of subnormal
// arithmetic. At every magnitude 1e-300 ... 1e300 the step solves and u = 0 to that rounding
// (a few denorm_min times the scaling 2^e: below 1e-20 at 1e300). Without an absolute floor most
// magnitudes failed; with min_normal as the floor u reached 1.3e-20, and the same floor broke
// the 1e-3 limits of the sweep above at 1e300.
void zero_limit_at_every_magnitude() {
  static mpc3::Controller<3, 1> c;
  mpc3::Options<1> o;
  o.horizon = 10;
  o.u_min(0) = 0, o.u_max(0) = 0;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  int optimal = 0;
  double worst = 0;
  for (int e = -300; e <= 300; e += 4)
    for (double sign : {1.0, -0.7}) {
      const double m = sign * std::pow(10.0, e);
      const auto r = c.step(Eigen::Matrix<double, 1, 1>(m), Eigen::Matrix<double, 1, 1>(0.3 * m),
                            Eigen::Matrix<double, 1, 1>(0.0));
      if (!CHECK(r.status == mpc3::Status::kOptimal)) std::printf("    x = %g: %s\n", m, mpc3::status_name(r.status));
      if (r.status != mpc3::Status::kOptimal) continue;
      ++optimal;
      worst = std::fmax(worst, std::fabs(r.control(0)));
    }
  std::printf("zero limit: %d optimal, worst |u| %.2g\n", optimal, worst);
  CHECK(worst <= 1e-20);
}

// Every axis coasting (hard u_min = u_max = 0) while the soft velocity limit is broken: the
// control rows pin alpha = 0 and the slack takes the velocity rows. Along a loop of random
// states from 1e-4 to 10 times the limits' scale every step is optimal and the plan is the coast
// (u = 0 to the rounding of subnormal arithmetic). The certificate's refinement had also
// corrected the velocity row's rounding-level residual each pass, and that correction kept the
// pinned axis's rows at 4e-28 against their tolerance of 3e-322: 83 of these 2,400 steps ended in
// kNumericalFailure. With that mended alone, 16 still did: rows pinned at 61 denorm_min, beyond
// tolerance()'s floor but within the rounding of subnormal products.
void coasting_with_a_soft_limit_in_use() {
  static mpc3::Controller<3, 3> c;
  mpc3::Options<3> o;
  o.horizon = 10;
  o.control_period = 0.5;
  o.u_min.setZero(), o.u_max.setZero();
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(96);
  Eigen::Vector3d x, v;
  const Eigen::Vector3d target = Eigen::Vector3d::Zero();
  int optimal = 0, slack_used = 0;
  double worst = 0;
  for (int t = 0; t < 2400; ++t) {
    if (t % 8 == 0) {
      const double m = std::pow(10.0, -4 + 5 * rng.uniform());
      for (int a = 0; a < 3; ++a) x(a) = m * rng.normal(), v(a) = 0.02 * m * rng.normal();
    }
    const auto r = c.step(x, v, target);
    if (r.status == mpc3::Status::kOptimal) {
      ++optimal;
      worst = std::fmax(worst, r.control.cwiseAbs().maxCoeff());
      slack_used += c.plan().slack > 0 ? 1 : 0;
    }
    x += 0.5 * v;  // the coast
  }
  std::printf("coasting: %d of 2400 steps optimal (%d with the slack in use), worst |u| %.2g\n", optimal,
              slack_used, worst);
  CHECK(optimal == 2400);
  CHECK(slack_used > 500);  // the soft limit was in use, not only the control rows
  CHECK(worst <= 1e-300);
}

// Options::fallback: on a solver failure the last plan continued (its mean control over the
// current period, k Ts after the plan), clamped to the control limits, until the horizon is used
// up; then zero. The age counts the failed steps; a success resets it.
void fallback_previous_plan() {
  static mpc3::Controller<3, 1> c;
  mpc3::Options<1> o;
  o.horizon = 4;
  o.control_period = 1;
  o.u_min(0) = -0.3, o.u_max(0) = 0.3, o.v_min(0) = -0.5, o.v_max(0) = 0.5;
  o.fallback = mpc3::Fallback::kPreviousPlan;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Matrix<double, 1, 1> x(2.0), v(0.1), t(0.0), too_fast(2.0);
  auto r = c.step(x, v, t);
  CHECK(r.status == mpc3::Status::kOptimal && r.source == mpc3::ControlSource::kPlan && r.plan_age == 0);
  const auto plan = c.plan();
  for (int k = 1; k <= 4; ++k) {
    r = c.step(x, too_fast, t);  // |v| = 2 cannot be brought under 0.5 by the first node
    CHECK(r.status == mpc3::Status::kInfeasible);
    CHECK(r.plan_age == k);
    if (k + 1 <= 4) {  // [k, k + 1] inside the 4 s horizon
      const double mean = (plan.velocity(k + 1)(0) - plan.velocity(k)(0)) / 1.0;
      CHECK(r.source == mpc3::ControlSource::kPreviousPlan);
      CHECK_NEAR(r.control(0), std::fmin(0.3, std::fmax(-0.3, mean)), 1e-15);
    } else {
      CHECK(r.source == mpc3::ControlSource::kZero && r.control(0) == 0);
    }
    CHECK(c.plan().alpha == plan.alpha);  // the plan is kept
  }
  r = c.step(x, v, t);
  CHECK(r.status == mpc3::Status::kOptimal && r.source == mpc3::ControlSource::kPlan && r.plan_age == 0);
  // The default is zero; invalid data is zero and does not age the plan.
  o.fallback = mpc3::Fallback::kZero;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  CHECK(c.step(x, v, t).status == mpc3::Status::kOptimal);
  r = c.step(x, too_fast, t);
  CHECK(r.status == mpc3::Status::kInfeasible && r.control(0) == 0);
  CHECK(r.source == mpc3::ControlSource::kZero && r.plan_age == 1);
  r = c.step(Eigen::Matrix<double, 1, 1>(std::nan("")), v, t);
  CHECK(r.status == mpc3::Status::kInvalidData && r.control(0) == 0);
  r = c.step(x, too_fast, t);
  CHECK(r.plan_age == 2);
  // The previous plan needs a control period to shift it by.
  o.fallback = mpc3::Fallback::kPreviousPlan;
  o.control_period = 0;
  CHECK(c.configure(o) == mpc3::Status::kInvalidData);
  o.control_period = 1;
  o.fallback = static_cast<mpc3::Fallback>(2);
  CHECK(c.configure(o) == mpc3::Status::kInvalidData);
}

// With u(t0) applied the fallback is the plan's control at k Ts, clamped.
void fallback_start_control() {
  static mpc3::Controller<3, 1> c;
  mpc3::Options<1> o;
  o.horizon = 4;
  o.control_period = 0.5;
  o.applied_control = mpc3::AppliedControl::kStart;
  o.u_min(0) = -0.3, o.u_max(0) = 0.3, o.v_min(0) = -0.5, o.v_max(0) = 0.5;
  o.fallback = mpc3::Fallback::kPreviousPlan;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Matrix<double, 1, 1> x(-3.0), v(0.0), t(0.0), too_fast(-2.0);
  CHECK(c.step(x, v, t).status == mpc3::Status::kOptimal);
  const auto plan = c.plan();
  for (int k = 1; k <= 3; ++k) {
    const auto r = c.step(x, too_fast, t);
    CHECK(r.status == mpc3::Status::kInfeasible && r.source == mpc3::ControlSource::kPreviousPlan);
    CHECK_NEAR(r.control(0), std::fmin(0.3, std::fmax(-0.3, plan.control(0.5 * k)(0))), 1e-15);
  }
}

// Found by fuzz/fuzz_controller.
// A speed of 2.6e9 against a hard |v| <= 1.02 (a soft, unbounded u can brake it): the velocity
// rows' bounds are v_max - v0, and a tolerance relative to them (1e-9 of 2.6e9) accepted a plan
// 1.44 m/s over the limit. Rows are now checked relative to the limit itself plus the rounding
// of the shift.
void fuzz_large_speed_hard_velocity_limit() {
  static mpc3::Controller<3, 1> c;
  mpc3::Options<1> o;
  o.horizon = 0.500103;
  o.control_weight(0) = 0, o.position_weight(0) = 3.98437, o.velocity_weight(0) = 0;
  o.u_min(0) = -0.190392, o.u_max(0) = 0.190392, o.u_softness(0) = 0.999987;
  o.v_min(0) = -1.02, o.v_max(0) = 1.02;
  o.quadrature = mpc3::Quadrature::kFejer;
  o.constraint_points = mpc3::ConstraintPoints::kNodes;
  o.applied_control = mpc3::AppliedControl::kStart;
  o.control_period = 0.500103;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const auto r = c.step(Eigen::Matrix<double, 1, 1>(2.62353e10), Eigen::Matrix<double, 1, 1>(2.60295e9),
                        Eigen::Matrix<double, 1, 1>(-2.40488e10));
  if (r.status == mpc3::Status::kOptimal) {
    const mpc3::ChebyshevOperators<3, double> ops;
    // within the limit plus the rounding of v0 + (v - v0) with terms of 1e10 (6e-4 here)
    const double rounding = 64 * 2.2e-16 * (2.60295e9 + c.plan().alpha.cwiseAbs().sum() / (o.horizon / 2));
    for (int k = 0; k <= 3; ++k) {
      const double v = c.plan().velocity(o.horizon / 2 * (ops.nodes(k) + 1))(0);
      if (!CHECK(std::fabs(v) <= 1.02 + rounding)) std::printf("    v = %.17g (rounding %g)\n", v, rounding);
    }
  }
}

// Every limit soft (always feasible), almost no cost (Wv = 5.6e-9), a full and ill-conditioned
// working set: its dual ray, only as accurate as that conditioning, had no negative entry, and
// the step was kInfeasible. Infeasibility now also needs the ray's combination of the rows to
// vanish as a vector (a combination of soft rows never does).
void fuzz_all_soft_is_never_infeasible() {
  static mpc3::Controller<3, 1> c;
  mpc3::Options<1> o;
  o.horizon = 0.50000039581209421;
  o.control_weight(0) = 0, o.position_weight(0) = 0, o.velocity_weight(0) = 5.5879354476928711e-09;
  o.u_min(0) = -1.0060744553245604, o.u_max(0) = 1.0060744553245604, o.u_softness(0) = 0.99999999976716936;
  o.v_min(0) = -1.0001373270060867e-11, o.v_max(0) = 1.0001373270060867e-11, o.v_softness(0) = 0.18039215682074428;
  o.quadrature = mpc3::Quadrature::kFejer;
  o.units = mpc3::Units::kTau;
  o.control_period = 0.50000036600974829;
  o.warm_start = false;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const auto r = c.step(Eigen::Matrix<double, 1, 1>(2.9999084458686411), Eigen::Matrix<double, 1, 1>(0.29999999986030162),
                        Eigen::Matrix<double, 1, 1>(2.9999996772967279));
  CHECK(r.status != mpc3::Status::kInfeasible);
}

// A speed of 1.4e105 against hard |u| <= 0.011 (no control weight, kTau units, the sample
// mean applied): every node's u row is in the working set, and row 0's transformed terms cancel
// 5e6-fold (its product's rounding, 4.6e-8 of its bound, was the whole tolerance), so the
// certificate stopped polishing with u(node 0) 1.2e-8 of the limit over it and reported kOptimal.
// The active rows are now polished on to their own tolerance while a pass still halves the
// residual.
void fuzz_cancelling_row_polished_to_its_limit() {
  static mpc3::Controller<8, 2> c;
  mpc3::Options<2> o;
  o.horizon = 15.869873046875;
  o.quadrature = mpc3::Quadrature::kFejer;
  o.units = mpc3::Units::kTau;
  o.constraint_points = mpc3::ConstraintPoints::kNodes;
  o.applied_control = mpc3::AppliedControl::kSampleMean;
  o.control_period = 13.069307212030594;
  o.warm_start = false;
  o.control_weight << 0, 1.0509822992607951;
  o.position_weight << 1.046930137090385, 0.98699951171875;
  o.velocity_weight << 0, 0;
  o.u_min << -0.011037597423419357, 3.3646702838595953e-06;
  o.u_max << 0.011037597423419357, 3.3646702838595953e-06;
  o.v_min << -1.0199999997671694, -0.5296507351845503;
  o.v_softness << 0, 0.99999999976716936;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector2d x(1.9411762962117791, 1.936873490922153), v(1.3681550850160418e+105, -0.18088235305622219),
      xt(1.9411321235820651, 0.83961384370923042);
  const auto r = c.step(x, v, xt, Eigen::Vector2d::Zero());
  if (r.status == mpc3::Status::kOptimal) {
    const mpc3::ChebyshevOperators<8, double> ops;
    for (int k = 0; k <= 8; ++k) {
      const double u = c.plan().control(o.horizon / 2 * (ops.nodes(k) + 1))(0);
      if (!CHECK(std::fabs(u) <= 0.011037597423419357 * (1 + 1e-9)))
        std::printf("    node %d: u = %.17g\n", k, u);
    }
  }
}

// Axis 0 at a speed of 5.9e261 (soft limits), axis 1 with a hard |u| <= 0.511: scaled by
// 2^-869, axis 0's soft rows sit at their rounding floor (w of 61 against bounds of 1e-263) and
// no pass could improve them, which stopped the polishing while axis 1's u row was still 3.5e-8
// of its limit out: kOptimal with the limit broken. Polishing now goes on while any row improves.
void fuzz_polish_stopped_by_another_axis() {
  static mpc3::Controller<8, 2> c;
  mpc3::Options<2> o;
  o.horizon = 8.3838515933603048;
  o.quadrature = mpc3::Quadrature::kFejer;
  o.constraint_points = mpc3::ConstraintPoints::kNodes;
  o.control_period = 1.801230224125945;
  o.control_weight << 0, 0;
  o.position_weight << 1.9783400911837816, 0.093433831818401814;
  o.velocity_weight << 2.1185653591528535, 0;
  o.u_min << -0.46152455708011986, -0.51117683480493725;
  o.u_max << inf, 0.51117683480493725;
  o.u_softness << 0.35328922537155449, 0;
  o.v_min << -inf, -0.83601174199022354;
  o.v_softness << 0.11042832653038204, 0.11358493426814675;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector2d x(-1.2001235336065292, 0.80494696972891688), v(-5.8662332633975892e+261, -0.12001235336065291),
      xt(0.80494696972891688, -3.3618765850551428e+27), vt(1.5033883608411998e+132, -0.23014837363734841);
  const auto r = c.step(x, v, xt, vt);
  if (r.status == mpc3::Status::kOptimal) {
    const mpc3::ChebyshevOperators<8, double> ops;
    for (int k = 0; k <= 8; ++k) {
      const double u = c.plan().control(o.horizon / 2 * (ops.nodes(k) + 1))(1);
      if (!CHECK(std::fabs(u) <= 0.51117683480493725 * (1 + 1e-9))) std::printf("    node %d: u = %.17g\n", k, u);
    }
  }
}

// Axis 0 with no control or velocity weight and a position weight of 1.9e-9 (H nearly singular)
// under a hard equality u = 1.03e11, soft speed limits of 1e-8; the fuzzer's state was a speed
// of -6.2e27 after a warm start. The certificate held every row in the solver's variables
// w = L' alpha, but alpha = L^-T w lost that accuracy: a node's control was 4.1e-8 of the limit
// off the equality, reported kOptimal. BlockQp::hard_rows_hold now checks the hard rows in the
// original variables before kOptimal. Without it about 1.4 % of these steps break the limit.
void fuzz_ill_conditioned_axis_breaks_limit_in_alpha() {
  static mpc3::Controller<8, 2> c;
  mpc3::Options<2> o;
  o.horizon = 8.3838515840470791;
  o.quadrature = mpc3::Quadrature::kFejer;
  o.control_period = 8.1630971548785798;
  o.applied_control = mpc3::AppliedControl::kSampleMean;
  o.control_weight << 0, 2.9019607836380601;
  o.position_weight << 1.862645149230957e-09, 2.9019607836380601;
  o.velocity_weight << 0, 2.9019607836380601;
  o.u_min << 102587200351.99075, -0.73549019590951503;
  o.u_max << 102587200351.99075, inf;
  o.u_softness << 0, 0;
  o.v_min << -1.0351605582982301e-08, -inf;
  o.v_max << 1.0351605582982301e-08, 0.02146484375;
  o.v_softness << 0.72549019590951502, 0.13281249976716936;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const mpc3::ChebyshevOperators<8, double> ops;
  const double h = o.horizon / 2, eps = std::numeric_limits<double>::epsilon();
  check::Random rng(11);
  int optimal = 0, broken = 0;
  for (int t = 0; t < 3000; ++t) {
    Eigen::Vector2d x, v, xt;
    for (int a = 0; a < 2; ++a) {
      x(a) = rng.uniform(-3, 3), xt(a) = rng.uniform(-3, 3);
      v(a) = (rng.uniform() < 0.5 ? std::pow(10.0, rng.uniform(0, 40)) : 0.3) * rng.uniform(-1, 1);
    }
    const auto r = c.step(x, v, xt);
    if (r.status != mpc3::Status::kOptimal) continue;
    ++optimal;
    const double asum = c.plan().alpha.col(0).cwiseAbs().sum();  // the rounding of evaluating u
    const double allow = 1e-8 * o.u_max(0) + 1e4 * eps * 10 * asum / (h * h);
    for (int k = 0; k <= 8; ++k)
      if (std::fabs(c.plan().control(h * (ops.nodes(k) + 1))(0) - o.u_max(0)) > allow) ++broken;
  }
  CHECK(optimal > 500);  // the sequence reaches the case (about half of its steps solve)
  if (!CHECK(broken == 0)) std::printf("    %d node values off the equality in %d optimal steps\n", broken, optimal);
}

}  // namespace

int main() {
  nearly_infeasible_hard_set();
  large_errors_small_limits();
  magnitude_sweep();
  zero_limit_at_every_magnitude();
  coasting_with_a_soft_limit_in_use();
  fallback_previous_plan();
  fallback_start_control();
  fuzz_large_speed_hard_velocity_limit();
  fuzz_all_soft_is_never_infeasible();
  fuzz_cancelling_row_polished_to_its_limit();
  fuzz_polish_stopped_by_another_axis();
  fuzz_ill_conditioned_axis_breaks_limit_in_alpha();
  return check::summary("test_robustness");
}
