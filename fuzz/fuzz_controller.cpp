// libFuzzer target: the controller step (BlockQp over ActiveSetSolver, keep-out rows, fallback).
// From the bytes: a size (Controller<3,1>, <3,3>, <8,2>, or <3,3> with keep-out rows), options of
// every kind (limits hard or soft, of any size, infinite; weights, units, points, control period,
// fallback, iteration cap; now and then invalid), then up to six steps from states of any
// magnitude, some with NaN or infinity. Properties:
//  * kOptimal keeps every hard limit at the constraint points in the original units (the plan
//    evaluated at the nodes, the applied control, the velocity at t0 + Ts), to 1e-8 of the limit
//    plus the rounding of the plan's evaluation;
//  * kInfeasible (without keep-out rows) is confirmed by a Phase-1 LP on the assembled QP;
//  * a failure returns the fallback: zero, or the previous plan continued within [u_min, u_max];
//  * invalid options or states return kInvalidData and change nothing (a copy of the controller
//    from before them gives bitwise the same next step);
//  * at most max_iterations active-set changes per solve;
//  * Controller<3,3> with identical axes (IdenticalAxes = true) steps as the per-axis layout to
//    the bit, on the options with axis 0's fields copied to every axis (no bytes of their own).
#include <mpc3/controller.hpp>

#include <initializer_list>

#include "fuzz_support.hpp"

