// The Chebyshev controller: the plan obeys the dynamics and the initial conditions, the
// unconstrained optimum is -H^-1 f, hard control limits hold at the applied control with the
// default constraint points, no heap allocation in step(), invalid input changes nothing, warm
// start gives the cold-start answer, float agrees with double, infeasible is reported.
#include <mpc3/controller.hpp>
#include <mpc3/dense_qp.hpp>

#include <Eigen/Cholesky>
#include <limits>

#ifndef MPC3_MALLOC_TRAP  // the M7 build links a malloc trap instead (firmware/qemu)
#include "alloc_counter.hpp"
#endif
#include "check.hpp"
#include "random.hpp"

namespace {

const double inf = std::numeric_limits<double>::infinity();

template <int N, int Q>
void unconstrained_plan_is_exact(mpc3::Quadrature quad, mpc3::Units units) {
  static mpc3::Controller<N, Q> c;
  mpc3::Options<Q> o;
  o.horizon = 3.7;
  o.quadrature = quad;
  o.units = units;
  for (int a = 0; a < Q; ++a) {
    o.control_weight(a) = 0.5 + a;
    o.position_weight(a) = 2.0 / (1 + a);
    o.velocity_weight(a) = 0.3 * a;
  }
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(N * 10 + Q);
  constexpr int nv = mpc3::Controller<N, Q>::kVariables;
  constexpr int nr = mpc3::Controller<N, Q>::kMaxRows;  // room for the slack row
  for (int t = 0; t < 20; ++t) {
    Eigen::Matrix<double, Q, 1> x, v, xt, vt;
    for (int a = 0; a < Q; ++a) x(a) = rng.normal(), v(a) = rng.normal(), xt(a) = rng.normal(), vt(a) = 0.1 * rng.normal();
    const auto r = c.step(x, v, xt, vt);
    CHECK(r.status == mpc3::Status::kOptimal);
    const auto& p = c.plan();
    // initial conditions and x'' = u, by an independent quadrature of the planned control
    const Eigen::Matrix<double, Q, 1> x0 = p.position(0), v0 = p.velocity(0), u0 = p.control(0);
    for (int a = 0; a < Q; ++a) {
      CHECK_NEAR(x0(a), x(a), 1e-12 * (1 + std::fabs(x(a))));
      CHECK_NEAR(v0(a), v(a), 1e-12 * (1 + std::fabs(v(a))));
      CHECK_NEAR(r.control(a), u0(a), 1e-12 * (1 + std::fabs(u0(a))));
      for (double tt : {0.3, 1.9, 3.7}) {
        const double dv = check::integrate([&](double s) { return p.control(s)(a); }, 0, tt);
        const double dx = check::integrate([&](double s) { return p.velocity(s)(a); }, 0, tt);
        CHECK_NEAR(p.velocity(tt)(a) - v(a), dv, 1e-12 * (1 + std::fabs(dv)));
        CHECK_NEAR(p.position(tt)(a) - x(a), dx, 1e-12 * (1 + std::fabs(dx)));
      }
    }
    // the solution equals -H^-1 f of the assembled QP
    static double H[nv * nv], f[nv], A[nr * nv], lo[nr], hi[nr], c0;
    c.assemble(x, v, xt, vt, H, f, A, lo, hi, &c0);
    const Eigen::Map<const Eigen::Matrix<double, nv, nv, Eigen::RowMajor>> Hm(H);
    const Eigen::Map<const Eigen::Matrix<double, nv, 1>> fm(f);
    const Eigen::Matrix<double, nv, 1> sol = -Hm.llt().solve(fm);
    double err = 0, scale = 1;
    for (int a = 0; a < Q; ++a)
      for (int j = 0; j <= N; ++j) {
        err = std::fmax(err, std::fabs(sol(a * (N + 1) + j) - p.alpha(j, a)));
        scale = std::fmax(scale, std::fabs(sol(a * (N + 1) + j)));
      }
    CHECK(err <= 1e-10 * scale);
    CHECK_NEAR(c.plan_cost(), 0.5 * sol.dot(Hm * sol) + fm.dot(sol) + c0, 1e-9 * (1 + std::fabs(c0)));
  }
}

// Worst |u(t)| / u_max - 1 over the plan on a fine grid and at t0, over random large errors.
template <int N>
void hard_limit(mpc3::ConstraintPoints points, double& at_start, double& between) {
  static mpc3::Controller<N, 1> c;
  mpc3::Options<1> o;
  o.horizon = 10;
  o.u_min(0) = -0.3, o.u_max(0) = 0.3;
  o.constraint_points = points;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(7);
  at_start = between = -1;
  for (int t = 0; t < 300; ++t) {
    Eigen::Matrix<double, 1, 1> x(rng.normal() * 5), v(rng.normal()), xt(0.0);
    const auto r = c.step(x, v, xt);
    CHECK(r.status == mpc3::Status::kOptimal);
    at_start = std::fmax(at_start, std::fabs(r.control(0)) / 0.3 - 1);
    for (int k = 0; k <= 2000; ++k)
      between = std::fmax(between, std::fabs(c.plan().control(10.0 * k / 2000)(0)) / 0.3 - 1);
  }
}

void hard_limits() {
  double s0, b0, s1, b1;
  hard_limit<3>(mpc3::ConstraintPoints::kNodesAndStart, s0, b0);
  hard_limit<3>(mpc3::ConstraintPoints::kNodes, s1, b1);
  std::printf("n=3 hard |u| <= 0.3: worst relative violation at t0 / between points:\n"
              "  nodes + start: %+.3e / %+.3e\n  nodes only:    %+.3e / %+.3e\n", s0, b0, s1, b1);
  CHECK(s0 <= 1e-9);  // the applied control never exceeds a hard limit
  CHECK(s1 > 1e-3);   // the paper's node-only set lets it through (this is why it is not default)
  hard_limit<8>(mpc3::ConstraintPoints::kNodesAndStart, s0, b0);
  hard_limit<8>(mpc3::ConstraintPoints::kNodes, s1, b1);
  std::printf("n=8: nodes + start: %+.3e / %+.3e, nodes only: %+.3e / %+.3e\n", s0, b0, s1, b1);
  CHECK(s0 <= 1e-9);
}

using C33 = mpc3::Controller<3, 3>;
C33 warm, cold, counted;

// Horizon 10 s and the docking limits (|u| <= 0.01 soft 0.01, |v| <= 0.02 soft 0.1), no period.
template <int Q = 3>
mpc3::Options<Q> docking_options() {
  mpc3::Options<Q> o;
  o.horizon = 10;
  o.u_min.setConstant(-0.01), o.u_max.setConstant(0.01), o.u_softness.setConstant(0.01);
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  return o;
}

// A closed loop on the double integrator: returns the largest warm/cold control difference.
void closed_loop_warm_equals_cold_and_no_heap() {
  mpc3::Options<3> o = docking_options();
  CHECK(warm.configure(o) == mpc3::Status::kOptimal);
  o.warm_start = false;
  CHECK(cold.configure(o) == mpc3::Status::kOptimal);
  Eigen::Vector3d x(1.0, -0.6, 0.3), v(0, 0.01, 0), target(0, 0, 0);
  check::Random rng(11);
  double worst = 0;
  int warm_iterations = 0, cold_iterations = 0;
#ifndef MPC3_MALLOC_TRAP
  alloc_counter::count() = 0;
#endif
  for (int k = 0; k < 400; ++k) {
#ifndef MPC3_MALLOC_TRAP
    alloc_counter::on() = true;
#endif
    const auto rw = warm.step(x, v, target);
    const auto rc = cold.step(x, v, target);
#ifndef MPC3_MALLOC_TRAP
    alloc_counter::on() = false;
#endif
    CHECK(rw.status == mpc3::Status::kOptimal && rc.status == mpc3::Status::kOptimal);
    worst = std::fmax(worst, (rw.control - rc.control).cwiseAbs().maxCoeff());
    warm_iterations += rw.iterations, cold_iterations += rc.iterations;
    const double ts = 0.5;
    x += ts * v + 0.5 * ts * ts * rw.control;
    v += ts * rw.control;
    for (int a = 0; a < 3; ++a) v(a) += 1e-4 * rng.normal();
    if (k == 200) target << 0.5, 0.5, -0.5;
  }
  std::printf("closed loop 400 steps: warm %d iterations, cold %d; worst control difference %.2e\n",
              warm_iterations, cold_iterations, worst);
  CHECK(worst < 1e-9);
  CHECK(warm_iterations < cold_iterations);
#ifndef MPC3_MALLOC_TRAP
  CHECK(alloc_counter::count() == 0);
  // the counter itself works
  alloc_counter::on() = true;
  void* volatile p = std::malloc(16);  // volatile: the compiler may not drop the pair
  alloc_counter::on() = false;
  std::free(p);
  CHECK(alloc_counter::count() == 1);
#endif
  CHECK((x - target).norm() < 0.05);  // and the loop converged
}

void invalid_input_changes_nothing() {
  mpc3::Options<3> o = docking_options();
  CHECK(counted.configure(o) == mpc3::Status::kOptimal);
  Eigen::Vector3d x(1, 2, 3), v(0, 0, 0), t(0, 0, 0);
  const auto r1 = counted.step(x, v, t);
  const auto alpha = counted.plan().alpha;
  Eigen::Vector3d bad = x;
  bad(1) = std::nan("");
  CHECK(counted.step(bad, v, t).status == mpc3::Status::kInvalidData);
  bad(1) = inf;
  CHECK(counted.step(x, bad, t).status == mpc3::Status::kInvalidData);
  // every argument, either infinity and NaN; and a position error that overflows, or that is NaN
  // from two infinities of one sign (BlockQp checks only the error, the velocities and the
  // target velocity: these say that is enough)
  for (double x_bad : {inf, -inf, std::nan("")})
    for (int arg = 0; arg < 4; ++arg) {
      Eigen::Vector3d in[4] = {x, v, t, v};
      in[arg](arg % 3) = x_bad;
      CHECK(counted.step(in[0], in[1], in[2], in[3]).status == mpc3::Status::kInvalidData);
    }
  const Eigen::Vector3d huge(0, 1e308, 0), infinite(0, inf, 0);
  CHECK(counted.step(huge, v, -huge).status == mpc3::Status::kInvalidData);
  CHECK(counted.step(infinite, v, infinite).status == mpc3::Status::kInvalidData);
  CHECK(counted.plan().alpha == alpha);
  mpc3::Options<3> b = o;
  b.horizon = -1;
  CHECK(counted.configure(b) == mpc3::Status::kInvalidData);
  b = o, b.u_min(2) = 1, b.u_max(2) = 0;
  CHECK(counted.configure(b) == mpc3::Status::kInvalidData);
  b = o, b.control_weight(0) = -1;
  CHECK(counted.configure(b) == mpc3::Status::kInvalidData);
  b = o, b.slack_weight = 0;
  CHECK(counted.configure(b) == mpc3::Status::kInvalidData);
  for (double mu : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    b = o, b.slack_linear_weight = mu;
    CHECK(counted.configure(b) == mpc3::Status::kInvalidData);
  }
  b = o, b.control_weight.setZero(), b.position_weight.setZero(), b.velocity_weight.setZero();
  CHECK(counted.configure(b) == mpc3::Status::kInvalidData);  // cost not strictly convex
  CHECK(counted.options().horizon == o.horizon);
  const auto r2 = counted.step(x, v, t);  // same answer, from the same warm start
  CHECK(r2.status == mpc3::Status::kOptimal);
  CHECK((r2.control - r1.control).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(r2.iterations == 0);
}

void infeasible_is_reported_and_recovered() {
  mpc3::Options<1> o;
  o.horizon = 10;
  o.u_min(0) = -0.01, o.u_max(0) = 0.01, o.v_min(0) = -0.02, o.v_max(0) = 0.02;  // hard
  static mpc3::Controller<3, 1> c;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  Eigen::Matrix<double, 1, 1> x(1.0), fast(1.0), slow(0.0), t(0.0);
  CHECK(c.step(x, slow, t).status == mpc3::Status::kOptimal);
  const auto r = c.step(x, fast, t);  // 1 m/s cannot fall to 0.02 m/s by the first node
  CHECK(r.status == mpc3::Status::kInfeasible);
  CHECK(r.control(0) == 0);
  CHECK(c.step(x, slow, t).status == mpc3::Status::kOptimal);
  o.v_softness(0) = 0.1;  // soft velocity limit: feasible again, with a positive slack
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  CHECK(c.step(x, fast, t).status == mpc3::Status::kOptimal);
  CHECK(c.plan().slack > 0);
}

void float_agrees_with_double() {
  static mpc3::Controller<3, 3, float> cf;
  mpc3::Options<3, float> of;
  const mpc3::Options<3> od = docking_options();
  of.horizon = float(od.horizon);
  of.u_min = od.u_min.cast<float>(), of.u_max = od.u_max.cast<float>();
  of.v_min = od.v_min.cast<float>(), of.v_max = od.v_max.cast<float>();
  of.u_softness = od.u_softness.cast<float>(), of.v_softness = od.v_softness.cast<float>();
  CHECK(cf.configure(of) == mpc3::Status::kOptimal);
  CHECK(counted.configure(od) == mpc3::Status::kOptimal);
  check::Random rng(5);
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    Eigen::Vector3d x(rng.normal(), rng.normal(), rng.normal()), v = 0.01 * x, t(0, 0, 0);
    const auto rd = counted.step(x, v, t);
    const auto rf = cf.step(x.cast<float>(), v.cast<float>(), t.cast<float>());
    CHECK(rd.status == mpc3::Status::kOptimal && rf.status == mpc3::Status::kOptimal);
    worst = std::fmax(worst, (rd.control - rf.control.cast<double>()).cwiseAbs().maxCoeff() / 0.01);
  }
  std::printf("float vs double, n=3 q=3: worst control difference %.2e of the limit\n", worst);
  // float's feasibility tolerance is 2e-5 (1 + |bound|), i.e. 2e-3 of a 0.01 limit
  CHECK(worst < 1e-2);
}

// IdenticalAxes stores the axis problem once; its steps are the per-axis controller's to the bit
// (same status, iterations, control and plan) over a closed loop with a target jump, a hard and
// an exact-penalty configuration, and limits refreshed every step. Axes that differ are refused
// and change nothing. (sizeof: the axis data of two of the three axes is gone.)
using C33Same = mpc3::Controller<3, 3, double, 0, true>;
static_assert(sizeof(C33Same) + 1500 < sizeof(C33), "IdenticalAxes stores the axis problem once");
C33 per_axis;
C33Same same;

void identical_axes_step_as_per_axis() {
  mpc3::Options<3> hard = docking_options();
  hard.u_softness.setZero();
  hard.control_period = 1;
  mpc3::Options<3> penalty = docking_options();
  penalty.slack_linear_weight = 10;
  for (const mpc3::Options<3>& o : {docking_options(), hard, penalty}) {
    CHECK(per_axis.configure(o) == mpc3::Status::kOptimal && same.configure(o) == mpc3::Status::kOptimal);
    Eigen::Vector3d x(1.0, -0.6, 0.3), v(0, 0.01, 0), target(0, 0, 0);
    check::Random rng(5);
    int differ = 0, iterations = 0;
    for (int k = 0; k < 300; ++k) {
      if (k % 3 == 0) {  // a speed limit that shrinks near the target, the same on every axis
        const double vmax = 0.005 + 0.02 * std::fmin(1.0, (x - target).norm());
        const Eigen::Vector3d lim = Eigen::Vector3d::Constant(vmax);
        CHECK(per_axis.set_limits(o.u_min, o.u_max, -lim, lim) == mpc3::Status::kOptimal);
        CHECK(same.set_limits(o.u_min, o.u_max, -lim, lim) == mpc3::Status::kOptimal);
      }
      const auto rp = per_axis.step(x, v, target);
      const auto rs = same.step(x, v, target);
      differ += !(rp.status == rs.status && rp.iterations == rs.iterations && rp.control == rs.control &&
                  per_axis.plan().alpha == same.plan().alpha && per_axis.plan().slack == same.plan().slack);
      iterations += rp.iterations;
      x += 0.5 * v + 0.125 * rp.control;
      v += 0.5 * rp.control;
      for (int a = 0; a < 3; ++a) v(a) += 1e-4 * rng.normal();
      if (k == 150) target << 0.5, 0.5, -0.5;
    }
    if (!CHECK(differ == 0)) std::printf("    %d of 300 steps differ\n", differ);
    CHECK(iterations > 0);  // the limits were active
  }
  // axes that differ: refused, nothing changed (the next step is still the per-axis one's)
  mpc3::Options<3> uneven = docking_options();
  uneven.position_weight(2) = 2;
  CHECK(same.configure(uneven) == mpc3::Status::kInvalidData);
  CHECK(same.options().position_weight(2) == 1);
  CHECK(per_axis.configure(uneven) == mpc3::Status::kOptimal);  // without the promise: fine
  const mpc3::Options<3> o = docking_options();
  CHECK(per_axis.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector3d u = o.u_max, v_uneven(0.02, 0.02, 0.03);
  const Eigen::Vector3d v_before = same.options().v_max;  // the loop's last set_limits
  CHECK(same.set_limits(-u, u, -v_uneven, v_uneven) == mpc3::Status::kInvalidData);
  CHECK(same.options().v_max == v_before);
  CHECK(same.configure(o) == mpc3::Status::kOptimal);
  const Eigen::Vector3d x(0.3, 0.2, -0.1), vel(0.01, 0, 0), t(0, 0, 0);
  const auto rp = per_axis.step(x, vel, t), rs = same.step(x, vel, t);
  CHECK(rp.status == mpc3::Status::kOptimal && rp.control == rs.control && rp.iterations == rs.iterations);
  // states from tiny to huge (the scaled solve): the same outcome to the bit
  for (double m : {1e-300, 1e-12, 1e6, 1e150, 1e300}) {
    const Eigen::Vector3d xm = m * x, vm = m * vel;
    const auto a = per_axis.step(xm, vm, t), b = same.step(xm, vm, t);
    CHECK(a.status == b.status && a.control == b.control && a.iterations == b.iterations);
  }
}

}  // namespace

// A target that moves along keeps the warm start: fewer changes than a cold step.
void small_target_move_stays_warm() {
  static mpc3::Controller<3, 3> c, fresh;
  const mpc3::Options<3> o = docking_options();
  CHECK(c.configure(o) == mpc3::Status::kOptimal && fresh.configure(o) == mpc3::Status::kOptimal);
  Eigen::Vector3d x(1.0, -0.6, 0.3), v(0, 0.01, 0), target(0, 0, 0);
  for (int k = 0; k < 20; ++k) {  // on the way to the first target, limits active
    const auto r = c.step(x, v, target);
    x += 0.5 * v + 0.125 * r.control;
    v += 0.5 * r.control;
  }
  target << 1e-3, 0, 0;
  fresh.reset();
  const auto near_cold = fresh.step(x, v, target);
  const auto near = c.step(x, v, target);
  CHECK(near.status == mpc3::Status::kOptimal && near_cold.status == mpc3::Status::kOptimal);
  if (!CHECK(near.iterations < near_cold.iterations))
    std::printf("    small move: %d iterations warm, %d cold\n", near.iterations, near_cold.iterations);
}

// A target that jumps (farther than the chaser is from the old target) starts from the last
// jump's working set, mirrored per axis (Controller::start). On bench/m7's loop (Ts 0.5 s,
// docking limits, a target change to the first transfer's mirror) and then 40 random jumps of
// 0.2 to 2.2 m, stepped beside a twin that is reset before every jump (a cold start): the same
// optima to the certificate's tolerance, far fewer changes. Also: with warm_start = false every
// step is cold (a twin reset before every step, to the bit), and a jump with a NaN target
// changes nothing (a copy steps on to the bit).
template <int N, int Q>
void target_jump_starts_from_the_last_one() {
  using C = mpc3::Controller<N, Q>;
  using Axes = Eigen::Matrix<double, Q, 1>;
  static C c, cold, never, reset_each;
  mpc3::Options<Q> o = docking_options<Q>();
  o.control_period = 0.5;
  CHECK(c.configure(o) == mpc3::Status::kOptimal && cold.configure(o) == mpc3::Status::kOptimal);
  CHECK(reset_each.configure(o) == mpc3::Status::kOptimal);
  o.warm_start = false;
  CHECK(never.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(17);
  const double x0[6] = {1.0, -0.6, 0.3, 0.8, -0.4, 0.5};
  Axes x, v = Axes::Zero(), target = Axes::Zero();
  for (int a = 0; a < Q; ++a) x(a) = x0[a % 6];
  long seeded = 0, reset = 0;
  int seeded_worst = 0, reset_worst = 0, jumps = 0, mirrored = -1;
  double worst_difference = 0;
  for (int k = 0; k < 400 + 40 * 150; ++k) {
    const bool jump = k == 201 || (k > 400 && (k - 400) % 150 == 1);
    if (jump) {
      cold.reset();
      if (k == 401) {  // a NaN target at a jump changes nothing
        static C copy;
        copy = c;
        Axes bad = target;
        bad(0) = std::nan("");
        CHECK(c.step(x, v, bad).status == mpc3::Status::kInvalidData);
        const auto a = c.step(x, v, target), b = copy.step(x, v, target);
        CHECK(a.status == b.status && a.iterations == b.iterations && a.control == b.control);
        c = copy;
      }
    }
    const auto r = c.step(x, v, target), rc = cold.step(x, v, target);
    CHECK(r.status == mpc3::Status::kOptimal && rc.status == mpc3::Status::kOptimal);
    worst_difference = std::fmax(worst_difference, (r.control - rc.control).cwiseAbs().maxCoeff());
    if (k < 300) {  // warm_start = false: every step as after reset()
      reset_each.reset();
      const auto a = never.step(x, v, target), b = reset_each.step(x, v, target);
      CHECK(a.status == b.status && a.iterations == b.iterations && a.control == b.control);
    }
    if (jump) {
      seeded += r.iterations, reset += rc.iterations, ++jumps;
      seeded_worst = std::max(seeded_worst, r.iterations), reset_worst = std::max(reset_worst, rc.iterations);
      if (k == 201) mirrored = r.iterations;
    }
    x += 0.5 * v + 0.125 * r.control;
    v += 0.5 * r.control;
    for (int a = 0; a < Q; ++a) v(a) += 1e-4 * rng.uniform(-1, 1);
    if (k == 200)
      for (int a = 0; a < Q; ++a) target(a) = x0[a % 6] > 0 ? -0.5 : 0.5;  // the mirror of the first
    if (k >= 400 && (k - 400) % 150 == 0)
      for (int a = 0; a < Q; ++a) target(a) = x(a) + rng.uniform(-1, 1) * rng.uniform(0.2, 2.2);
  }
  std::printf("<%d,%d> %d target jumps: active-set changes a jump from the last jump's set %.1f "
              "(worst %d), cold %.1f (worst %d); the mirrored transfer %d; largest control "
              "difference %.1e\n",
              N, Q, jumps, double(seeded) / jumps, seeded_worst, double(reset) / jumps, reset_worst,
              mirrored, worst_difference);
  CHECK(2 * seeded <= reset);
  CHECK(seeded_worst <= reset_worst);
  CHECK(mirrored <= 2);
  CHECK(worst_difference <= 1e-10);
}

// Screening (ActiveSetSolver::block_holds): an axis whose plan provably keeps inside its limits
// is neither multiplied nor scanned. From states deep inside the limits (every axis held) to far
// outside them (none), cold and warm along short closed loops, with soft and with hard limits,
// every plan is the one DenseQp finds for assemble()'s QP (DenseQp has no blocks: it screens
// nothing).
template <int N, int Q>
void screened_plans_are_the_dense_qps() {
  static mpc3::Controller<N, Q> c;
  constexpr int nv = mpc3::Controller<N, Q>::kVariables, nr = mpc3::Controller<N, Q>::kRows;
  static mpc3::DenseQp<nv, 2 * nr> dense;
  static double H[nv * nv], f[nv], A[nr * nv], lo[nr], hi[nr], sol[nv];
  static double A2[2 * nr * nv], lo2[2 * nr], hi2[2 * nr];
  const double kInf = std::numeric_limits<double>::infinity();
  check::Random rng(31 * N + Q);
  double worst = 0;
  int steps = 0;
  for (int hard = 0; hard < 2; ++hard) {
    mpc3::Options<Q> o = docking_options<Q>();
    o.control_period = 0.5;
    if (hard) o.u_softness.setZero(), o.u_max.setConstant(0.05), o.u_min.setConstant(-0.05);
    CHECK(c.configure(o) == mpc3::Status::kOptimal);
    Eigen::Matrix<double, Q, 1> x, v, xt = Eigen::Matrix<double, Q, 1>::Zero();
    for (int t = 0; t < 240; ++t) {
      if (t % 8 == 0) {  // a new state, 1e-4 to 10 times the limits' scale
        const double m = std::pow(10.0, -4 + 5 * rng.uniform());
        for (int a = 0; a < Q; ++a) x(a) = m * rng.normal(), v(a) = 0.02 * m * rng.normal();
      }
      const auto r = c.step(x, v, xt);
      CHECK(r.status == mpc3::Status::kOptimal);
      // assemble's soft row i is two one-sided rows, the slack's column read +-s: C a - s s <= hi,
      // C a + s s >= lo (a hard row stays one, beside a free copy)
      c.assemble(x, v, xt, xt, H, f, A, lo, hi, nullptr);
      for (int i = 0; i < nr; ++i) {
        const bool soft = A[i * nv + nv - 1] != 0;
        for (int side = 0; side < 2; ++side) {
          for (int j = 0; j < nv; ++j) A2[(2 * i + side) * nv + j] = A[i * nv + j];
          if (side) A2[(2 * i + side) * nv + nv - 1] *= -1;
          lo2[2 * i + side] = side ? (soft ? lo[i] : -kInf) : (soft ? -kInf : lo[i]);
          hi2[2 * i + side] = side ? kInf : hi[i];
        }
      }
      CHECK(dense.setup(nv, 2 * nr, H, A2) == mpc3::Status::kOptimal);
      CHECK(dense.solve(f, lo2, hi2, sol) == mpc3::Status::kOptimal);
      double err = 0, scale = 0;
      for (int a = 0; a < Q; ++a)
        for (int j = 0; j <= N; ++j) {
          err = std::fmax(err, std::fabs(sol[a * (N + 1) + j] - c.plan().alpha(j, a)));
          scale = std::fmax(scale, std::fabs(sol[a * (N + 1) + j]));
        }
      worst = std::fmax(worst, err / scale);
      ++steps;
      x += 0.5 * v + 0.125 * r.control;  // the zero-order hold over Ts = 0.5 s
      v += 0.5 * r.control;
    }
  }
  std::printf("screened plans against DenseQp <%d,%d>: worst relative difference %.2e over %d steps\n", N, Q,
              worst, steps);
  CHECK(worst <= 1e-7);
}

int main() {
  // Sizes this file instantiates anyway (each new size costs about 25 s of make test's CPU
  // over its three builds); the C API's grid, which pytest steps, has the others.
  unconstrained_plan_is_exact<3, 1>(mpc3::Quadrature::kExact, mpc3::Units::kPhysical);
  unconstrained_plan_is_exact<3, 3>(mpc3::Quadrature::kFejer, mpc3::Units::kTau);
  unconstrained_plan_is_exact<8, 6>(mpc3::Quadrature::kExact, mpc3::Units::kTau);
  unconstrained_plan_is_exact<8, 1>(mpc3::Quadrature::kFejer, mpc3::Units::kPhysical);
  hard_limits();
  closed_loop_warm_equals_cold_and_no_heap();
  invalid_input_changes_nothing();
  infeasible_is_reported_and_recovered();
  float_agrees_with_double();
  small_target_move_stays_warm();
  target_jump_starts_from_the_last_one<3, 3>();
  target_jump_starts_from_the_last_one<8, 6>();
  identical_axes_step_as_per_axis();
  screened_plans_are_the_dense_qps<3, 3>();
  screened_plans_are_the_dense_qps<8, 6>();
  return check::summary("test_controller");
}
