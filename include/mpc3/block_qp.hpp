// The QP shape shared by the Chebyshev controller and the discrete baseline: Q independent axes of
// NB variables each plus one shared slack (weight rho), H block-diagonal, and per axis the same RB
// constraint rows C acting on that axis's variables, every row softened by its own column on the
// slack. Per step only the linear term and the bounds move, both affine in z = (x0 - xt, v0, vt):
//     f_a = F_a z_a,   lo/hi_a = lo/hi_a(0) + shift * v0_a.
// Stored (DESIGN.md section 3: exploit the structure), with H_a = L_a L_a': per axis L_a^-T (to
// recover alpha), the transformed rows G_a = C L_a^-T scaled to unit norm with their bounds, and
// the map L_a^-1 F_a; never the dense (RB Q) x (NB Q + 1) matrix.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "active_set.hpp"
#include "cholesky.hpp"

namespace mpc3 {

// Row-major storage for matrices with more than one column (Eigen rejects row-major columns).
template <int Cols>
constexpr int kRowMajor = Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor;

// One axis of the QP in double, as built at configure time by a transcription.
template <int NB, int RB>
struct AxisProblem {
  Eigen::Matrix<double, NB, NB, Eigen::RowMajor> H;
  Eigen::Matrix<double, NB, 3> F;  // f = F z
  Eigen::Matrix<double, RB, 1> lo, hi, v0_shift, softness;
  Eigen::Matrix<double, 3, 3> cost0;  // constant of the cost: z' cost0 z (for inspection)
};

// Rows provider: row i belongs to axis i / RB. Upper side [G_r, -s_r], lower side [-G_r, -s_r]
// (the slack relaxes both bounds), s_r = softness / sqrt(rho).
template <int NB, int RB, int Q, typename S>
class BlockRows {
 public:
  using Scalar = S;
  static constexpr int kMaxVars = NB * Q + 1;
  static constexpr int kMaxRows = RB * Q;
  static constexpr int kSlack = NB * Q;
  using Block = Eigen::Matrix<S, RB, NB, kRowMajor<NB>>;
  using Seg = Eigen::Map<const Eigen::Matrix<S, NB, 1>>;

  int rows() const { return kMaxRows; }
  int vars() const { return kMaxVars; }

  bool sides_differ(int i) const { return soft_[i / RB](i % RB) != 0; }
  S inv_norm(int) const { return 1; }  // rows are stored normalised (BlockQp::set_axis)
  S shared(int i, const S* u) const { return -soft_[i / RB](i % RB) * u[kSlack]; }
  void products(const S* u, S* out) const {
    for (int a = 0; a < Q; ++a)
      Eigen::Map<Eigen::Matrix<S, RB, 1>>(out + a * RB) =
          g_[a].lazyProduct(Eigen::Map<const Eigen::Matrix<S, NB, 1>>(u + a * NB));
  }

  S dot(int i, int side, const S* u) const {
    const int a = i / RB, r = i % RB;
    const S g = g_[a].row(r).dot(Seg(u + a * NB).transpose());
    return (side < 0 ? -g : g) - soft_[a](r) * u[kSlack];
  }
  void axpy(int i, int side, S c, S* u) const {
    const int a = i / RB, r = i % RB;
    Eigen::Map<Eigen::Matrix<S, NB, 1>>(u + a * NB) += (side < 0 ? -c : c) * g_[a].row(r).transpose();
    u[kSlack] -= c * soft_[a](r);
  }
  S inner(int i, int si, int j, int sj) const {
    const int a = i / RB, r = i % RB, b = j / RB, t = j % RB;
    S s = soft_[a](r) * soft_[b](t);
    if (a == b) {
      const S g = g_[a].row(r).dot(g_[a].row(t));
      s += si * sj < 0 ? -g : g;
    }
    return s;
  }

  Block g_[Q];
  Eigen::Matrix<S, RB, 1> soft_[Q];
};

template <int NB, int RB, int Q, typename S>
class BlockQp {
 public:
  using Rows = BlockRows<NB, RB, Q, S>;
  using Axis = AxisProblem<NB, RB>;
  static constexpr int kVars = NB * Q + 1;
  static constexpr int kRows = RB * Q;
  using RowMatrix = Eigen::Matrix<double, RB, NB, kRowMajor<NB>>;
  using Coeffs = Eigen::Matrix<S, NB, 1>;

  // True if H_a is numerically positive definite (checked before anything is changed).
  static bool axis_ok(const Axis& p) {
    Eigen::Matrix<double, NB, NB, Eigen::RowMajor> l = p.H;
    return cholesky_in_place(l.data(), NB, NB, 1e-13);
  }

