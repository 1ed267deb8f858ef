// Options of the Chebyshev controller and the discrete baseline, and their validation.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace mpc3 {

enum class Quadrature : int {
  kExact = 0,  // the quadratic cost integrated exactly (closed-form Chebyshev products)
  kFejer = 1,  // the paper's node quadrature (Fejer's first rule): converges only algebraically
};
enum class Units : int {
  kPhysical = 0,  // weights and softness act on physical u [m/s^2] and v [m/s]
  kTau = 1,       // the paper's tau-domain values u_tau = h^2 u, x' = h v (same only for dt = 2)
};
enum class ConstraintPoints : int {
  kNodesAndStart = 0,  // limits also on the applied control and (control_period > 0) on the
                       // velocity at t0 + Ts
  kNodes = 1,          // the paper's Chebyshev-Gauss nodes only
  kFlown = 2,          // as kNodesAndStart, but with a sample-mean control no velocity limit
                       // at the nodes within the first control period (t0, t0 + Ts): a hold of
                       // the mean flies a velocity linear from v0 to v(t0 + Ts) there, which the
                       // row at t0 + Ts bounds, never the plan's. Keep-out rows likewise: none at
                       // those nodes, one at the position the hold reaches at t0 + Ts instead
                       // (KeepOutCandidate::node = N + 1)
};
// The control a step returns, to be held by a zero-order hold for the control period Ts.
enum class AppliedControl : int {
  kStart = 0,       // the plan's u(t0) (the paper's): overshoots when the plan turns within Ts
  kSampleMean = 1,  // the plan's mean over [t0, t0 + Ts], (v(t0 + Ts) - v0) / Ts: what a hold
                    // of Ts can deliver (needs control_period > 0; with 0 it is u(t0))
};

// The control a step returns when the solver fails (infeasible, iteration limit, stalled,
// numerical failure). Controller only (the discrete baseline always returns zero).
enum class Fallback : int {
  kZero = 0,          // zero control
  kPreviousPlan = 1,  // the last successful plan continued: k failed steps after it was made,
                      // its control (as applied_control) over [k Ts, (k + 1) Ts], clamped to
                      // [u_min, u_max]; zero once (k + 1) Ts passes the horizon. Needs
                      // control_period > 0 (the plan is shifted by Ts a step).
};

template <int Q, typename Scalar = double>
struct Options {
  using Axes = Eigen::Matrix<Scalar, Q, 1>;
  static constexpr Scalar inf() { return std::numeric_limits<Scalar>::infinity(); }

  Scalar horizon = 1;                       // prediction horizon dt [s]
  Axes control_weight = Axes::Ones();       // Wu
  Axes position_weight = Axes::Ones();      // Wx
  Axes velocity_weight = Axes::Zero();      // Wv
  Axes u_min = Axes::Constant(-inf()), u_max = Axes::Constant(inf());
  Axes v_min = Axes::Constant(-inf()), v_max = Axes::Constant(inf());
  Axes u_softness = Axes::Zero();           // 0: hard
  Axes v_softness = Axes::Zero();
  Scalar slack_weight = 1e4;                // rho: rho/2 s^2 in the cost
  Scalar slack_linear_weight = 0;           // mu: the exact penalty mu s (with s >= 0). A soft
                                            // limit then holds wherever it can be met at a
                                            // marginal cost below mu; 0: rho alone, which
                                            // always leaves a violation of order (cost) / rho
  Quadrature quadrature = Quadrature::kExact;
  Units units = Units::kPhysical;
  ConstraintPoints constraint_points = ConstraintPoints::kFlown;
  Scalar control_period = 0;                // Ts [s], 0 <= Ts <= horizon; 0: unknown (u(t0))
  AppliedControl applied_control = AppliedControl::kSampleMean;
  Fallback fallback = Fallback::kZero;
  bool warm_start = true;  // from the last working set; a target jump from the last jump's
                           // (Controller::start); false: every step cold
  int max_iterations = 1000;

  // True if a step returns the sample mean (and gets rows at t0 + Ts).
  bool sample_mean() const {
    return applied_control == AppliedControl::kSampleMean && control_period > 0;
  }

  // The paper's literal formulation (to reproduce it; the defaults are better, see README).
  static Options paper() {
    Options o;
    o.quadrature = Quadrature::kFejer;
    o.units = Units::kTau;
    o.constraint_points = ConstraintPoints::kNodes;
    o.applied_control = AppliedControl::kStart;
    return o;
  }

  // Every field finite where it must be, in range, and min <= max. (Infinite limits are allowed;
  // a limit of -inf as a maximum or +inf as a minimum is not.)
  bool valid() const {
    if (!(std::isfinite(horizon) && horizon > 0)) return false;
    if (!(std::isfinite(slack_weight) && slack_weight > 0) || max_iterations <= 0) return false;
    if (!(std::isfinite(slack_linear_weight) && slack_linear_weight >= 0)) return false;
    if (!(std::isfinite(control_period) && control_period >= 0 && control_period <= horizon))
      return false;
    for (int a = 0; a < Q; ++a) {
      const Scalar w[5] = {control_weight(a), position_weight(a), velocity_weight(a),
                           u_softness(a), v_softness(a)};
      for (Scalar x : w)
        if (!(std::isfinite(x) && x >= 0)) return false;
      if (!limit_ok(u_min(a), u_max(a)) || !limit_ok(v_min(a), v_max(a))) return false;
    }
    const int qd = static_cast<int>(quadrature), un = static_cast<int>(units),
              cp = static_cast<int>(constraint_points), ac = static_cast<int>(applied_control),
              fb = static_cast<int>(fallback);
    if (fb == 1 && !(control_period > 0)) return false;  // a plan is shifted by Ts a step
    return qd >= 0 && qd <= 1 && un >= 0 && un <= 1 && cp >= 0 && cp <= 2 && ac >= 0 && ac <= 1 &&
           fb >= 0 && fb <= 1;
  }

  // The fields with a value per axis: weights, limits, softness.
  std::array<const Axes*, 9> per_axis_fields() const { return fields_of(*this); }
  std::array<Axes*, 9> per_axis_fields() { return fields_of(*this); }

  // True if every axis has the same weights, limits and softness (Controller<..., IdenticalAxes>).
  bool axes_identical() const {
    const auto fields = per_axis_fields();
    return std::all_of(fields.begin(), fields.end(), [](const Axes* f) { return (f->array() == (*f)(0)).all(); });
  }

  template <typename Self>
  static auto fields_of(Self& o) {
    return std::array{&o.control_weight, &o.position_weight, &o.velocity_weight, &o.u_min, &o.u_max,
                      &o.v_min,          &o.v_max,           &o.u_softness,      &o.v_softness};
  }

  static bool limit_ok(Scalar lo, Scalar hi) {
    return !std::isnan(lo) && !std::isnan(hi) && lo <= hi && lo != inf() && hi != -inf();
  }
};

}  // namespace mpc3
