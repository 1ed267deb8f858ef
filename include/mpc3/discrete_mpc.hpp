// The conventional MPC the paper compares against: a zero-order-hold double integrator sampled P
// times over the horizon dt (Ts = dt/P), condensed onto the P controls of each axis, with the same
// limits, softness, slack and solver as the Chebyshev controller. Its QP grows with P; MPC^3's
// does not.
//
// Cost: Ts sum_{i=1..P} [Wu u_{i-1}^2 + Wx (x_i - xt)^2 + Wv (v_i - vt)^2], the rectangle-rule
// version of the controller's physical-unit integral, so the same weights mean the same thing.
// Rows per axis: u_i in [u_min, u_max] (P rows), v_{i+1} in [v_min, v_max] (P rows).
// Quadrature, units and constraint points of Options do not apply here.
#pragma once

#include "block_qp.hpp"
#include "controller.hpp"
#include "icc_transcription.hpp"
#include "options.hpp"
#include "status.hpp"

namespace mpc3 {

template <int P, int Q, typename Scalar = double>
class DiscreteMpc {
 public:
  static_assert(P >= 1 && Q >= 1, "at least one sample and one axis");
  static constexpr int kRowsPerAxis = 2 * P;
  static constexpr int kVariables = P * Q + 1;
  static constexpr int kRows = kRowsPerAxis * Q;
  using Axes = Eigen::Matrix<Scalar, Q, 1>;
  using Opts = Options<Q, Scalar>;
  using Result = StepResult<Scalar, Q>;
  using Axis = AxisProblem<P, kRowsPerAxis>;
  using RowMatrix = Eigen::Matrix<double, kRowsPerAxis, P, kRowMajor<P>>;
  using Controls = Eigen::Matrix<Scalar, P, Q>;

  DiscreteMpc() { configure(Opts()); }

  Status configure(const Opts& o) {
    if (!o.valid()) return Status::kInvalidData;
    // Axes are built one at a time (the condensed matrices grow as P^2): check all, then store.
    for (int a = 0; a < Q; ++a)
      if (!Qp::axis_ok(axis(o, a))) return Status::kInvalidData;
    const RowMatrix C = rows(o);
    for (int a = 0; a < Q; ++a) qp_.set_axis(a, axis(o, a), C, double(o.slack_weight));
    qp_.set_slack_penalty(double(o.slack_linear_weight));
    qp_.solver().set_max_iterations(o.max_iterations);
    qp_.solver().reset();
    options_ = o;
    controls_.setZero();
    slack_ = 0;
    has_plan_ = false;
    return Status::kOptimal;
  }

  Result step(const Axes& position, const Axes& velocity, const Axes& target_position,
              const Axes& target_velocity = Axes::Zero()) {
    Result r;
    Eigen::Matrix<Scalar, 3, Q> z;
    Controls u;
    Scalar slack;
    r.status = qp_.solve_state(position, velocity, target_position, target_velocity,
                               options_.warm_start, z, u, slack);
    if (r.status == Status::kInvalidData) return r;
    r.iterations = qp_.solver().iterations();
    if (r.status != Status::kOptimal) return r;
    controls_ = u;
    slack_ = slack;
    has_plan_ = true;
    r.control = u.row(0).transpose();
    r.source = ControlSource::kPlan;
    return r;
  }

  void reset() { qp_.solver().reset(); }
  const Controls& controls() const { return controls_; }  // u_0 .. u_{P-1} per axis
  Scalar slack() const { return slack_; }
  bool has_plan() const { return has_plan_; }  // false until a step succeeded
  const Opts& options() const { return options_; }
  int rows() const { return kRows + (qp_.has_slack_row() ? 1 : 0); }  // + the slack row

  // x_i = x0 + i Ts v0 + Ts^2 sum_{j<i} (i - j - 1/2) u_j,  v_i = v0 + Ts sum_{j<i} u_j
  static Axis axis(const Opts& o, int a) {
    const double ts = double(o.horizon) / P;
    using Sq = Eigen::Matrix<double, P, P, Eigen::RowMajor>;
    Sq sx = Sq::Zero(), sv = Sq::Zero();
    for (int i = 1; i <= P; ++i)
      for (int j = 0; j < i; ++j) {
        sx(i - 1, j) = ts * ts * (i - j - 0.5);
        sv(i - 1, j) = ts;
      }
    Eigen::Matrix<double, P, 3> xz, vz;  // x_i - xt and v_i - vt as maps of z = (e, v0, vt)
    for (int i = 1; i <= P; ++i) {
      xz.row(i - 1) << 1, i * ts, 0;
      vz.row(i - 1) << 0, 1, -1;
    }
    const double wu = double(o.control_weight(a)), wx = double(o.position_weight(a)),
                 wv = double(o.velocity_weight(a));
    Axis p;
    p.H = 2 * ts * (wu * Sq::Identity() + wx * sx.transpose().lazyProduct(sx) +
                    wv * sv.transpose().lazyProduct(sv));
    p.F = 2 * ts * (wx * sx.transpose().lazyProduct(xz) + wv * sv.transpose().lazyProduct(vz));
    p.cost0 = ts * (wx * xz.transpose().lazyProduct(xz) + wv * vz.transpose().lazyProduct(vz));
    for (int r = 0; r < kRowsPerAxis; ++r) {
      const bool vel = r >= P;
      p.lo(r) = vel ? double(o.v_min(a)) : double(o.u_min(a));
      p.hi(r) = vel ? double(o.v_max(a)) : double(o.u_max(a));
      p.v0_shift(r) = vel ? -1 : 0;
      p.softness(r) = vel ? double(o.v_softness(a)) : double(o.u_softness(a));
    }
    return p;
  }

  static RowMatrix rows(const Opts& o) {
    const double ts = double(o.horizon) / P;
    RowMatrix c = RowMatrix::Zero();
    for (int i = 0; i < P; ++i) {
      c(i, i) = 1;
      for (int j = 0; j <= i; ++j) c(P + i, j) = ts;
    }
    return c;
  }

 private:
  using Qp = BlockQp<P, kRowsPerAxis, Q, Scalar>;
  Qp qp_;
  Opts options_;
  Controls controls_ = Controls::Zero();
  Scalar slack_ = 0;
  bool has_plan_ = false;
};

}  // namespace mpc3
