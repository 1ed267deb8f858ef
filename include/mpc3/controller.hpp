// The MPC^3 controller: Integral Chebyshev Collocation of a Q-axis double integrator over the
// horizon dt, one small dense QP (size independent of dt) solved by the warm-started active-set
// solver every step.
//
//   mpc3::Controller<3, 3> c(options);          // configure: builds constants, factorises
//   auto r = c.step(x, v, x_target, v_target);  // r.status, r.control (physical), r.iterations
//   c.plan().position(t);                       // the planned trajectory, t in [0, dt]
//
// step() does no allocation and no set-up work: it maps the state to the linear term and bounds,
// solves, and recovers the plan. A call with invalid data changes nothing; a solver failure returns
// zero control, keeps the previous plan, and forgets the warm start.
#pragma once

#include "block_qp.hpp"
#include "icc_transcription.hpp"
#include "options.hpp"
#include "plan.hpp"
#include "status.hpp"

namespace mpc3 {

template <typename Scalar, int Q>
struct StepResult {
  Status status = Status::kInvalidData;
  Eigen::Matrix<Scalar, Q, 1> control = Eigen::Matrix<Scalar, Q, 1>::Zero();
  int iterations = 0;
};

template <int N, int Q, typename Scalar = double>
class Controller {
 public:
  static_assert(Q >= 1, "at least one axis");
  using Transcription = IccTranscription<N>;
  static constexpr int kCoeffs = N + 1;
  static constexpr int kRowsPerAxis = Transcription::kRowsPerAxis;
  static constexpr int kVariables = kCoeffs * Q + 1;
  static constexpr int kRows = kRowsPerAxis * Q;
  using Axes = Eigen::Matrix<Scalar, Q, 1>;
  using Opts = Options<Q, Scalar>;
  using Result = StepResult<Scalar, Q>;

  // Configured with the default options; call configure() for yours and check its status.
  Controller() { configure(Opts()); }

  // Rebuild the constants for other options. Invalid options (or weights that leave the cost not
  // strictly convex) return kInvalidData and change nothing. Forgets the warm start.
  Status configure(const Opts& o) {
    if (!o.valid()) return Status::kInvalidData;
    typename Transcription::Axis axes[Q];
    const auto rows = transcribe(o, axes);
    for (int a = 0; a < Q; ++a)
      if (!Qp::axis_ok(axes[a])) return Status::kInvalidData;
    for (int a = 0; a < Q; ++a) qp_.set_axis(a, axes[a], rows, double(o.slack_weight));
    qp_.solver().set_max_iterations(o.max_iterations);
    qp_.solver().reset();
    options_ = o;
    plan_ = Plan<N, Q, Scalar>();
    plan_.half_horizon = o.horizon / 2;
    return Status::kOptimal;
  }

  Result step(const Axes& position, const Axes& velocity, const Axes& target_position,
              const Axes& target_velocity = Axes::Zero()) {
    Result r;
    Eigen::Matrix<Scalar, 3, Q> z;
    Eigen::Matrix<Scalar, kCoeffs, Q> alpha;
    Scalar slack;
    r.status = qp_.solve_state(position, velocity, target_position, target_velocity,
                               options_.warm_start, z, alpha, slack);
    if (r.status == Status::kInvalidData) return r;
    r.iterations = qp_.solver().iterations();
    if (r.status != Status::kOptimal) return r;
    plan_.alpha = alpha;
    plan_.slack = slack;
    plan_.x0 = position;
    plan_.v0 = velocity;
    plan_.valid = true;
    z_ = z;
    const Scalar h2 = plan_.half_horizon * plan_.half_horizon;
    for (int a = 0; a < Q; ++a) r.control(a) = start_.dot(alpha.col(a)) / h2;
    return r;
  }

  // Forget the warm start.
  void reset() { qp_.solver().reset(); }

  const Plan<N, Q, Scalar>& plan() const { return plan_; }
  const Opts& options() const { return options_; }

  // The cost integral of the last plan without the slack penalty (0 before the first success).
  // Rebuilds the cost terms (not on the hot path): 0.5 x'Hx + f'x + constant.
  Scalar plan_cost() const {
    if (!plan_.valid) return Scalar(0);
    typename Transcription::Axis axes[Q];
    transcribe(options_, axes);
    double c = 0;
    for (int a = 0; a < Q; ++a) {
      const auto& p = axes[a];
      const Eigen::Vector3d za = z_.col(a).template cast<double>();
      const Eigen::Matrix<double, kCoeffs, 1> al = plan_.alpha.col(a).template cast<double>();
      c += 0.5 * al.dot(p.H * al) + al.dot(p.F * za) + za.dot(p.cost0 * za);
    }
    return Scalar(c);
  }

  // The QP the next step would solve for this state (dense, in double, for inspection and tests).
  void assemble(const Axes& position, const Axes& velocity, const Axes& target_position,
                const Axes& target_velocity, double* H, double* f, double* A, double* lo,
                double* hi, double* constant) const {
    typename Transcription::Axis axes[Q];
    const auto rows = transcribe(options_, axes);
    Eigen::Matrix<double, 3, Q> z;
    z.row(0) = (position - target_position).transpose().template cast<double>();
    z.row(1) = velocity.transpose().template cast<double>();
    z.row(2) = target_velocity.transpose().template cast<double>();
    assemble_dense<kCoeffs, kRowsPerAxis, Q>(axes, rows, double(options_.slack_weight), z, H, f, A,
                                             lo, hi, constant);
  }

 private:
  using Qp = BlockQp<kCoeffs, kRowsPerAxis, Q, Scalar>;

  // The transcribed axes and the shared row matrix for options o (configure, plan_cost, assemble).
  static typename Transcription::RowMatrix transcribe(const Opts& o,
                                                      typename Transcription::Axis (&axes)[Q]) {
    const typename Transcription::Ops ops;
    for (int a = 0; a < Q; ++a) axes[a] = Transcription::axis(ops, o, a);
    return Transcription::rows(ops, double(o.horizon) / 2, o.units);
  }
  static Eigen::Matrix<Scalar, 1, kCoeffs> start_row() {
    Eigen::Matrix<Scalar, 1, kCoeffs> t;
    for (int j = 0; j < kCoeffs; ++j) t(j) = (j % 2 == 0) ? Scalar(1) : Scalar(-1);
    return t;
  }

  Qp qp_;
  Opts options_;
  Plan<N, Q, Scalar> plan_;
  Eigen::Matrix<Scalar, 3, Q> z_ = Eigen::Matrix<Scalar, 3, Q>::Zero();
  const Eigen::Matrix<Scalar, 1, kCoeffs> start_ = start_row();  // T(-1)
};

}  // namespace mpc3
