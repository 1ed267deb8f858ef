// Integral Chebyshev Collocation transcription of one axis of the MPC problem (paper Sec. II,
// settled in DESIGN.md section 2) into the block QP of block_qp.hpp.
//
// Cost J = int_{t0}^{t0+dt} Wu u^2 + Wx (x - xt)^2 + Wv (v - vt)^2 dt
//        = h int_{-1}^{1} Wu_tau x''^2 + Wx (x - xt)^2 + Wv_tau (x' - x't)^2 dtau,   h = dt/2,
// with Wu_tau = Wu/h^4, Wv_tau = Wv/h^2 (physical units) or the weights as given (tau units).
// In Chebyshev coefficients x - xt = P_x alpha + C_z z, x' - x't = P_v alpha + D_z z with
// z = (x0 - xt, v0, vt), so with the integral form K (exact or Fejer):
//   H = 2h (Wu_tau P_u'K P_u + Wx P_x'K P_x + Wv_tau P_v'K P_v),
//   F = 2h (Wx P_x'K C_z + Wv_tau P_v'K D_z),   constant = h z'(Wx C_z'K C_z + Wv_tau D_z'K D_z) z.
//
// Rows of each axis (RB = 2N + 4): control at the N+1 nodes, the applied control, velocity at
// the N+1 nodes, velocity at t0 + Ts. The applied control is u(t0) = T(-1) alpha / h^2, or with
// AppliedControl::kSampleMean and a control period Ts > 0 the mean over the period,
// (v(t0 + Ts) - v0) / Ts = beta(tau_s) alpha / (h Ts) with tau_s = 2 Ts / dt - 1. The last two
// kinds of rows have bounds +-inf under ConstraintPoints::kNodes, and the velocity row at t0 + Ts
// also without a period. ConstraintPoints::kFlown with the sample mean withdraws the velocity
// rows of the nodes within the first period too (node_within_first_period). (The velocity at
// tau = -1 is the measured v0, not a decision, so it gets no row.) Physical units: the rows read
// u and v; tau units: h^2 u and h v, as in the paper.
#pragma once

#include "block_qp.hpp"
#include "chebyshev.hpp"
#include "options.hpp"

namespace mpc3 {

namespace detail {

using DynamicRowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// out += scale a' K b for a (s x m), K (s x s), b (s x c): the integral forms of the cost. Set-up
// code with runtime sizes, so one body serves every order (README, "Build times").
inline void add_form(const Eigen::Ref<const DynamicRowMajor>& a, const Eigen::Ref<const DynamicRowMajor>& K,
                     const Eigen::Ref<const DynamicRowMajor>& b, double scale,
                     Eigen::Ref<DynamicRowMajor> out) {
  if (scale == 0) return;
  for (int i = 0; i < a.cols(); ++i)
    for (int j = 0; j < b.cols(); ++j) {
      double sum = 0;
      for (int r = 0; r < K.rows(); ++r) {
        double kb = 0;
        for (int c = 0; c < K.cols(); ++c) kb += K(r, c) * b(c, j);
        sum += a(r, i) * kb;
      }
      out(i, j) += scale * sum;
    }
}

}  // namespace detail

template <int N>
struct IccTranscription {
  static constexpr int kCoeffs = N + 1;
  static constexpr int kRowsPerAxis = 2 * N + 4;
  static constexpr int kAppliedRow = N + 1;         // the applied control (u(t0) or sample mean)
  static constexpr int kVelocityRow0 = N + 2;       // first velocity row (at the nodes)
  static constexpr int kSampleVelocityRow = 2 * N + 3;  // velocity at t0 + Ts
  using Ops = ChebyshevOperators<N, double>;
  using Axis = AxisProblem<kCoeffs, kRowsPerAxis>;
  using RowMatrix = Eigen::Matrix<double, kRowsPerAxis, kCoeffs, Eigen::RowMajor>;

