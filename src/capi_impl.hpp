// Internal to the C API: type-erased controllers behind the opaque handles, one explicit
// instantiation per compiled size (controller_instance.cpp, discrete_instance.cpp), and the
// conversion of mpc3_options. Nothing here crosses the C boundary.
#pragma once

#include <mpc3/mpc3.hpp>

#include "mpc3.h"

namespace mpc3 {
namespace capi {

inline mpc3_status to_c(Status s) { return static_cast<mpc3_status>(static_cast<int>(s)); }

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
  if (c.quadrature < 0 || c.quadrature > 1 || c.units < 0 || c.units > 1 ||
      c.constraint_points < 0 || c.constraint_points > 1)
    return false;
  o.quadrature = static_cast<Quadrature>(c.quadrature);
  o.units = static_cast<Units>(c.units);
  o.constraint_points = static_cast<ConstraintPoints>(c.constraint_points);
  o.warm_start = c.warm_start != 0;
  o.max_iterations = c.max_iterations;
  return o.valid();
}

template <int Q>
Eigen::Matrix<double, Q, 1> axes(const double* p) {
  return Eigen::Map<const Eigen::Matrix<double, Q, 1>>(p);
}

// What the C functions need from a controller or a baseline of any size.
struct MpcBase {
  virtual ~MpcBase() = default;
  virtual int q() const = 0;
  virtual int variables() const = 0;
  virtual int rows() const = 0;
  virtual mpc3_status configure(const mpc3_options& o) = 0;
  virtual void reset() = 0;
  virtual mpc3_status step(const double* x, const double* v, const double* xt, const double* vt,
                           double* u, int* iterations) = 0;
  virtual mpc3_status plan(double* coefficients, double* slack) const = 0;
  // Controller only (the baseline returns MPC3_INVALID_DATA / does nothing).
  virtual mpc3_status evaluate(double, double*, double*, double*) const { return MPC3_INVALID_DATA; }
  virtual mpc3_status plan_cost(double*) const { return MPC3_INVALID_DATA; }
  virtual void qp(const double*, const double*, const double*, const double*, double*, double*,
                  double*, double*, double*, double*) const {}
};

template <typename Mpc, int Q>
mpc3_status step_impl(Mpc& m, const double* x, const double* v, const double* xt, const double* vt,
                      double* u, int* iterations) {
  const Eigen::Matrix<double, Q, 1> target_v =
      vt ? axes<Q>(vt) : Eigen::Matrix<double, Q, 1>::Zero().eval();
  const auto r = m.step(axes<Q>(x), axes<Q>(v), axes<Q>(xt), target_v);
  if (r.status == Status::kInvalidData) return MPC3_INVALID_DATA;
  for (int a = 0; a < Q; ++a) u[a] = r.control(a);
  if (iterations) *iterations = r.iterations;
  return to_c(r.status);
}

template <int N, int Q>
struct ControllerImpl final : MpcBase {
  Controller<N, Q, double> c;
  int q() const override { return Q; }
  int variables() const override { return Controller<N, Q>::kVariables; }
  int rows() const override { return Controller<N, Q>::kRows; }
  mpc3_status configure(const mpc3_options& co) override {
    Options<Q, double> o;
    if (!to_options<Q>(co, o)) return MPC3_INVALID_DATA;
    return to_c(c.configure(o));
  }
  void reset() override { c.reset(); }
  mpc3_status step(const double* x, const double* v, const double* xt, const double* vt, double* u,
                   int* iterations) override {
    return step_impl<Controller<N, Q>, Q>(c, x, v, xt, vt, u, iterations);
  }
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
  int rows() const override { return DiscreteMpc<P, Q>::kRows; }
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

// One explicit instantiation each, in its own translation unit (compile time, DESIGN.md 7).
template <int N, int Q>
MpcBase* create_controller();
template <int P, int Q>
MpcBase* create_discrete();

}  // namespace capi
}  // namespace mpc3
