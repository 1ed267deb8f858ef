// The MPC^3 controller: Integral Chebyshev Collocation of a Q-axis double integrator over the
// horizon dt, one small dense QP (size independent of dt) solved by the warm-started active-set
// solver every step.
//
//   mpc3::Controller<3, 3> c(options);          // configure: builds constants, factorises
//   auto r = c.step(x, v, x_target, v_target);  // r.status, r.control (physical), r.iterations
//   c.plan().position(t);                       // the planned trajectory, t in [0, dt]
//
// step() does no allocation and no set-up work: it maps the state to the linear term and bounds,
// solves, and recovers the plan. A call with invalid data changes nothing and returns zero; a
// solver failure keeps the previous plan, forgets the warm start, and returns the fallback
// control (Options::fallback: zero, or the previous plan continued).
//
// Keep-out (keepout.hpp): Controller<N, Q, Scalar, K> with K > 0 rows of capacity (Q >= 3, axes
// 0..2 are the position), set_keepout() with enabled options, and step(..., scene).
//
// IdenticalAxes = true promises that every axis has the same weights, limits and softness
// (Options::axes_identical; configure() and set_limits() refuse others): the axis problem is then
// stored once instead of Q times (Controller<3,3>: 1.6 KB less). It does the same operations in
// the same order, so its steps are the per-axis Controller's to the bit (test_controller,
// test_keepout, fuzz_controller).
#pragma once

#include "block_qp.hpp"
#include "icc_transcription.hpp"
#include "keepout.hpp"
#include "options.hpp"
#include "plan.hpp"
#include "scaling.hpp"
#include "status.hpp"

#include <optional>
#include <type_traits>

namespace mpc3 {

// Where a step's control comes from.
enum class ControlSource : int {
  kPlan = 0,          // this step's plan
  kPreviousPlan = 1,  // a solver failure: the last successful plan continued (Fallback)
  kZero = 2,          // a failure (or invalid data) with zero control
};

template <typename Scalar, int Q>
struct StepResult {
  Status status = Status::kInvalidData;
  // The control to hold until the next step (physical): u(t0), or the plan's mean over the
  // control period (Options::applied_control). On a solver failure the fallback control
  // (Options::fallback); zero for invalid data.
  Eigen::Matrix<Scalar, Q, 1> control = Eigen::Matrix<Scalar, Q, 1>::Zero();
  int iterations = 0;       // active-set changes, all solves of the step together
  int keepout_rows = 0;     // keep-out rows in the final solve
  int keepout_dropped = 0;  // nodes that wanted a keep-out row but found the capacity full
  ControlSource source = ControlSource::kZero;  // where control comes from
  int plan_age = 0;  // failed steps since the last successful plan (0: this step's own plan)
};

template <int N, int Q, typename Scalar = double, int K = 0, bool IdenticalAxes = false>
class Controller {
 public:
  static_assert(Q >= 1, "at least one axis");
  static_assert(K >= 0 && (K == 0 || Q >= 3), "keep-out rows need the three position axes");
  using Transcription = IccTranscription<N>;
  static constexpr int kCoeffs = N + 1;
  static constexpr int kRowsPerAxis = Transcription::kRowsPerAxis;
  static constexpr int kVariables = kCoeffs * Q + 1;
  static constexpr int kRows = kRowsPerAxis * Q;  // the limits' rows
  static constexpr int kMaxRows = kRows + 1;       // and the slack row (slack_linear_weight > 0)
  static constexpr int kMaxKeepOutRows = K;
  // Obstacles whose scale-factor LPs start warm from their last basis (the rest start cold): as
  // many as K rows serve at one row per node.
  static constexpr int kWarmObstacles = K > 0 ? (K + N) / (N + 1) : 1;
  // Where keep-out rows can be: the kCoeffs nodes, and the sample point (KeepOutState).
  static constexpr int kPoints = kCoeffs + 1;
  using Axes = Eigen::Matrix<Scalar, Q, 1>;
  using Opts = Options<Q, Scalar>;
  using Result = StepResult<Scalar, Q>;

