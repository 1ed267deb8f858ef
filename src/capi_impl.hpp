// Internal to the C API: type-erased controllers behind the opaque handles, one explicit
// instantiation per compiled size (size_instances.cpp, one unit per order), and the
// conversion of mpc3_options. Nothing here crosses the C boundary.
#pragma once

#include <mpc3/mpc3.hpp>

#include "mpc3.h"

namespace mpc3 {
namespace capi {

inline mpc3_status to_c(Status s) { return static_cast<mpc3_status>(static_cast<int>(s)); }

using Poly = Polytope<MPC3_MAX_FACES, double>;
}  // namespace capi

// The scale factor at the C API's face capacity is compiled once (scale_factor_c.cpp), not in
// every controller size's translation unit.
extern template ScaleFactorResult<MPC3_MAX_FACES, MPC3_MAX_FACES, double> scale_factor(
    const capi::Poly&, const Pose<double>&, const capi::Poly&, const Pose<double>&, int, bool,
    ScaleFactorBasis*);

namespace capi {

inline bool finite_array(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// False for an invalid polytope (mpc3::Polytope's checks, including the face count).
inline bool make_polytope(const double* A, const double* b, int faces, Poly& out) {
  if (faces < MPC3_MIN_FACES || faces > MPC3_MAX_FACES) return false;
  out = Poly::from_halfspaces(A, b, faces);
  return out.valid();
}
inline bool polytope_from_struct(const mpc3_polytope& p, Poly& out) {
  return make_polytope(p.normals, p.offsets, p.num_faces, out);
}
// position (3) then w, x, y, z; false for a non-finite or non-unit quaternion.
inline bool pose_from_quaternion(const double* pose, Pose<double>& out) {
  if (!finite_array(pose, 7)) return false;
  out = Pose<double>::from_quaternion(Eigen::Vector3d(pose[0], pose[1], pose[2]), pose[3], pose[4],
                                      pose[5], pose[6]);
  return out.valid();
}

// NULL arrays take the defaults of Options. Returns false if an enum field is out of range.
template <int Q>
bool to_options(const mpc3_options& c, Options<Q, double>& o) {
  o = Options<Q, double>();
  o.horizon = c.horizon;
  auto copy = [](const double* src, typename Options<Q, double>::Axes& dst) {
    if (src)
      for (int a = 0; a < Q; ++a) dst(a) = src[a];
  };
  copy(c.control_weight, o.control_weight);
  copy(c.position_weight, o.position_weight);
  copy(c.velocity_weight, o.velocity_weight);
  copy(c.u_min, o.u_min);
  copy(c.u_max, o.u_max);
  copy(c.v_min, o.v_min);
  copy(c.v_max, o.v_max);
  copy(c.u_softness, o.u_softness);
  copy(c.v_softness, o.v_softness);
  o.slack_weight = c.slack_weight;
  o.slack_linear_weight = c.slack_linear_weight;
  if (c.quadrature < 0 || c.quadrature > 1 || c.units < 0 || c.units > 1 ||
      c.constraint_points < 0 || c.constraint_points > 2)
    return false;
  o.quadrature = static_cast<Quadrature>(c.quadrature);
  o.units = static_cast<Units>(c.units);
  o.constraint_points = static_cast<ConstraintPoints>(c.constraint_points);
  o.warm_start = c.warm_start != 0;
  o.max_iterations = c.max_iterations;
  if (c.applied_control < 0 || c.applied_control > 1 || c.fallback < 0 || c.fallback > 1)
    return false;
  o.control_period = c.control_period;
  o.applied_control = static_cast<AppliedControl>(c.applied_control);
  o.fallback = static_cast<Fallback>(c.fallback);
  return o.valid();
}

template <int Q>
Eigen::Matrix<double, Q, 1> axes(const double* p) {
  return Eigen::Map<const Eigen::Matrix<double, Q, 1>>(p);
}

// What the C functions need from a controller or a baseline of any size.
struct MpcBase {
  // Held and deleted through MpcBase*, never copied: copies would slice.
  MpcBase() = default;
  MpcBase(const MpcBase&) = delete;
  MpcBase& operator=(const MpcBase&) = delete;
  MpcBase(MpcBase&&) = delete;
  MpcBase& operator=(MpcBase&&) = delete;
  virtual ~MpcBase() = default;
  virtual int q() const = 0;
  virtual int variables() const = 0;
  virtual int rows() const = 0;
  virtual mpc3_status configure(const mpc3_options& o) = 0;
  virtual void reset() = 0;
  virtual mpc3_status set_limits(const double*, const double*, const double*, const double*) {
    return MPC3_INVALID_DATA;
  }
  virtual mpc3_status step(const double* x, const double* v, const double* xt, const double* vt,
                           double* u, int* iterations) = 0;
  virtual mpc3_status plan(double* coefficients, double* slack) const = 0;
  // Controller only (the baseline returns MPC3_INVALID_DATA / does nothing).
  virtual mpc3_status evaluate(double, double*, double*, double*) const { return MPC3_INVALID_DATA; }
  virtual mpc3_status plan_cost(double*) const { return MPC3_INVALID_DATA; }
  virtual void qp(const double*, const double*, const double*, const double*, double*, double*,
                  double*, double*, double*, double*) const {}
  virtual int keepout_capacity() const { return 0; }
  virtual int keepout_obstacles() const { return 0; }
  virtual mpc3_status set_keepout(const mpc3_keepout_options&, const Poly&, const Poly*, int) {
    return MPC3_UNSUPPORTED_SIZE;
  }
  virtual mpc3_status step_keepout(const double*, const double*, const double*, const double*,
                                   const double*, const double*, const double*, double*,
                                   mpc3_step_info*) {
    return MPC3_UNSUPPORTED_SIZE;
  }
  virtual mpc3_status keepout_row(int, int*, int*, double*, double*) const {
    return MPC3_INVALID_DATA;
  }
  virtual void step_info(mpc3_step_info* out) const { *out = mpc3_step_info{0, 0, 0, 0, 0}; }
};

template <typename Result>
mpc3_step_info info_of(const Result& r) {
  return mpc3_step_info{r.iterations, r.keepout_rows, r.keepout_dropped,
                        static_cast<int>(r.source), r.plan_age};
}

inline KeepOutOptions<double> to_keepout(const mpc3_keepout_options& c) {
  KeepOutOptions<double> k;
  k.enabled = c.enabled != 0;
  k.threshold = c.threshold;
  k.activation_radius = c.activation_radius;
  k.softness = c.softness;
  k.passes = c.passes;
  k.from_previous_plan = c.from_previous_plan != 0;
  k.lp_iterations = c.lp_iterations;
  return k;
}

template <typename Mpc, int Q>
mpc3_status step_impl(Mpc& m, const double* x, const double* v, const double* xt, const double* vt,
                      double* u, int* iterations, mpc3_step_info* info = nullptr) {
  const Eigen::Matrix<double, Q, 1> target_v =
      vt ? axes<Q>(vt) : Eigen::Matrix<double, Q, 1>::Zero().eval();
  const auto r = m.step(axes<Q>(x), axes<Q>(v), axes<Q>(xt), target_v);
  if (r.status == Status::kInvalidData) return MPC3_INVALID_DATA;
  for (int a = 0; a < Q; ++a) u[a] = r.control(a);
  if (iterations) *iterations = r.iterations;
  if (info) *info = info_of(r);
  return to_c(r.status);
}

// Keep-out rows of a compiled controller: two obstacles' worth of nodes for q >= 3.
template <int N, int Q>
constexpr int kKeepOutRows = Q >= 3 ? 2 * (N + 1) : 0;

template <int N, int Q>
struct ControllerImpl final : MpcBase {
  static constexpr int K = kKeepOutRows<N, Q>;
  Controller<N, Q, double, K> c;
  Poly chaser;
  Poly obstacles[MPC3_MAX_OBSTACLES];
  double chaser_radius = 0, obstacle_radii[MPC3_MAX_OBSTACLES] = {};  // circumradii, for the
  int num_obstacles = 0;                                              // LP-free far test
  mpc3_step_info last{0, 0, 0, 0, 0};  // of the last step that got past the argument checks

  int keepout_capacity() const override { return K; }
  mpc3_status set_limits(const double* u_min, const double* u_max, const double* v_min,
                         const double* v_max) override {
    return to_c(c.set_limits(axes<Q>(u_min), axes<Q>(u_max), axes<Q>(v_min), axes<Q>(v_max)));
  }
  int keepout_obstacles() const override { return c.keepout().enabled ? num_obstacles : 0; }
  mpc3_status set_keepout(const mpc3_keepout_options& co, const Poly& ch, const Poly* obs,
                          int n) override {
    const KeepOutOptions<double> k = to_keepout(co);
    if (K == 0 && k.enabled) return MPC3_UNSUPPORTED_SIZE;
    if (c.set_keepout(k) != Status::kOptimal) return MPC3_INVALID_DATA;
    chaser = ch;
    chaser_radius = ch.circumradius();
    for (int i = 0; i < n; ++i) obstacles[i] = obs[i], obstacle_radii[i] = obs[i].circumradius();
    num_obstacles = n;
    return MPC3_OPTIMAL;
  }
  mpc3_status step_keepout(const double* x, const double* v, const double* xt, const double* vt,
                           const double* attitude, const double* poses, const double* paths,
                           double* u, mpc3_step_info* info) override {
    if (info) *info = mpc3_step_info{0, 0, 0, MPC3_CONTROL_ZERO, 0};
    if (!c.keepout().enabled) {
      const mpc3_status s = step(x, v, xt, vt, u, nullptr);
      if (info && s != MPC3_INVALID_DATA) *info = last;
      return s;
    }
    if constexpr (K > 0) {
      KeepOutScene<MPC3_MAX_FACES, MPC3_MAX_FACES, double> scene;
      Pose<double> obstacle_poses[MPC3_MAX_OBSTACLES];
      if (attitude) {
        const double q7[7] = {0, 0, 0, attitude[0], attitude[1], attitude[2], attitude[3]};
        Pose<double> p;
        if (!pose_from_quaternion(q7, p)) return MPC3_INVALID_DATA;
        scene.chaser_attitude = p.rotation;
      }
      for (int i = 0; i < num_obstacles; ++i)
        // NOLINTNEXTLINE(bugprone-implicit-widening-of-multiplication-result): i < 4 obstacles
        if (!pose_from_quaternion(poses + 7 * i, obstacle_poses[i])) return MPC3_INVALID_DATA;
      scene.chaser = &chaser;
      scene.obstacles = obstacles;
      scene.obstacle_poses = obstacle_poses;
      scene.count = num_obstacles;
      scene.obstacle_paths = paths;
      scene.chaser_radius = chaser_radius;
      scene.obstacle_radii = obstacle_radii;
      const Eigen::Matrix<double, Q, 1> target_v =
          vt ? axes<Q>(vt) : Eigen::Matrix<double, Q, 1>::Zero().eval();
      const auto r = c.step(axes<Q>(x), axes<Q>(v), axes<Q>(xt), target_v, scene);
      if (r.status == Status::kInvalidData) return MPC3_INVALID_DATA;
      for (int a = 0; a < Q; ++a) u[a] = r.control(a);
      last = info_of(r);
      if (info) *info = last;
      return to_c(r.status);
    }
    return MPC3_UNSUPPORTED_SIZE;  // not reached: keep-out cannot be enabled without rows
  }
  mpc3_status keepout_row(int i, int* obstacle, int* node, double* s, double* g) const override {
    if (i < 0 || i >= c.num_keepout_rows()) return MPC3_INVALID_DATA;
    const auto& r = c.keepout_row(i);
    if (obstacle) *obstacle = r.obstacle;
    if (node) *node = r.node;
    if (s) *s = r.s;
    if (g)
      for (int k = 0; k < 3; ++k) g[k] = r.g[k];
    return MPC3_OPTIMAL;
  }

  int q() const override { return Q; }
  int variables() const override { return Controller<N, Q>::kVariables; }
  int rows() const override { return c.rows(); }
  mpc3_status configure(const mpc3_options& co) override {
    Options<Q, double> o;
    if (!to_options<Q>(co, o)) return MPC3_INVALID_DATA;
    const mpc3_status st = to_c(c.configure(o));
    if (st == MPC3_OPTIMAL) last = mpc3_step_info{0, 0, 0, 0, 0};
    return st;
  }
  void reset() override { c.reset(); }
  mpc3_status step(const double* x, const double* v, const double* xt, const double* vt, double* u,
                   int* iterations) override {
    return step_impl<Controller<N, Q, double, K>, Q>(c, x, v, xt, vt, u, iterations, &last);
  }
  void step_info(mpc3_step_info* out) const override { *out = last; }
  mpc3_status plan(double* alpha, double* slack) const override {
    if (!c.plan().valid) return MPC3_INVALID_DATA;
    for (int a = 0; a < Q; ++a)
      for (int j = 0; j <= N; ++j) alpha[a * (N + 1) + j] = c.plan().alpha(j, a);
    if (slack) *slack = c.plan().slack;
    return MPC3_OPTIMAL;
  }
  mpc3_status evaluate(double t, double* x, double* v, double* u) const override {
    if (!c.plan().valid || !(t >= 0 && t <= c.options().horizon)) return MPC3_INVALID_DATA;
    const auto& p = c.plan();
    const Eigen::Matrix<double, Q, 1> px = p.position(t), pv = p.velocity(t), pu = p.control(t);
    for (int a = 0; a < Q; ++a) {
      if (x) x[a] = px(a);
      if (v) v[a] = pv(a);
      if (u) u[a] = pu(a);
    }
    return MPC3_OPTIMAL;
  }
  mpc3_status plan_cost(double* out) const override {
    if (!c.plan().valid) return MPC3_INVALID_DATA;
    *out = c.plan_cost();
    return MPC3_OPTIMAL;
  }
  void qp(const double* x, const double* v, const double* xt, const double* vt, double* H,
          double* f, double* A, double* lo, double* hi, double* constant) const override {
    const Eigen::Matrix<double, Q, 1> target_v =
        vt ? axes<Q>(vt) : Eigen::Matrix<double, Q, 1>::Zero().eval();
    c.assemble(axes<Q>(x), axes<Q>(v), axes<Q>(xt), target_v, H, f, A, lo, hi, constant);
  }
};

template <int P, int Q>
struct DiscreteImpl final : MpcBase {
  DiscreteMpc<P, Q, double> m;
  int q() const override { return Q; }
  int variables() const override { return DiscreteMpc<P, Q>::kVariables; }
  int rows() const override { return m.rows(); }
  mpc3_status configure(const mpc3_options& co) override {
    Options<Q, double> o;
    if (!to_options<Q>(co, o)) return MPC3_INVALID_DATA;
    return to_c(m.configure(o));
  }
  void reset() override { m.reset(); }
  mpc3_status step(const double* x, const double* v, const double* xt, const double* vt, double* u,
                   int* iterations) override {
    return step_impl<DiscreteMpc<P, Q>, Q>(m, x, v, xt, vt, u, iterations);
  }
  mpc3_status plan(double* controls, double* slack) const override {
    if (!m.has_plan()) return MPC3_INVALID_DATA;
    for (int a = 0; a < Q; ++a)
      for (int i = 0; i < P; ++i) controls[a * P + i] = m.controls()(i, a);
    if (slack) *slack = m.slack();
    return MPC3_OPTIMAL;
  }
};

// One explicit specialisation per compiled size, in size_instances.cpp (compile time, DESIGN.md 7).
template <int N, int Q>
MpcBase* create_controller();
template <int P, int Q>
MpcBase* create_discrete();

}  // namespace capi
}  // namespace mpc3