namespace {

const double inf = std::numeric_limits<double>::infinity();

template <int Q>
mpc3::Options<Q> options(fuzz::Input& in) {
  mpc3::Options<Q> o;
  o.horizon = in.chance(16) ? in.real(-6, 6, true) : 0.5 + 20 * in.unit();
  for (int a = 0; a < Q; ++a) {
    o.control_weight(a) = in.chance(40) ? 0.0 : in.chance(20) ? in.real(-8, 8) : 4 * in.unit();
    o.position_weight(a) = in.chance(30) ? 0.0 : in.chance(20) ? in.real(-8, 8) : 4 * in.unit();
    o.velocity_weight(a) = in.chance(128) ? 0.0 : 4 * in.unit();
    const double ul = in.chance(24) ? in.real(-12, 12) : 0.01 + in.unit(), vl = in.chance(24) ? in.real(-12, 12) : 0.02 + in.unit();
    o.u_min(a) = in.chance(24) ? -inf : -ul, o.u_max(a) = in.chance(24) ? inf : ul;
    o.v_min(a) = in.chance(80) ? -inf : -vl, o.v_max(a) = in.chance(80) ? inf : vl;
    if (in.chance(10)) o.u_min(a) = o.u_max(a) = in.moderate(1);  // an equality
    o.u_softness(a) = in.chance(128) ? 0.0 : in.chance(20) ? in.real(-6, 6) : in.unit();
    o.v_softness(a) = in.chance(128) ? 0.0 : in.chance(20) ? in.real(-6, 6) : in.unit();
    if (in.chance(4)) o.u_min(a) = std::nan("");  // invalid now and then
    if (in.chance(4)) o.v_softness(a) = -1;
  }
  o.slack_weight = in.chance(16) ? in.real(-6, 12) : 1e4;
  o.slack_linear_weight = in.chance(64) ? (in.chance(16) ? in.real(-6, 12, true) : 10 * in.unit()) : 0;
  o.quadrature = static_cast<mpc3::Quadrature>(in.chance(4) ? 2 : in.range(0, 1));
  o.units = static_cast<mpc3::Units>(in.range(0, 1));
  // odd: kNodes, as when this read was range(0, 1); the even values split between the other two
  const int points = in.range(0, 3);
  o.constraint_points = points % 2 ? mpc3::ConstraintPoints::kNodes
                        : points == 0 ? mpc3::ConstraintPoints::kNodesAndStart
                                      : mpc3::ConstraintPoints::kFlown;
  o.applied_control = static_cast<mpc3::AppliedControl>(in.range(0, 1));
  o.control_period = in.chance(80) ? 0.0 : o.horizon * in.unit();
  o.fallback = static_cast<mpc3::Fallback>(in.range(0, 1));
  o.warm_start = in.chance(200);
  o.max_iterations = in.chance(32) ? in.range(1, 30) : in.chance(4) ? 0 : 1000;
  return o;
}

template <int Q>
Eigen::Matrix<double, Q, 1> state(fuzz::Input& in, double scale, bool& bad) {
  Eigen::Matrix<double, Q, 1> x;
  for (int a = 0; a < Q; ++a) {
    x(a) = in.chance(40) ? in.real(-12, 300, in.chance(8)) : scale * (2 * in.unit() - 1);
    bad = bad || !std::isfinite(x(a));
  }
  return x;
}

// Each axis's largest row norm in the solver's variables w = L' alpha (L L' = the axis's H):
// |L^-1 c_r|, from the assembled QP (its H and rows do not depend on the state).
template <int N, int Q, int K>
Eigen::Matrix<double, Q, 1> row_norms_in_w(const mpc3::Controller<N, Q, double, K>& c) {
  using C = mpc3::Controller<N, Q, double, K>;
  constexpr int nv = C::kVariables, NB = C::kCoeffs, RB = C::kRowsPerAxis;
  static double H[nv * nv], A[C::kMaxRows * nv];
  const Eigen::Matrix<double, Q, 1> zero = Eigen::Matrix<double, Q, 1>::Zero();
  c.assemble(zero, zero, zero, zero, H, nullptr, A, nullptr, nullptr, nullptr);
  const Eigen::Map<const Eigen::Matrix<double, nv, nv, Eigen::RowMajor>> h(H);
  const Eigen::Map<const Eigen::Matrix<double, C::kMaxRows, nv, Eigen::RowMajor>> rows(A);
  Eigen::Matrix<double, Q, 1> norms = Eigen::Matrix<double, Q, 1>::Zero();
  for (int a = 0; a < Q; ++a) {
    const Eigen::LLT<Eigen::Matrix<double, NB, NB>> llt(h.template block<NB, NB>(a * NB, a * NB));
    for (int r = 0; r < RB; ++r) {
      const Eigen::Matrix<double, NB, 1> cr = rows.template block<1, NB>(a * RB + r, a * NB).transpose();
      norms(a) = std::fmax(norms(a), llt.matrixL().solve(cr).norm());
    }
  }
  return norms;
}

// Worst excess over a hard limit (relative to the allowance): > 1 is a broken limit.
// A limit of 0 (u_min = u_max = 0) has no size of its own: the solver polishes such a row until
// its value is within the rounding of subnormal arithmetic, a few denorm_min, which after the
// scaling of very large data (2^e) is a few denorm_min 2^e. (A floor of min_normal 2^e, 2^52
// times larger, let a 1e-3 limit be broken by 5e-5 of it at |x| = 1e300.) That floor holds in
// the solver's variables w after each row's normalisation, so in the original units it is the
// row's norm in w times as large: 1e5 times the rows' own scales where H is nearly singular (the
// fuzzer found it with a position weight of 2e-9 and no other weight, and a speed limit of 0:
// plan speeds of 6e-317). Only a limit of 0 gets this floor; any other limit is held to 1e-8 of
// itself, which the solver's relative tolerance meets.
template <int N, int Q, int K>
double hard_excess(const mpc3::Controller<N, Q, double, K>& c, const typename mpc3::Controller<N, Q, double, K>::Result& r,
                   double zmax) {
  const auto& o = c.options();
  const auto& p = c.plan();
  static const mpc3::ChebyshevOperators<N, double> ops;
  const double h = o.horizon / 2, eps = std::numeric_limits<double>::epsilon();
  const double floor = 1e6 * std::ldexp(std::numeric_limits<double>::denorm_min(), mpc3::power_of_two_exponent(zmax));
  const double row_scales = 1 + 1 / (h * h) + 1 / h + (o.control_period > 0 ? 1 / o.control_period : 0);
  bool have_norms = false;
  Eigen::Matrix<double, Q, 1> norms_in_w;
  double worst = 0;
  for (int a = 0; a < Q; ++a) {
    const double asum = p.alpha.col(a).cwiseAbs().sum();
    auto excess = [&](double value, double lo, double hi, double rounding) {
      const double scale = std::fmax(std::isfinite(lo) ? std::fabs(lo) : 0, std::isfinite(hi) ? std::fabs(hi) : 0);
      double allow = 1e-8 * scale + rounding + floor * row_scales;
      if (scale == 0 && std::fmax(value - hi, lo - value) > allow) {  // a limit of 0: its floor in w
        if (!have_norms) norms_in_w = row_norms_in_w(c), have_norms = true;
        allow = rounding + floor * std::fmax(row_scales, norms_in_w(a));
      }
      worst = std::fmax(worst, std::fmax(value - hi, lo - value) / allow);
    };
    const double ru = 1e4 * eps * (N + 2) * asum / (h * h), rv = 1e4 * eps * (N + 2) * (asum / h + std::fabs(p.v0(a)));
    const bool hard_u = o.u_softness(a) == 0, hard_v = o.v_softness(a) == 0;
    const bool flown = o.constraint_points == mpc3::ConstraintPoints::kFlown && o.sample_mean();
    for (int k = 0; k <= N; ++k) {
      const double t = h * (ops.nodes(k) + 1);
      if (hard_u) excess(p.control(t)(a), o.u_min(a), o.u_max(a), ru);
      // within the first period a hold flies a linear velocity, not the plan's (kFlown)
      if (hard_v && !(flown && t < o.control_period)) excess(p.velocity(t)(a), o.v_min(a), o.v_max(a), rv);
    }
    if (o.constraint_points != mpc3::ConstraintPoints::kNodes) {
      const double ra = o.sample_mean() ? 1e4 * eps * (N + 2) * asum / (h * o.control_period) : ru;
      if (hard_u) excess(r.control(a), o.u_min(a), o.u_max(a), ra);
      if (hard_v && o.control_period > 0) excess(p.velocity(o.control_period)(a), o.v_min(a), o.v_max(a), rv);
    }
  }
  return worst;
}

// The assembled QP's hard rows (soft rows keep the slack free) admit no point with margin.
template <int N, int Q, int K>
void confirm_infeasible(const mpc3::Controller<N, Q, double, K>& c, const Eigen::Matrix<double, Q, 1>& x,
                        const Eigen::Matrix<double, Q, 1>& v, const Eigen::Matrix<double, Q, 1>& xt,
                        const Eigen::Matrix<double, Q, 1>& vt) {
  using C = mpc3::Controller<N, Q, double, K>;
  constexpr int nv = C::kVariables, max_rows = C::kMaxRows;
  static double A[max_rows * nv], lo[max_rows], hi[max_rows], G[2 * max_rows * nv], glo[2 * max_rows], ghi[2 * max_rows];
  c.assemble(x, v, xt, vt, nullptr, nullptr, A, lo, hi, nullptr);
  const int nr = c.rows();
  // the two sides of a soft row differ in the slack column: lower side A_g x + s eps >= lo
  int m = 0;
  double scale = 1;
  for (int i = 0; i < nr; ++i) {
    for (int j = 0; j < nv; ++j) G[m * nv + j] = A[i * nv + j];
    glo[m] = -inf, ghi[m] = hi[i], ++m;
    for (int j = 0; j < nv; ++j) G[m * nv + j] = A[i * nv + j];
    G[m * nv + nv - 1] = -A[i * nv + nv - 1];
    glo[m] = lo[i], ghi[m] = inf, ++m;
    for (double b : {lo[i], hi[i]})
      if (std::isfinite(b)) scale = std::fmax(scale, std::fabs(b));
  }
  const long double t = fuzz::least_violation<nv, 2 * max_rows>(nv, m, G, glo, ghi, 1e6L * scale);
  FUZZ_CHECK(!(t < -1e-7L * scale), "reported infeasible, but the rows hold with margin %.3Lg", -t);
}

// The options with axis 0's per-axis fields on every axis.
template <int Q>
mpc3::Options<Q> identical_axes(mpc3::Options<Q> o) {
  for (auto* f : o.per_axis_fields()) f->setConstant((*f)(0));
  return o;
}

// Controller<3,3>'s two layouts, stepped side by side on options made identical.
mpc3::Controller<3, 3> layout_per_axis;
mpc3::Controller<3, 3, double, 0, true> layout_same;

template <int N, int Q, int K>
void run(fuzz::Input& in) {
  using C = mpc3::Controller<N, Q, double, K>;
  using Axes = Eigen::Matrix<double, Q, 1>;
  static C c, twin;  // twin: c as it was before an invalid call, until the next valid step
  const mpc3::Options<Q> o = options<Q>(in);
  bool layouts = false;
  if constexpr (N == 3 && Q == 3 && K == 0) {
    const mpc3::Options<Q> oi = identical_axes(o);
    const mpc3::Status a = layout_per_axis.configure(oi), b = layout_same.configure(oi);
    FUZZ_CHECK(a == b, "configure: %d per axis, %d with identical axes", int(a), int(b));
    layouts = a == mpc3::Status::kOptimal;
  }
  const mpc3::Status conf = c.configure(o);
  if (conf != mpc3::Status::kOptimal) {
    FUZZ_CHECK(conf == mpc3::Status::kInvalidData, "configure: %d", int(conf));
    return;
  }
  FUZZ_CHECK(o.valid(), "invalid options accepted");
  bool compare = false;  // twin holds c from before the invalid calls since the last valid step
  auto before_invalid_call = [&] {
    if (!compare) twin = c, compare = true;
  };
  const double scale = in.chance(64) ? in.real(-12, 12) : 3.0;
  for (int s = 0; s < 6 && !in.empty(); ++s) {
    bool bad = false;
    const Axes x = state<Q>(in, scale, bad), v = state<Q>(in, scale / 10, bad);
    const Axes xt = state<Q>(in, scale, bad), vt = in.chance(200) ? Axes::Zero().eval() : state<Q>(in, scale / 10, bad);
    const Axes diff = x - xt;
    if (bad || !diff.allFinite()) before_invalid_call();
    if (in.chance(16)) {  // an invalid reconfiguration changes nothing
      before_invalid_call();
      mpc3::Options<Q> b = o;
      b.horizon = -1;
      FUZZ_CHECK(c.configure(b) == mpc3::Status::kInvalidData, "bad horizon accepted");
    }
    if constexpr (N == 3 && Q == 3 && K == 0) {
      if (layouts) {
        const auto a = layout_per_axis.step(x, v, xt, vt), b = layout_same.step(x, v, xt, vt);
        FUZZ_CHECK(a.status == b.status && a.iterations == b.iterations && a.control == b.control,
                   "identical axes: status %d / %d, iterations %d / %d", int(a.status), int(b.status),
                   a.iterations, b.iterations);
      }
    }
    const auto r = c.step(x, v, xt, vt);
    if (r.status == mpc3::Status::kInvalidData) {
      FUZZ_CHECK(r.control.isZero(), "invalid data with a control");
      FUZZ_CHECK(bad || !diff.allFinite(), "valid state refused");
      continue;
    }
    FUZZ_CHECK(!bad, "invalid state accepted");
    if (compare) {  // the same step from the state before the invalid calls
      const auto rt = twin.step(x, v, xt, vt);
      FUZZ_CHECK(r.status == rt.status && r.control == rt.control, "an invalid call changed the controller");
      compare = false;
    }
    FUZZ_CHECK(r.iterations <= o.max_iterations, "%d iterations over the cap %d", r.iterations, o.max_iterations);
    if (r.status == mpc3::Status::kOptimal) {
      FUZZ_CHECK(r.source == mpc3::ControlSource::kPlan && r.plan_age == 0, "optimal without its plan");
      const double zmax = std::fmax(std::fmax((x - xt).cwiseAbs().maxCoeff(), v.cwiseAbs().maxCoeff()), vt.cwiseAbs().maxCoeff());
      const double e = hard_excess(c, r, zmax);
      FUZZ_CHECK(e <= 1, "kOptimal with a hard limit broken: %.3g of the allowance", e);
      continue;
    }
    FUZZ_CHECK(r.plan_age >= 1, "failure without an age");
    if (r.source == mpc3::ControlSource::kZero) {
      FUZZ_CHECK(r.control.isZero(), "zero fallback with a control");
    } else {
      FUZZ_CHECK(r.source == mpc3::ControlSource::kPreviousPlan && o.fallback == mpc3::Fallback::kPreviousPlan, "source");
      for (int a = 0; a < Q; ++a)
        FUZZ_CHECK(r.control(a) >= o.u_min(a) && r.control(a) <= o.u_max(a), "fallback outside the limits");
    }
    if (r.status == mpc3::Status::kInfeasible) confirm_infeasible(c, x, v, xt, vt);
  }
}

// Keep-out: boxes around the path, hard or soft rows.
void run_keepout(fuzz::Input& in) {
  using C = mpc3::Controller<3, 3, double, 8>;
  static C c;
  const mpc3::Options<3> o = options<3>(in);
  if (c.configure(o) != mpc3::Status::kOptimal) return;
  mpc3::KeepOutOptions<double> k;
  k.enabled = true;
  k.threshold = in.chance(16) ? in.real(-3, 3, true) : 1 + in.unit();
  k.softness = in.chance(64) ? 0.0 : in.unit();
  k.passes = in.range(1, 3);
  k.lp_iterations = in.chance(16) ? in.range(1, 5) : 100;
  if (c.set_keepout(k) != mpc3::Status::kOptimal) {
    FUZZ_CHECK(!k.valid(), "valid keep-out options refused");
    return;
  }
  using Poly = mpc3::Polytope<6, double>;
  const Poly chaser = Poly::box(Eigen::Vector3d(0.05 + in.unit(), 0.05 + in.unit(), 0.05 + in.unit()));
  Poly obstacles[2] = {Poly::box(Eigen::Vector3d::Constant(0.1 + in.unit())),
                       Poly::box(Eigen::Vector3d(0.1 + in.unit(), 0.2, 0.1 + in.unit()))};
  mpc3::Pose<double> poses[2];
  for (auto& p : poses)
    p = mpc3::Pose<double>::from_quaternion(Eigen::Vector3d(in.moderate(1), in.moderate(1), in.moderate(1)),
                                            in.moderate(1), in.moderate(1), in.moderate(1), in.moderate(1) + 2);
  mpc3::KeepOutScene<6, 6, double> scene;
  scene.chaser = &chaser;
  scene.obstacles = obstacles;
  scene.obstacle_poses = poses;
  scene.count = in.range(0, 2);
  for (int s = 0; s < 4 && !in.empty(); ++s) {
    bool bad = false;
    const Eigen::Vector3d x = state<3>(in, 1.0, bad), v = state<3>(in, 0.05, bad), xt = state<3>(in, 1.0, bad);
    const auto r = c.step(x, v, xt, Eigen::Vector3d::Zero(), scene);
    if (r.status == mpc3::Status::kInvalidData) continue;
    FUZZ_CHECK(r.keepout_rows <= 8, "keep-out rows over the capacity");
    if (r.status == mpc3::Status::kOptimal) {
      const double e = hard_excess(c, r, std::fmax((x - xt).cwiseAbs().maxCoeff(), v.cwiseAbs().maxCoeff()));
      FUZZ_CHECK(e <= 1, "kOptimal with a hard limit broken (keep-out): %.3g", e);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  switch (in.range(0, 3)) {
    case 0: run<3, 1, 0>(in); break;
    case 1: run<3, 3, 0>(in); break;
    case 2: run<8, 2, 0>(in); break;
    default: run_keepout(in); break;
  }
  return 0;
}