  // Configured with the default options; call configure() for yours and check its status.
  Controller() { configure(Opts()); }

  // Rebuild the constants for other options. Invalid options (or weights that leave the cost not
  // strictly convex, or axes that differ with IdenticalAxes) return kInvalidData and change
  // nothing. Forgets the warm start.
  Status configure(const Opts& o) {
    if (!o.valid() || (IdenticalAxes && !o.axes_identical())) return Status::kInvalidData;
    typename Transcription::Axis axes[Q];
    const auto rows = transcribe(o, axes);
    for (int a = 0; a < Q; ++a)
      if (!Qp::axis_ok(axes[a])) return Status::kInvalidData;
    const typename Transcription::Ops ops;
    const double h = double(o.horizon) / 2, ts = double(o.control_period);
    const Eigen::Matrix<double, 1, kCoeffs> beta_s = ops.beta_at(ts / h - 1);  // at t0 + Ts
    // The keep-out rows' points on alpha: the positions at the nodes, then (sample_point) where
    // a hold of the sample-mean control flies to by t0 + Ts, x0 + v0 Ts + Ts (v(t0 + Ts) - v0) / 2.
    const bool sample_point = o.constraint_points == ConstraintPoints::kFlown && o.sample_mean();
    typename Qp::Basis points = Qp::Basis::Zero();
    points.template topRows<kCoeffs>() = ops.gamma;
    if (sample_point) points.row(kCoeffs) = ts / (2 * h) * beta_s;
    for (int a = 0; a < Q; ++a) qp_.set_axis(a, axes[a], rows, double(o.slack_weight), &points);
    qp_.set_slack_penalty(double(o.slack_linear_weight));
    if constexpr (K > 0) {
      ko_.nodes.template leftCols<kCoeffs>() = points.template cast<Scalar>();
      ko_.nodes.template topRightCorner<kCoeffs, 1>() = (ops.nodes.array() + 1).template cast<Scalar>();
      ko_.nodes(kCoeffs, kCoeffs) = Scalar(ts / h);
      ko_.sample_point = sample_point;
      ko_.first_in_period = kCoeffs;  // nodes descend: those within the period come last
      while (sample_point && ko_.first_in_period > 0 &&
             Transcription::within_first_period(o, ops.nodes(ko_.first_in_period - 1)))
        --ko_.first_in_period;
      // the interpolation's node: the first after t0 + Ts, or the last one
      ko_.sample_from = ko_.first_in_period > 0 ? ko_.first_in_period - 1 : 0;
      ko_.sample_weight = Scalar(ts / (h * (ops.nodes(ko_.sample_from) + 1)));
    }
    const Eigen::Matrix<double, 1, kCoeffs> applied =
        o.sample_mean() ? (beta_s / (h * ts)).eval() : (ops.T_start / (h * h)).eval();
    applied_ = applied.template cast<Scalar>();
    qp_.solver().set_max_iterations(o.max_iterations);
    reset();
    options_ = o;
    plan_ = Plan<N, Q, Scalar>();
    plan_.half_horizon = o.horizon / 2;
    plan_age_ = 0;
    return Status::kOptimal;
  }

  // New control and velocity limits for the next steps, everything else as configured: only the
  // rows' bounds change (no factorisation, the warm start kept), so a limit that depends on the
  // mode or the distance can follow every step. Hard stays hard and soft stays soft (the
  // softness is part of the rows). kInvalidData, and nothing changed, if the limits are invalid
  // (NaN, min > max, min = +inf or max = -inf, or differ between axes with IdenticalAxes).
  Status set_limits(const Axes& u_min, const Axes& u_max, const Axes& v_min, const Axes& v_max) {
    Opts o = options_;
    o.u_min = u_min, o.u_max = u_max, o.v_min = v_min, o.v_max = v_max;
    if (!o.valid() || (IdenticalAxes && !o.axes_identical())) return Status::kInvalidData;
    for (int a = 0; a < Q; ++a) {
      Eigen::Matrix<double, kRowsPerAxis, 1> lo, hi;
      Transcription::bounds(o, a, lo, hi);
      qp_.set_bounds(a, lo, hi);
    }
    options_ = o;
    return Status::kOptimal;
  }