  // Stores axis a. Call only after axis_ok(p).
  void set_axis(int a, const Axis& p, const RowMatrix& C, double rho) {
    Eigen::Matrix<double, NB, NB, Eigen::RowMajor> l = p.H;
    cholesky_in_place(l.data(), NB, NB, 1e-13);
    // Row r of the transformed problem is [L^-1 c_r, -s_r/sqrt(rho)] <= hi_r + ...; each is scaled
    // to unit norm (with its bounds), so violations compare as distances and tolerances are
    // relative to a common scale.
    RowMatrix g = C;
    Eigen::Matrix<double, RB, 1> soft = p.softness / std::sqrt(rho), scale;
    for (int r = 0; r < RB; ++r) {
      Eigen::Matrix<double, NB, 1> c = g.row(r).transpose();
      lower_solve(l.data(), NB, NB, c.data());
      const double n = std::sqrt(c.squaredNorm() + soft(r) * soft(r));
      scale(r) = n > 0 ? 1 / n : 1;
      g.row(r) = scale(r) * c.transpose();
      soft(r) *= scale(r);
    }
    rows_.g_[a] = g.template cast<S>();
    rows_.soft_[a] = soft.template cast<S>();
    Eigen::Matrix<double, NB, NB, Eigen::RowMajor> rinv_t = Eigen::Matrix<double, NB, NB, Eigen::RowMajor>::Identity();
    for (int k = 0; k < NB; ++k) {  // columns of L^-T
      Eigen::Matrix<double, NB, 1> e = rinv_t.col(k);
      lower_transpose_solve(l.data(), NB, NB, e.data());
      rinv_t.col(k) = e;
    }
    rinv_t_[a] = rinv_t.template cast<S>();
    Eigen::Matrix<double, NB, 3> vz = p.F;
    for (int k = 0; k < 3; ++k) lower_solve(l.data(), NB, NB, vz.col(k).data());
    vz_[a] = vz.template cast<S>();
    lo_[a] = p.lo.cwiseProduct(scale).template cast<S>();  // +-inf stays +-inf
    hi_[a] = p.hi.cwiseProduct(scale).template cast<S>();
    shift_[a] = p.v0_shift.cwiseProduct(scale).template cast<S>();
    sqrt_rho_ = S(std::sqrt(rho));
  }

  // One MPC step from the state: z = (x0 - xt, v0, vt) per axis, then solve(). A non-finite entry
  // gives kInvalidData and changes nothing; warm_start = false forgets the working set first.
  template <typename Axes>
  Status solve_state(const Axes& position, const Axes& velocity, const Axes& target_position,
                     const Axes& target_velocity, bool warm_start, Eigen::Matrix<S, 3, Q>& z,
                     Eigen::Matrix<S, NB, Q>& alpha, S& slack) {
    z.row(0) = (position - target_position).transpose();
    z.row(1) = velocity.transpose();
    z.row(2) = target_velocity.transpose();
    if (!z.allFinite() || !position.allFinite() || !target_position.allFinite())
      return Status::kInvalidData;
    if (!warm_start) solver_.reset();
    return solve(z, alpha, slack);
  }

  ActiveSetSolver<Rows>& solver() { return solver_; }
  const ActiveSetSolver<Rows>& solver() const { return solver_; }

  // One solve for z (3 x Q: e, v0, vt per axis). On kOptimal, alpha (NB x Q) and slack are written.
  Status solve(const Eigen::Matrix<S, 3, Q>& z, Eigen::Matrix<S, NB, Q>& alpha, S& slack) {
    for (int a = 0; a < Q; ++a) {
      const Coeffs v = vz_[a].lazyProduct(z.col(a));
      v_.col(a) = v;
      const Eigen::Matrix<S, RB, 1> gv = rows_.g_[a].lazyProduct(v);
      const Eigen::Matrix<S, RB, 1> shift = shift_[a] * z(1, a) + gv;
      Eigen::Map<Eigen::Matrix<S, RB, 1>>(d_lo_ + a * RB) = lo_[a] + shift;
      Eigen::Map<Eigen::Matrix<S, RB, 1>>(d_hi_ + a * RB) = hi_[a] + shift;
    }
    const Status s = solver_.solve(rows_, d_lo_, d_hi_);
    if (s != Status::kOptimal) return s;
    const S* u = solver_.u();
    for (int a = 0; a < Q; ++a) {
      const Coeffs x = Eigen::Map<const Coeffs>(u + a * NB) - v_.col(a);
      alpha.col(a) = rinv_t_[a].lazyProduct(x);  // alpha = L^-T (u - v)
    }
    slack = u[Rows::kSlack] / sqrt_rho_;
    return s;
  }

 private:
  Rows rows_;
  Eigen::Matrix<S, NB, NB, Eigen::RowMajor> rinv_t_[Q];
  Eigen::Matrix<S, NB, 3> vz_[Q];
  Eigen::Matrix<S, RB, 1> lo_[Q], hi_[Q], shift_[Q];
  Eigen::Matrix<S, NB, Q> v_;
  S d_lo_[kRows], d_hi_[kRows];
  S sqrt_rho_ = 1;
  ActiveSetSolver<Rows> solver_;
};

}  // namespace mpc3