  template <int Q, typename S>
  static RowMatrix rows(const Ops& ops, const Options<Q, S>& o) {
    const double h = double(o.horizon) / 2, ts = double(o.control_period);
    const double su = o.units == Units::kPhysical ? 1 / (h * h) : 1;
    const double sv = o.units == Units::kPhysical ? 1 / h : 1;
    // Without a period the sample rows sit at t0 (beta(-1) = 0: a zero row, never active).
    const typename Ops::Row beta_s = ops.beta_at(2 * ts / double(o.horizon) - 1);
    RowMatrix c;
    c.template topRows<kCoeffs>() = su * ops.T;
    // h^2 u_mean = h^2 beta(tau_s) alpha / (h Ts): the same scale as the rows above.
    c.row(kAppliedRow) = o.sample_mean() ? (su * h / ts) * beta_s : su * ops.T_start;
    c.template block<kCoeffs, kCoeffs>(kVelocityRow0, 0) = sv * ops.beta;
    c.row(kSampleVelocityRow) = sv * beta_s;
    return c;
  }

  template <int Q, typename S>
  static Axis axis(const Ops& ops, const Options<Q, S>& o, int a) {
    const double h = double(o.horizon) / 2;
    const bool phys = o.units == Units::kPhysical;
    const double wu = phys ? double(o.control_weight(a)) / (h * h * h * h) : double(o.control_weight(a));
    const double wx = double(o.position_weight(a));
    const double wv = phys ? double(o.velocity_weight(a)) / (h * h) : double(o.velocity_weight(a));
    const typename Ops::SeriesForm& K = o.quadrature == Quadrature::kExact ? ops.exact_form : ops.fejer_form;
    const auto& Pu = ops.control_series;
    const auto& Pv = ops.velocity_series;
    const auto& Px = ops.position_series;

    Eigen::Matrix<double, Ops::kSeries, 3, Eigen::RowMajor> Cz, Dz;
    Cz.setZero(), Dz.setZero();
    Cz(0, 0) = 1;                 // x(-1) - xt
    Cz(0, 1) = h, Cz(1, 1) = h;   // x'(-1) (tau + 1)
    Dz(0, 1) = h, Dz(0, 2) = -h;  // x'(-1) - x't

    Axis p;
    Eigen::Matrix<double, kCoeffs, 3, Eigen::RowMajor> F;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c0;
    p.H.setZero(), F.setZero(), c0.setZero();
    detail::add_form(Pu, K, Pu, 2 * h * wu, p.H);
    detail::add_form(Px, K, Px, 2 * h * wx, p.H);
    detail::add_form(Pv, K, Pv, 2 * h * wv, p.H);
    detail::add_form(Px, K, Cz, 2 * h * wx, F);
    detail::add_form(Pv, K, Dz, 2 * h * wv, F);
    detail::add_form(Cz, K, Cz, h * wx, c0);
    detail::add_form(Dz, K, Dz, h * wv, c0);
    p.F = F, p.cost0 = c0;

    const double sv = phys ? 1 : h;
    for (int r = 0; r < kRowsPerAxis; ++r) {
      const bool vel = r >= kVelocityRow0;
      p.v0_shift(r) = vel ? -sv : 0;  // velocity rows bound beta alpha by v_max - v0
      p.softness(r) = vel ? double(o.v_softness(a)) : double(o.u_softness(a));
    }
    bounds(o, a, p.lo, p.hi);
    return p;
  }

  // The rows' bounds of axis a from o's limits (before the state's shift): what a change of the
  // limits alone changes (Controller::set_limits).
  template <int Q, typename Scalar>
  static void bounds(const Options<Q, Scalar>& o, int a, Eigen::Matrix<double, kRowsPerAxis, 1>& lo,
                     Eigen::Matrix<double, kRowsPerAxis, 1>& hi) {
    const bool phys = o.units == Units::kPhysical;
    const double h = double(o.horizon) / 2;
    const double su = phys ? 1 : h * h, sv = phys ? 1 : h;
    const double inf = std::numeric_limits<double>::infinity();
    for (int r = 0; r < kRowsPerAxis; ++r) {
      const bool vel = r >= kVelocityRow0;
      lo(r) = (vel ? sv : su) * (vel ? double(o.v_min(a)) : double(o.u_min(a)));
      hi(r) = (vel ? sv : su) * (vel ? double(o.v_max(a)) : double(o.u_max(a)));
    }
    const bool nodes_only = o.constraint_points == ConstraintPoints::kNodes;
    if (nodes_only) lo(kAppliedRow) = -inf, hi(kAppliedRow) = inf;
    if (nodes_only || !(o.control_period > 0))
      lo(kSampleVelocityRow) = -inf, hi(kSampleVelocityRow) = inf;
    if (o.constraint_points == ConstraintPoints::kFlown && o.sample_mean())
      for (int k = 0; k < kCoeffs; ++k)
        if (node_within_first_period(o, k))
          lo(kVelocityRow0 + k) = -inf, hi(kVelocityRow0 + k) = inf;
  }