  Result step(const Axes& position, const Axes& velocity, const Axes& target_position,
              const Axes& target_velocity = Axes::Zero()) {
    Result r;
    Eigen::Matrix<Scalar, 3, Q> z;
    Eigen::Matrix<Scalar, kCoeffs, Q> alpha;
    Scalar slack = 0;  // written on kOptimal only, but passed to finish() by value on failure too
    const Start s = start(position, target_position);
    r.status = qp_.solve_state(position, velocity, target_position, target_velocity, s.warm, z,
                               alpha, slack, s.row, s.side, s.count);
    if (r.status == Status::kInvalidData) return r;
    r.iterations = qp_.solver().iterations();
    if (s.jump) keep_jump_start(r.status, position - target_position);
    finish(alpha, slack, position, velocity, target_position, z, r);
    return r;
  }

  // One step with keep-out constraints against the scene's obstacles (keepout.hpp). Without
  // enabled keep-out options it is step() above. An invalid scene or state returns
  // kInvalidData and changes nothing.
  template <int Fc, int Fo>
  Result step(const Axes& position, const Axes& velocity, const Axes& target_position,
              const Axes& target_velocity, const KeepOutScene<Fc, Fo, Scalar>& scene) {
    static_assert(K > 0, "keep-out needs Controller<N, Q, Scalar, K> with K > 0 rows");
    if (!ko_.options.enabled) return step(position, velocity, target_position, target_velocity);
    Result r;
    if (!scene.valid(kCoeffs)) return r;
    Plan<N, Q, Scalar> p = plan_;  // the plan being made: its node positions are evaluated
    p.x0 = position, p.v0 = velocity;
    Eigen::Matrix<Scalar, 3, Q> z;
    Start s = start(position, target_position);
    // The step solves two QPs, without its keep-out rows and then with them. After a step that
    // had rows, each starts from the set the same QP ended with then (ko_), not from the other's:
    // on bench_keepout's loop (a host replay) a step with rows took 14.6 active-set changes when
    // each solve started from the other's set, 3.9 this way. The last rows are named by
    // (obstacle, node) before ko_.rows is rewritten. (The QP still holds the last step's rows
    // until solve_state; a step without a scene or a configure withdraws them.)
    const int last_rows = qp_.num_coupled();
    const bool from_last = s.warm && s.count == 0 && last_rows > 0 && ko_.final_set.count > 0;
    int last_obstacle[K] = {}, last_node[K] = {};
    if (from_last) {
      s.count = ko_.free_set.count;  // (0: the warm start, the last set less its keep-out rows)
      for (int i = 0; i < s.count; ++i)
        s.row[i] = ko_.free_set.row[i], s.side[i] = ko_.free_set.side[i];
      for (int j = 0; j < last_rows; ++j)
        last_obstacle[j] = ko_.rows[j].obstacle, last_node[j] = ko_.rows[j].node;
    }
    r.status = qp_.solve_state(position, velocity, target_position, target_velocity, s.warm, z,
                               p.alpha, p.slack, s.row, s.side, s.count);
    if (r.status == Status::kInvalidData) return r;
    r.iterations = qp_.solver().iterations();
    KeepOutCandidate<Scalar>* added = ko_.rows;
    for (int pass = 0; pass < ko_.options.passes && r.status == Status::kOptimal; ++pass) {
      KeepOutShortlist<Scalar, K> wanted;
      wanted.capacity = K - qp_.num_coupled();
      r.status = find_keepout_rows(p, scene, added, qp_.num_coupled(), wanted);
      r.keepout_dropped += wanted.overflow;
      if (r.status != Status::kOptimal || wanted.size == 0) break;
      if (pass == 0) ko_.free_set.keep(qp_.solver(), r.status, qp_.first_coupled());  // still W0
      for (int i = 0; i < wanted.size; ++i) {
        const auto& c = wanted.items[i];
        // g . (gamma_k alpha + h v0 (tau_k + 1) + x0 - r_o) >= s_thr, alpha terms on the left
        const Vec3 offset = p.half_horizon * ko_.nodes(c.node, kCoeffs) * velocity.template head<3>() +
                            position.template head<3>() - obstacle_at(scene, c.obstacle, c.node);
        const Scalar lo = ko_.options.threshold - (c.g[0] * offset(0) + c.g[1] * offset(1) + c.g[2] * offset(2));
        added[qp_.num_coupled()] = c;
        if (!qp_.add_coupled(c.node, c.g, lo, ko_.options.softness)) ++r.keepout_dropped;
      }
      if (pass == 0 && from_last) seed_from_last(last_obstacle, last_node, s);
      r.status = qp_.solve(z, p.alpha, p.slack);
      r.iterations += qp_.solver().iterations();
    }
    r.keepout_rows = qp_.num_coupled();
    if (r.keepout_rows > 0) ko_.final_set.keep(qp_.solver(), r.status, kMaxRows + K);
    if (s.jump) keep_jump_start(r.status, position - target_position);
    finish(p.alpha, p.slack, position, velocity, target_position, z, r);
    return r;
  }

  // Keep-out row i < num_keepout_rows() of the last step: the obstacle, the node, s there before
  // the re-solve, and the gradient g of the row g . (r(tau_node) - r_o) >= s_thr.
  int num_keepout_rows() const { return qp_.num_coupled(); }
  const KeepOutCandidate<Scalar>& keepout_row(int i) const {
    if constexpr (K > 0) {
      return ko_.rows[i];
    } else {
      static const KeepOutCandidate<Scalar> none;  // no row to name (num_keepout_rows() is 0)
      return none;
    }
  }

  // Keep-out options (keepout.hpp); kInvalidData (nothing changed) if they are invalid or
  // enabled without row capacity (K = 0).
  Status set_keepout(const KeepOutOptions<Scalar>& o) {
    if (!o.valid() || (K == 0 && o.enabled)) return Status::kInvalidData;
    if constexpr (K > 0) ko_.options = o;
    return Status::kOptimal;
  }
  // (K = 0: the defaults, keep-out disabled; disabled options set there have nothing to act on
  // and are not kept.)
  const KeepOutOptions<Scalar>& keepout() const {
    if constexpr (K > 0) {
      return ko_.options;
    } else {
      static const KeepOutOptions<Scalar> none;
      return none;
    }
  }

  // Forget the warm start.
  void reset() {
    qp_.solver().reset();
    jump_start_.count = 0;
    if constexpr (K > 0) ko_.final_set.count = 0;
  }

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
      const Eigen::Vector3d za(double(plan_.x0(a) - target_(a)), double(plan_.v0(a)), double(target_velocity_(a)));
      const Eigen::Matrix<double, kCoeffs, 1> al = plan_.alpha.col(a).template cast<double>();
      c += 0.5 * al.dot(p.H * al) + al.dot(p.F * za) + za.dot(p.cost0 * za);
    }
    return Scalar(c);
  }

  // Rows of the QP (assemble): kRows, and the slack row with an exact penalty.
  int rows() const { return kRows + (qp_.has_slack_row() ? 1 : 0); }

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
    assemble_dense<kCoeffs, kRowsPerAxis, Q>(axes, rows, double(options_.slack_weight),
                                             double(options_.slack_linear_weight), z, H, f, A, lo,
                                             hi, constant);
  }

 private:
  using Qp = BlockQp<kCoeffs, kRowsPerAxis, Q, Scalar, K, IdenticalAxes>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

  // How a step starts (Options::warm_start): from the last working set, unless the target
  // jumped, i.e. moved farther than the chaser is from the old target. The last working set then
  // belongs to the old approach, and its rows have to come out again: over 66 random target
  // jumps of the docking loop a cold start took 1,065 active-set changes against 1,209 warm (the
  // worst 28 against 38). A jump instead starts from the working set that the last jump's step
  // ended with (or the first plan's since configure), each axis's sides mirrored where
  // its position error changed sign: a transfer is mostly the same rows, a saturated mean
  // control and the velocity at the nodes beyond t0 + Ts, whatever its length. On bench/m7's
  // loop and 40 random jumps of 0.2 to 2.2 m after it (test_controller's
  // target_jump_starts_from_the_last_one) that took 5.5 changes a jump on average instead of
  // 13.6 cold at <3,3> (the worst 12 against 20) and 26.1 instead of 85.7 at <8,6> (53 against
  // 104); the loop's second target, the first's mirror, none instead of 18. Without a kept set
  // the jump starts cold. The seed reaches the solver only after the state's checks
  // (solve_state), so invalid data changes nothing.
  struct Start {
    bool warm = true, jump = false;
    int count = 0;  // members of the seed (0: warm or cold as warm says)
    int row[kVariables];
    std::int8_t side[kVariables];
  };
  Start start(const Axes& position, const Axes& target_position) const {
    Start s;
    if (!options_.warm_start) {
      s.warm = false;
      return s;
    }
    if (!plan_.valid) {  // no plan yet since configure: no target to tell a jump by; keep its set
      s.jump = true;
      return s;
    }
    // a jump: the target moved farther than the chaser is from the last plan's target (an
    // unchanged target, most steps, is none: no distances needed)
    s.warm = target_position == target_ ||
             !((target_position - target_).squaredNorm() > (position - target_).squaredNorm());
    s.jump = !s.warm;
    if (s.warm) return s;
    const Axes e = position - target_position;
    s.count = jump_start_.count;
    for (int k = 0; k < s.count; ++k) {
      s.row[k] = jump_start_.row[k];
      s.side[k] = jump_start_.side[k];
      const int a = s.row[k] / kRowsPerAxis;  // the slack row (kRows) belongs to no axis
      if (s.row[k] < kRows && (e(a) > 0) != jump_start_.positive[a])
        s.side[k] = static_cast<std::int8_t>(-s.side[k]);
    }
    return s;
  }

  // After a jump's step: its working set (without the keep-out rows, which each step makes
  // anew) and the signs of the position errors, for the next jump; nothing on a failure.
  void keep_jump_start(Status status, const Axes& e) {
    if (status != Status::kOptimal) return;
    jump_start_.keep(qp_.solver(), status, qp_.first_coupled());
    for (int a = 0; a < Q; ++a) jump_start_.positive[a] = e(a) > 0;
  }

  // The end of a step that got past the argument checks: an optimal plan with a finite control
  // becomes the plan; anything else is a failure with the fallback control.
  void finish(const Eigen::Matrix<Scalar, kCoeffs, Q>& alpha, Scalar slack, const Axes& position,
              const Axes& velocity, const Axes& target_position, const Eigen::Matrix<Scalar, 3, Q>& z, Result& r) {
    if (r.status == Status::kOptimal) {
      for (int a = 0; a < Q; ++a) r.control(a) = applied_.dot(alpha.col(a));
      if (all_finite(r.control)) {
        plan_.alpha = alpha;
        plan_.slack = slack;
        plan_.x0 = position;
        plan_.v0 = velocity;
        plan_.valid = true;
        target_ = target_position;
        target_velocity_ = z.row(2).transpose();  // (z: x0 - xt, v0, vt)
        plan_age_ = 0;
        r.source = ControlSource::kPlan;
        return;
      }
      r.status = Status::kNumericalFailure;  // the plan overflowed in the applied control
      qp_.solver().reset();
    }
    // Fallback: k = plan_age_ steps of Ts after the plan was made.
    if (plan_age_ < std::numeric_limits<int>::max()) ++plan_age_;
    r.plan_age = plan_age_;
    r.control.setZero();
    r.source = ControlSource::kZero;
    const Scalar ts = options_.control_period, t = Scalar(plan_age_) * ts;
    if (options_.fallback != Fallback::kPreviousPlan || !plan_.valid || !(t + ts <= options_.horizon))
      return;
    const Axes u = options_.sample_mean() ? ((plan_.velocity(t + ts) - plan_.velocity(t)) / ts).eval()
                                          : plan_.control(t);
    r.control = u.cwiseMax(options_.u_min).cwiseMin(options_.u_max);
    r.source = ControlSource::kPreviousPlan;
  }

  // Offers every node of plan p with s < s_thr against an obstacle within the activation radius,
  // except those that already have a row (added[0..num_added)), with the gradient to linearise
  // at. Fails (kNumericalFailure) if a scale-factor LP does; skips nodes at an obstacle's origin
  // (s = 0, no gradient to follow) and counts them as dropped.
  template <int Fc, int Fo>
  Status find_keepout_rows(const Plan<N, Q, Scalar>& p, const KeepOutScene<Fc, Fo, Scalar>& scene,
                           const KeepOutCandidate<Scalar>* added, int num_added,
                           KeepOutShortlist<Scalar, K>& wanted) {
    using Tol = ScaleFactorTolerances<Scalar>;
    const Vec3 now = p.x0.template head<3>();
    NodePositions at, prev_at;
    bool evaluated = false, prev_evaluated = false;
    for (int o = 0; o < scene.count; ++o) {
      const Pose<Scalar>& obstacle = scene.obstacle_poses[o];
      bool near = (now - obstacle.position).norm() <= ko_.options.activation_radius;
      for (int k = 0; k < kCoeffs && scene.obstacle_paths && !near; ++k)
        near = (now - obstacle_at(scene, o, k)).norm() <= ko_.options.activation_radius;
      if (!near) continue;
      if (!evaluated) at = node_positions(p), evaluated = true;
      // This obstacle's LPs share their matrix (the attitudes are the step's) and the factors of
      // their last basis: built at the first node that needs an LP.
      std::optional<detail::ScaleFactorPair<Fc, Fo, Scalar>> pair;
      // And every gradient g they found bounds s from below at every relative position d,
      // s(d) >= g . d (keepout.hpp; weak duality of the LP): a node that one of them puts above
      // s_thr, by more than the LPs' rounding, needs no LP, and the answer is the one its LP
      // would give (no row). Its warm basis is then left as it was, which changes no later LP's
      // result (scale_factor's result is the same from any start).
      Vec3 bounds[2 * kPoints];
      int num_bounds = 0;
      const auto found = [&](const Vec3& g) {
        if (g.squaredNorm() > 0) bounds[num_bounds++] = g;
      };
      // With the sample point, a node within the first period gets no row: the hold's position at
      // t0 + Ts takes its place (ConstraintPoints::kFlown).
      const bool sample = ko_.sample_point;
      for (int k = 0; k < kPoints; ++k) {
        if (k < kCoeffs ? k >= ko_.first_in_period : !sample) continue;
        bool has_row = false;
        for (int i = 0; i < num_added; ++i) has_row |= added[i].obstacle == o && added[i].node == k;
        if (has_row) continue;
        const Vec3 there = obstacle_at(scene, o, k), d = at.col(k) - there;
        if (scene.obstacle_radii &&
            d.norm() >= ko_.options.threshold * (scene.chaser_radius + scene.obstacle_radii[o]))
          continue;  // s >= s_thr without an LP (KeepOutScene::obstacle_radii)
        bool above = false;
        for (int i = 0; i < num_bounds && !above; ++i) {
          const Scalar rounding = Tol::active * (1 + bounds[i].norm() * d.norm());
          above = bounds[i].dot(d) >= ko_.options.threshold + rounding;
        }
        if (above) continue;  // s >= s_thr without an LP (an earlier LP's gradient)
        // s and ds/dr only: no contact-point search (scale_factor's contact_point); warm from
        // the basis this node had last time against this obstacle.
        // (scene.valid() checked the bodies and rotations once for the step.)
        if (!pair)
          pair.emplace(*scene.chaser, scene.chaser_attitude, scene.obstacles[o], obstacle.rotation);
        const auto sf = pair->solve(at.col(k), there, ko_.options.lp_iterations, false,
                                    basis(ko_.node_bases, o, k));
        if (sf.status != Status::kOptimal) return Status::kNumericalFailure;
        found(sf.ds_dr_chaser);
        if (!(sf.s < ko_.options.threshold)) continue;
        KeepOutCandidate<Scalar> c;
        c.s = sf.s, c.obstacle = o, c.node = k;
        for (int i = 0; i < 3; ++i) c.g[i] = sf.ds_dr_chaser(i);
        if (ko_.options.from_previous_plan && plan_.valid) {
          // Linearise where the previous plan had this node, if that was farther out: its facet
          // is the one the chaser is moving along (see KeepOutOptions::from_previous_plan).
          if (!prev_evaluated) prev_at = node_positions(plan_), prev_evaluated = true;
          const auto sp = pair->solve(prev_at.col(k), there, ko_.options.lp_iterations, false,
                                      basis(ko_.previous_bases, o, k));
          if (sp.status == Status::kOptimal) found(sp.ds_dr_chaser);
          if (sp.status == Status::kOptimal && sp.s > sf.s && sp.ds_dr_chaser.squaredNorm() > 0)
            for (int i = 0; i < 3; ++i) c.g[i] = sp.ds_dr_chaser(i);
        }
        if (sf.ds_dr_chaser.squaredNorm() > 0) wanted.offer(c);
        else ++wanted.overflow;
      }
    }
    return Status::kOptimal;
  }

  // Seeds the first solve with this step's keep-out rows from the last step's final set: its
  // keep-out members (the last rows at (last_obstacle, last_node)) where this step has a row for
  // the same obstacle and node, the others left out. s's seed is spent: its arrays hold this one.
  void seed_from_last(const int* last_obstacle, const int* last_node, Start& s) {
    const Members& last = ko_.final_set;
    const KeepOutCandidate<Scalar>* added = ko_.rows;
    int n = 0;
    for (int i = 0; i < last.count; ++i) {
      int row = last.row[i];
      if (row >= qp_.first_coupled()) {
        const int j = row - qp_.first_coupled();
        row = -1;
        for (int k = 0; k < qp_.num_coupled() && row < 0; ++k)
          if (added[k].obstacle == last_obstacle[j] && added[k].node == last_node[j])
            row = qp_.first_coupled() + k;
        if (row < 0) continue;
      }
      s.row[n] = row, s.side[n] = last.side[i], ++n;
    }
    qp_.seed(s.row, s.side, n);
  }

  // A plan's positions at its nodes, gamma_k alpha + h v0 (tau_k + 1) + x0 (every plan of this
  // configuration has the same horizon, so the same nodes).
  using NodePositions = Eigen::Matrix<Scalar, 3, kPoints>;
  NodePositions node_positions(const Plan<N, Q, Scalar>& p) const {
    NodePositions at = (ko_.nodes.template leftCols<kCoeffs>() * p.alpha.template leftCols<3>()).transpose();
    for (int k = 0; k < kPoints; ++k)
      at.col(k) += p.half_horizon * ko_.nodes(k, kCoeffs) * p.v0.template head<3>() + p.x0.template head<3>();
    return at;
  }

  // The warm-start basis of the LP of obstacle o at node k (null beyond the kept obstacles).
  using Bases = ScaleFactorBasis[kWarmObstacles][kPoints];
  static ScaleFactorBasis* basis(Bases& bases, int o, int k) {
    return o < kWarmObstacles ? &bases[o][k] : nullptr;
  }

  // Where obstacle o is at point k: on its path if the scene has paths, else at its pose. The
  // path has the nodes only; at the sample point (k = kCoeffs, t0 + Ts) it is interpolated
  // linearly in time between the pose (now) and the path's first node after t0 + Ts (configure),
  // so that a path that stays at the pose is the static obstacle to the bit.
  template <int Fc, int Fo>
  Vec3 obstacle_at(const KeepOutScene<Fc, Fo, Scalar>& scene, int o, int k) const {
    const Vec3& now = scene.obstacle_poses[o].position;
    if (!scene.obstacle_paths) return now;
    if (k < kCoeffs) return Eigen::Map<const Vec3>(scene.obstacle_paths + 3 * (o * kCoeffs + k));
    const Vec3 next = Eigen::Map<const Vec3>(scene.obstacle_paths + 3 * (o * kCoeffs + ko_.sample_from));
    return now + ko_.sample_weight * (next - now);
  }

  // The transcribed axes and the shared row matrix for options o (configure, plan_cost, assemble).
  static typename Transcription::RowMatrix transcribe(const Opts& o,
                                                      typename Transcription::Axis (&axes)[Q]) {
    const typename Transcription::Ops ops;
    for (int a = 0; a < Q; ++a) axes[a] = Transcription::axis(ops, o, a);
    return Transcription::rows(ops, o);
  }

  Qp qp_;
  Opts options_;
  Plan<N, Q, Scalar> plan_;
  int plan_age_ = 0;  // failed steps since plan_ was made
  // A working set kept for a later solve to start from (ActiveSetSolver::seed), in bytes where
  // the rows' indices fit (48 B -> 32 B at <3,3>): the members with rows below `end`, nothing
  // after a failure.
  using RowIndex = std::conditional_t<(kMaxRows + K < 256), std::uint8_t, std::int16_t>;
  static_assert(kVariables < 256 && kMaxRows + K < 32768, "Members' counts and indices");
  struct Members {
    std::uint8_t count = 0;  // <= kVariables
    RowIndex row[kVariables];
    std::int8_t side[kVariables];
    void keep(const ActiveSetSolver<typename Qp::Rows>& solver, Status status, int end) {
      count = 0;
      if (status != Status::kOptimal) return;
      for (int k = 0; k < solver.num_active(); ++k) {
        if (solver.member_row(k) >= end) continue;
        row[count] = static_cast<RowIndex>(solver.member_row(k));
        side[count] = static_cast<std::int8_t>(solver.member_side(k));
        ++count;
      }
    }
  };
  struct JumpStart : Members {
    bool positive[Q];
  };
  JumpStart jump_start_;
  Axes target_ = Axes::Zero(), target_velocity_ = Axes::Zero();  // the last plan's target
  // What keep-out rows need between steps; nothing without them (K = 0: 208 B less at <3,3>).
  struct KeepOutState {
    KeepOutOptions<Scalar> options;
    // Row k < kCoeffs: gamma(tau_k), the position at node k from alpha, then tau_k + 1; row
    // kCoeffs the same for the sample point (configure).
    Eigen::Matrix<Scalar, kPoints, kCoeffs + 1, Eigen::RowMajor> nodes;
    // With a sample-mean control under ConstraintPoints::kFlown the rows are at the nodes before
    // first_in_period (the rest lie within the first period; kCoeffs without the sample point)
    // and at the sample point (find_keepout_rows); an obstacle's path is interpolated there from
    // its pose towards node sample_from, by sample_weight (obstacle_at).
    bool sample_point = false;
    int first_in_period = kCoeffs;
    int sample_from = 0;
    Scalar sample_weight = 0;
    KeepOutCandidate<Scalar> rows[K > 0 ? K : 1];  // the last step's rows
    // Warm starts of the scale-factor LPs, per obstacle and node, at the plan's nodes and at the
    // previous plan's.
    ScaleFactorBasis node_bases[kWarmObstacles][kPoints], previous_bases[kWarmObstacles][kPoints];
    // The working sets the last step with keep-out rows ended its solves with, without the rows
    // and with them (used while the QP still holds those rows: step with a scene).
    Members free_set, final_set;
  };
  struct NoKeepOutState {};
  std::conditional_t<(K > 0), KeepOutState, NoKeepOutState> ko_;
  // The applied control from alpha, physical: T(-1) / h^2, or beta(tau_s) / (h Ts) (sample mean).
  Eigen::Matrix<Scalar, 1, kCoeffs> applied_;
};

}  // namespace mpc3