  // True if node k lies within (t0, t0 + Ts): under ConstraintPoints::kFlown with a sample-mean
  // control its velocity row is withdrawn. There a zero-order hold flies a velocity linear from
  // v0 to v(t0 + Ts), which the sample velocity row bounds, never the plan's; and the node's row,
  // nearly parallel to the one at t0 + Ts, took turns with it in a cruise at the limit (two
  // active-set changes each time: 0.86 a step in bench/m7's loop, 0.20 without it). The node's
  // control row stays: without it the plan bought its cost down with controls of 1e4 times the
  // limit within the period, which no hold flies.
  // (With keep-out, the controller gives these nodes no row either: controller.hpp.)
  template <int Q, typename Scalar>
  static bool node_within_first_period(const Options<Q, Scalar>& o, int k) {
    return within_first_period(o, cheb::node(k, kCoeffs));
  }
  template <int Q, typename Scalar>
  static bool within_first_period(const Options<Q, Scalar>& o, double tau) {
    return double(o.horizon) / 2 * (tau + 1) < double(o.control_period);
  }
};

// Writes the dense QP of block_qp.hpp's shape for z (3 x Q), variable order [axis 1, ..., axis Q,
// slack], rows grouped by axis, then (mu > 0) the slack row s >= 0: H (nv x nv), f (nv), A (nr x
// nv), lo, hi (nr), constant; row-major, any output may be null. Shared by the controller and the
// baseline for inspection and tests.
template <int NB, int RB, int Q, typename Axis, typename RowMatrix, typename Z>
void assemble_dense(const Axis* axes, const RowMatrix& C, double rho, double mu, const Z& z,
                    double* H, double* f, double* A, double* lo, double* hi, double* constant) {
  const int nv = NB * Q + 1, slack = NB * Q;
  if (H) {
    for (int i = 0; i < nv * nv; ++i) H[i] = 0;
    for (int a = 0; a < Q; ++a)
      for (int i = 0; i < NB; ++i)
        for (int j = 0; j < NB; ++j) H[(a * NB + i) * nv + a * NB + j] = axes[a].H(i, j);
    H[slack * nv + slack] = rho;
  }
  double c0 = 0;
  for (int a = 0; a < Q; ++a) {
    const Eigen::Vector3d za(double(z(0, a)), double(z(1, a)), double(z(2, a)));
    c0 += za.dot(axes[a].cost0 * za);
    if (f) {
      const Eigen::Matrix<double, NB, 1> fa = axes[a].F * za;
      for (int i = 0; i < NB; ++i) f[a * NB + i] = fa(i);
    }
    for (int r = 0; r < RB; ++r) {
      const int row = a * RB + r;
      if (A) {
        for (int j = 0; j < nv; ++j) A[row * nv + j] = 0;
        for (int j = 0; j < NB; ++j) A[row * nv + a * NB + j] = C(r, j);
        A[row * nv + slack] = -axes[a].softness(r);  // softness column; the lower side reads +s
      }
      if (lo) lo[row] = axes[a].lo(r) + axes[a].v0_shift(r) * za(1);
      if (hi) hi[row] = axes[a].hi(r) + axes[a].v0_shift(r) * za(1);
    }
  }
  if (f) f[slack] = mu;
  if (mu > 0) {  // a row of softness 1 without coefficients: its lower side reads s >= 0
    const int row = RB * Q;
    if (A) {
      for (int j = 0; j < nv; ++j) A[row * nv + j] = 0;
      A[row * nv + slack] = -1;
    }
    if (lo) lo[row] = 0;
    if (hi) hi[row] = std::numeric_limits<double>::infinity();
  }
  if (constant) *constant = c0;
}

}  // namespace mpc3
