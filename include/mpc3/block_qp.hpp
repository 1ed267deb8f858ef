// The QP shape shared by the Chebyshev controller and the discrete baseline: Q independent axes of
// NB variables each plus one shared slack (weight rho), H block-diagonal, and per axis the same RB
// constraint rows C acting on that axis's variables, every row softened by its own column on the
// slack. Per step only the linear term and the bounds move, both affine in z = (x0 - xt, v0, vt):
//     f_a = F_a z_a,   lo/hi_a = lo/hi_a(0) + shift * v0_a.
// Stored (DESIGN.md section 3: exploit the structure), with H_a = L_a L_a': per axis L_a^-T (to
// recover alpha), the transformed rows G_a = C L_a^-T scaled to unit norm with their bounds, and
// the map L_a^-1 F_a; never the dense (RB Q) x (NB Q + 1) matrix.
//
// Coupled rows (capacity K, keep-out constraints): up to K further rows that act on the first
// three axes together, one-sided (lo <= c . alpha_{0..2}, softened like the others). Each is a
// combination sum_a g_a b_ak of the rows b_ak of a per-axis basis fixed at configure time (the
// positions at the nodes), so a row costs 3 NB multiplications to set up per step. They are
// stored after the RB Q block rows; rows() counts only those in use.
//
// The slack row (exact penalty, set_slack_penalty(mu > 0)): the cost gains mu s beside rho/2 s^2,
// and a row s >= 0 keeps that linear term from rewarding a negative slack. It is a row of the
// ordinary kind with no coefficients on the axes and softness 1, lower bound 0: row RB Q, before
// the coupled rows. With it a soft limit holds whenever it can be met at a marginal cost below mu.
//
// Identical axes (Identical = true): every axis has the same H, F, rows and bounds, so the axis
// data -- G, L^-T, L^-1 F, the bounds and the row scales -- is stored once (kStoredAxes = 1).
// What depends on the state stays per axis (the step's bounds, v, the rows' softness and sizes,
// which the solver reads per row).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>

#include "active_set.hpp"
#include "cholesky.hpp"
#include "scaling.hpp"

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

// BlockRows::block_gap for one axis: a lower bound on min(hi + s v0, -(lo + s v0)) over its rows as
// BlockQp::solve rounds them (fl(hi + fl(s v0))), from gap0 = min(hi, -lo) over the rows and
// max_move = max |s| |v0| (each bound moves by at most that); 0 where it cannot tell. The margins
// of 2^-12 exceed the rounding of the bounds' sums and of this formula, in float too.
template <typename S>
S screening_gap(S gap0, S max_move) {
  const S g = (gap0 - max_move * (1 + S(1) / 4096)) * (1 - S(1) / 4096);
  return g > 0 ? g : S(0);
}

// One block's rows all within their bounds at u, proven by their products, each side strictly
// against its own bound: where the block's norm cannot show it (ActiveSetSolver::block_holds),
// because u lies across the rows or the block's gap is its tightest row's less the largest
// shift. A host replay of bench/m7's loop at a 100 s horizon: 56 of 400 steps answered without
// the solver by the norms alone, 242 with this; at 10 s, 234 and 246.
// g: the block's rows (|G_r|^2 + s_r^2 = 1, s = soft); the bounds as the solve forms them,
// lo_r + shift_r v0 .. hi_r + shift_r v0; u_b the block's variables and u_s the slack's.
// |e . u| <= |G_r . u_b| + s_r |u_s|; the margin exceeds the rounding of the products
// (|G_r| <= 1) and of the search's c + d - hi, as in block_holds.
// Out of line: it runs only where the norm test fails.
template <typename S, typename Block, typename Bounds>
[[gnu::noinline]] bool rows_hold_by_products(const Block& g, const S* soft, const Bounds& lo,
                                             const Bounds& hi, const Bounds& shift, S v0,
                                             const S* u_b, S u_s) {
  constexpr int kCols = Block::ColsAtCompileTime;
  const Eigen::Map<const Eigen::Matrix<S, kCols, 1>> ub(u_b);
  const S slack = std::fabs(u_s);
  const S margin = S(64 * (kCols + 4)) * std::numeric_limits<S>::epsilon() * (ub.norm() + slack);
  for (int r = 0; r < g.rows(); ++r) {  // row by row: where it cannot prove a block, it mostly fails early
    const S s = shift(r) * v0;
    const S room = std::fmin(hi(r) + s, -(lo(r) + s));  // -+inf stays
    if (!(std::fabs(g.row(r).dot(ub.transpose())) + soft[r] * slack + margin < room)) return false;
  }
  return true;
}

// Rows provider: row i < RB Q belongs to axis i / RB; row RB Q + j is coupled row j. Upper side
// [G_r, -s_r], lower side [-G_r, -s_r] (the slack relaxes both bounds), s_r = softness / sqrt(rho).
template <int NB, int RB, int Q, typename S, int K = 0, bool Identical = false>
class BlockRows {
 public:
  static_assert(K == 0 || Q >= 3, "coupled rows act on three position axes");
  using Scalar = S;
  static constexpr int kStoredAxes = Identical ? 1 : Q;  // NOLINT(bugprone-branch-clone): alike at Q = 1
  static constexpr int stored(int a) { return Identical ? 0 : a; }  // axis a's stored data
  static constexpr int kMaxVars = NB * Q + 1;
  static constexpr int kBlockRows = RB * Q;
  static constexpr int kSlackRow = RB * Q;  // when there is one
  static constexpr int kMaxRows = RB * Q + 1 + K;
  static constexpr int kSlack = NB * Q;
  static constexpr int kCoupledVars = K > 0 ? 3 * NB : 1;  // the first three axes' variables
  using Block = Eigen::Matrix<S, RB, NB, kRowMajor<NB>>;
  using Seg = Eigen::Map<const Eigen::Matrix<S, NB, 1>>;
  using Coupled = Eigen::Matrix<S, kCoupledVars, 1>;
  using CoupledSeg = Eigen::Map<const Coupled>;

  int rows() const { return first_coupled_ + num_coupled_; }
  bool has_slack_row() const { return first_coupled_ > kBlockRows; }
  bool is_slack_row(int i) const { return i == kSlackRow && has_slack_row(); }
  int vars() const { return kMaxVars; }

  bool sides_differ(int i) const { return soft(i) != 0; }
  // A row of the same axis with the same direction on alpha as row i, a positive multiple of it,
  // with other bounds and softness, or -1: the sample-mean control and the velocity at t0 + Ts,
  // (v(t0 + Ts) - v0) / Ts and v(t0 + Ts) (IccTranscription::rows). Whichever binds is the one
  // in W, so where one takes over from the other the solver swaps them (ActiveSetSolver::solve).
  int parallel(int i) const {
    if (i >= kBlockRows) return -1;
    const int r = i % RB;
    return parallel_[r] == 0 ? -1 : i - r + parallel_[r] - 1;
  }
  // An equality (lo = hi, sides equal) needs a hard row: none without a hard block row, the
  // slack row being soft, unless coupled rows are in use (they are counted as before). (The
  // solver's count, 31 rows at <3,3>, was an eighth of a step near the target.)
  bool may_have_equalities() const { return hard_block_rows_ || num_coupled_ > 0; }
  S inv_norm(int) const { return 1; }  // rows are stored normalised (BlockQp)
  S shared(int i, const S* u) const { return -soft(i) * u[kSlack]; }
  // Blocks (ActiveSetSolver's screening): rows [b RB, (b + 1) RB) act on variables
  // [b NB, (b + 1) NB) and the slack only, and every row has norm 1 (BlockQp normalises them).
  // block_gap(b) <= min(hi_i, -lo_i) over the block's rows for the bounds of this solve (BlockQp
  // forms it with them; 0 where it cannot tell).
  static constexpr int kBlocks = Q;
  static constexpr int kRowsPerBlock = RB;
  S block_gap(int b) const { return gap_[b]; }
  // |u|^2 over block b's variables and the slack.
  S block_norm2(int b, const S* u) const {
    return Eigen::Map<const Eigen::Matrix<S, NB, 1>>(u + b * NB).squaredNorm() + u[kSlack] * u[kSlack];
  }
  // skip[b] leaves block b's entries of out unwritten.
  void products(const S* u, S* out, const bool* skip) const {
    for (int a = 0; a < Q; ++a)
      if (!skip[a])
        Eigen::Map<Eigen::Matrix<S, RB, 1>>(out + a * RB) =
            g_[stored(a)].lazyProduct(Eigen::Map<const Eigen::Matrix<S, NB, 1>>(u + a * NB));
    rest_products(u, out);
  }
  void products(const S* u, S* out) const {
    for (int a = 0; a < Q; ++a)
      Eigen::Map<Eigen::Matrix<S, RB, 1>>(out + a * RB) =
          g_[stored(a)].lazyProduct(Eigen::Map<const Eigen::Matrix<S, NB, 1>>(u + a * NB));
    rest_products(u, out);
  }
  // The rows after the blocks: the slack row's (0) and the coupled rows'.
  void rest_products(const S* u, S* out) const {
    if (has_slack_row()) out[kSlackRow] = 0;  // all of it is the slack's part
    if constexpr (K > 0)
      for (int j = 0; j < num_coupled_; ++j) out[first_coupled_ + j] = coupled_[j].dot(CoupledSeg(u));
  }

  // A bound on sum_j |e_ij u_j| from |G_r|_2 <= 1 (|G_r|_1 <= sqrt(NB)): the rounding scale.
  S magnitude(int i, const S* u) const {
    const S slack = std::fabs(u[kSlack]);
    if (is_slack_row(i)) return slack;
    const bool coupled = K > 0 && i >= kBlockRows;  // acts on the first three axes
    const int first = coupled ? 0 : (i / RB) * NB, count = coupled ? 3 * NB : NB;
    S big = 0;
    for (int j = first; j < first + count; ++j) big = std::fmax(big, std::fabs(u[j]));
    return std::sqrt(S(count)) * big + std::fabs(soft_[i]) * slack;
  }

  S product_accurate(int i, const S* u) const {
    CompensatedDot<S> s;
    if (i >= kBlockRows) {
      if (K == 0 || is_slack_row(i)) return 0;
      if constexpr (K > 0) {
        for (int j = 0; j < kCoupledVars; ++j) s.add(coupled_[i - first_coupled_](j), u[j]);
        return s.value();
      }
    }
    const int a = i / RB, r = i % RB;
    for (int j = 0; j < NB; ++j) s.add(g_[stored(a)](r, j), u[a * NB + j]);
    return s.value();
  }
  S dot(int i, int side, const S* u) const {
    if (i >= kBlockRows) {
      if (K == 0 || is_slack_row(i)) return -u[kSlack];
      if constexpr (K > 0) {
        const S g = coupled_[i - first_coupled_].dot(CoupledSeg(u));
        return (side < 0 ? -g : g) - soft_[i] * u[kSlack];
      }
    }
    const int a = i / RB, r = i % RB;
    const S g = g_[stored(a)].row(r).dot(Seg(u + a * NB).transpose());
    return (side < 0 ? -g : g) - soft_[i] * u[kSlack];
  }
  void axpy(int i, int side, S c, S* u) const {
    const S cs = side < 0 ? -c : c;
    if (i >= kBlockRows) {
      if (K == 0 || is_slack_row(i)) {
        u[kSlack] -= c;
        return;
      }
      if constexpr (K > 0) {
        Eigen::Map<Coupled>(u) += cs * coupled_[i - first_coupled_];
        u[kSlack] -= c * soft_[i];
        return;
      }
    }
    const int a = i / RB, r = i % RB;
    Eigen::Map<Eigen::Matrix<S, NB, 1>>(u + a * NB) += cs * g_[stored(a)].row(r).transpose();
    u[kSlack] -= c * soft_[i];
  }
  S inner(int i, int si, int j, int sj) const {
    S s = soft(i) * soft(j), g = 0;
    const bool ci = i >= kBlockRows, cj = j >= kBlockRows;
    if (ci || cj) {
      // the slack row's only coefficient is the slack's (for K = 0 it is the only such row)
      if (K == 0 || is_slack_row(i) || is_slack_row(j)) return s;
    }
    if constexpr (K > 0) {
      if (ci && cj) {
        g = coupled_[i - first_coupled_].dot(coupled_[j - first_coupled_]);
      } else if (ci || cj) {
        const int b = ci ? j : i, c = ci ? i : j;  // block row b, coupled row c
        const int a = b / RB;
        if (a < 3)
          g = g_[stored(a)].row(b % RB).dot(coupled_[c - first_coupled_].template segment<NB>(a * NB).transpose());
      }
      if (ci || cj) return s + (si * sj < 0 ? -g : g);
    }
    if (i / RB == j / RB) {
      const Block& b = g_[stored(i / RB)];
      g = b.row(i % RB).dot(b.row(j % RB));
    }
    return s + (si * sj < 0 ? -g : g);
  }

  S soft(int i) const { return soft_[i]; }

  // parallel(): from the transcribed rows, the same on every axis (BlockQp::set_axis).
  template <typename RowMatrix>
  void set_parallel(const RowMatrix& C) {
    for (int r = 0; r < RB; ++r) {
      parallel_[r] = 0;
      const double nr = C.row(r).norm();
      for (int p = 0; p < RB && nr > 0 && parallel_[r] == 0; ++p) {
        const double np = C.row(p).norm();
        if (p != r && np > 0 && C.row(r).dot(C.row(p)) >= (1 - 1e-12) * nr * np)
          parallel_[r] = static_cast<std::int8_t>(p + 1);
      }
    }
  }

  Block g_[kStoredAxes];
  S soft_[kMaxRows] = {};  // every row's softness / sqrt(rho), normalised: block, slack (1), coupled
  static constexpr int kStore = K > 0 ? K : 1;  // no zero-length arrays
  Coupled coupled_[kStore];
  S gap_[Q] = {};  // block_gap
  // (16-bit counts: beside the flag they fill what two ints took)
  static_assert(kMaxRows < 32768, "row counts in 16 bits");
  std::int16_t num_coupled_ = 0;
  std::int16_t first_coupled_ = kBlockRows;  // kBlockRows + 1 with the slack row
  bool hard_block_rows_ = true;              // some block row has softness 0 (BlockQp::set_axis)
  std::int8_t parallel_[RB] = {};            // set_parallel: that row + 1, 0 none
};

template <int NB, int RB, int Q, typename S, int K = 0, bool Identical = false>
class BlockQp {
 public:
  using Rows = BlockRows<NB, RB, Q, S, K, Identical>;
  static constexpr int kStoredAxes = Rows::kStoredAxes;
  using Axis = AxisProblem<NB, RB>;
  static constexpr int kVars = NB * Q + 1;
  static constexpr int kBlockRows = RB * Q;
  static constexpr int kRows = RB * Q + 1 + K;  // with the slack row
  using RowMatrix = Eigen::Matrix<double, RB, NB, kRowMajor<NB>>;
  static constexpr int kBasisRows = NB + 1;  // the coupled rows' points (controller: nodes, sample)
  using Basis = Eigen::Matrix<double, kBasisRows, NB, Eigen::RowMajor>;
  using Coeffs = Eigen::Matrix<S, NB, 1>;

  // True if H_a is numerically positive definite (checked before anything is changed).
  static bool axis_ok(const Axis& p) {
    Eigen::Matrix<double, NB, NB, Eigen::RowMajor> l = p.H;
    return cholesky_in_place(l.data(), NB, NB, 1e-13);
  }

  // Stores axis a. Call only after axis_ok(p). C, the rows acting on alpha_a, is the same for
  // every axis (as both transcriptions make it). With coupled rows, basis (NB + 1 rows acting on
  // alpha_a: the points a coupled row can be at, add_coupled's k) is their basis for axes 0..2.
  // Identical: call it for every axis with the same p (the caller checks); the axes share one
  // stored copy.
  void set_axis(int a, const Axis& p, const RowMatrix& C, double rho, const Basis* basis = nullptr) {
    const int sa = Rows::stored(a);
    c_ = C.template cast<S>();
    rows_.set_parallel(C);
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
    rows_.g_[sa] = g.template cast<S>();
    for (int r = 0; r < RB; ++r) rows_.soft_[a * RB + r] = S(soft(r));
    hard_[a] = false;  // in S: a softness that underflows is a hard row to the solver
    for (int r = 0; r < RB; ++r) hard_[a] = hard_[a] || rows_.soft_[a * RB + r] == 0;
    rows_.hard_block_rows_ = false;
    for (int b = 0; b < Q; ++b) rows_.hard_block_rows_ = rows_.hard_block_rows_ || hard_[b];
    Eigen::Matrix<double, NB, NB, Eigen::RowMajor> rinv_t = Eigen::Matrix<double, NB, NB, Eigen::RowMajor>::Identity();
    for (int k = 0; k < NB; ++k) {  // columns of L^-T
      Eigen::Matrix<double, NB, 1> e = rinv_t.col(k);
      lower_transpose_solve(l.data(), NB, NB, e.data());
      rinv_t.col(k) = e;
    }
    for (int i = 0, k = 0; i < NB; ++i)  // upper triangular: its rows from the diagonal on
      for (int j = i; j < NB; ++j) rinv_t_[sa][k++] = S(rinv_t(i, j));
    Eigen::Matrix<double, NB, 3> vz = p.F;
    for (int k = 0; k < 3; ++k) lower_solve(l.data(), NB, NB, vz.col(k).data());
    vz_[sa] = vz.template cast<S>();
    row_scale_[sa] = scale.template cast<S>();
    shift_[sa] = p.v0_shift.cwiseProduct(scale).template cast<S>();
    set_bounds(a, p.lo, p.hi);
    sqrt_rho_ = S(std::sqrt(rho));
    if constexpr (K > 0) {
      if (a < 3 && basis) {  // rows b_k L^-T: the basis in the transformed variable
        Basis w = *basis;
        for (int k = 0; k < kBasisRows; ++k) {
          Eigen::Matrix<double, NB, 1> c = w.row(k).transpose();
          lower_solve(l.data(), NB, NB, c.data());
          w.row(k) = c.transpose();
        }
        basis_[sa] = w.template cast<S>();
      }
    }
    rows_.num_coupled_ = 0;
  }

  // New bounds of axis a's rows (before the state's shift, as AxisProblem::lo, hi), the rows
  // unchanged: no factorisation, and the working set stays as warm as after a state change.
  // Identical: the same bounds for every axis (the caller checks).
  void set_bounds(int a, const Eigen::Matrix<double, RB, 1>& lo, const Eigen::Matrix<double, RB, 1>& hi) {
    const int sa = Rows::stored(a);
    const Eigen::Matrix<double, RB, 1> scale = row_scale_[sa].template cast<double>();
    lo_[sa] = lo.cwiseProduct(scale).template cast<S>();  // +-inf stays +-inf
    hi_[sa] = hi.cwiseProduct(scale).template cast<S>();
    for (int r = 0; r < RB; ++r) {  // the limits' own size (the tolerance of a row, not v0's)
      limit_[a * RB + r] = S(larger_finite_magnitude(lo(r), hi(r)) * scale(r));
    }
    gap0_[sa] = hi_[sa].cwiseMin(-lo_[sa]).minCoeff();
    max_shift_[sa] = shift_[sa].cwiseAbs().maxCoeff();
    set_slack_row_size();
  }

  int num_coupled() const { return rows_.num_coupled_; }
  int first_coupled() const { return rows_.first_coupled_; }
  bool has_slack_row() const { return rows_.has_slack_row(); }

  // The exact penalty: mu s in the cost beside rho/2 s^2 (set_axis's rho), with the row s >= 0;
  // mu = 0 removes both. Changes the rows: forgets the warm start.
  void set_slack_penalty(double mu) {
    rows_.num_coupled_ = 0;
    rows_.first_coupled_ = static_cast<std::int16_t>(kBlockRows + (mu > 0 ? 1 : 0));
    slack_linear_ = S(mu) / sqrt_rho_;  // in w_s = sqrt(rho) s
    rows_.soft_[Rows::kSlackRow] = 1;
    b_lo_[Rows::kSlackRow] = 0;
    b_hi_[Rows::kSlackRow] = std::numeric_limits<S>::infinity();
    set_slack_row_size();
    solver_.reset();
  }

  // After scaling: a nonzero bound that fell below the smallest normal number.
  bool bounds_underflow() const {
    for (int i = 0; i < rows_.rows(); ++i)
      for (S b : {b_lo_[i], b_hi_[i]})
        if (b != 0 && std::fabs(b) < std::numeric_limits<S>::min()) return true;
    return false;
  }

  // Withdraw every coupled row (and drop them from the warm start).
  void clear_coupled() {
    if constexpr (K > 0) solver_.drop_rows_from(rows_.first_coupled_);
    rows_.num_coupled_ = 0;
  }

  // Append the coupled row  sum_a g_a (b_ak . alpha_a) >= lo - softness * slack  (a = 0..2).
  // Returns false (and changes nothing) when all K are in use or the row is zero.
  bool add_coupled(int k, const S* g, S lo, S softness) {
    static_assert(K > 0, "no coupled rows in this QP");
    if (rows_.num_coupled_ >= K) return false;
    const int j = rows_.num_coupled_;
    typename Rows::Coupled c;
    for (int a = 0; a < 3; ++a) c.template segment<NB>(a * NB) = g[a] * basis_[Rows::stored(a)].row(k).transpose();
    const S soft = softness / sqrt_rho_;
    const S n = std::sqrt(c.squaredNorm() + soft * soft);
    if (!(n > 0)) return false;
    rows_.coupled_[j] = c / n;
    rows_.soft_[rows_.first_coupled_ + j] = soft / n;
    coupled_lo_[j] = lo / n;
    limit_[rows_.first_coupled_ + j] = std::fabs(lo / n);
    ++rows_.num_coupled_;
    return true;
  }

  // One MPC step from the state: z = (x0 - xt, v0, vt) per axis, then solve(). A non-finite entry
  // gives kInvalidData and changes nothing. Otherwise the previous step's coupled rows are
  // withdrawn (a new state needs its own), and warm_start = false forgets the working set, or
  // with seed_count > 0 starts from the seed's members instead (ActiveSetSolver::seed).
  template <typename Axes>
  Status solve_state(const Axes& position, const Axes& velocity, const Axes& target_position,
                     const Axes& target_velocity, bool warm_start, Eigen::Matrix<S, 3, Q>& z,
                     Eigen::Matrix<S, NB, Q>& alpha, S& slack, const int* seed_row = nullptr,
                     const std::int8_t* seed_side = nullptr, int seed_count = 0) {
    solver_.clear_iterations();
    z.row(0) = (position - target_position).transpose();
    z.row(1) = velocity.transpose();
    z.row(2) = target_velocity.transpose();
    if (!all_finite(z)) return Status::kInvalidData;  // (x0 - xt finite: x0 and xt are too)
    clear_coupled();
    if (seed_count > 0)
      solver_.seed(rows_, seed_row, seed_side, seed_count);
    else if (!warm_start)
      solver_.reset();
    return solve(z, alpha, slack);
  }

  // Start the next solve from these members (ActiveSetSolver::seed) instead of the last set.
  void seed(const int* row, const std::int8_t* side, int count) {
    solver_.seed(rows_, row, side, count);
  }
  ActiveSetSolver<Rows>& solver() { return solver_; }
  const ActiveSetSolver<Rows>& solver() const { return solver_; }

  // One solve for z (3 x Q: e, v0, vt per axis). On kOptimal, alpha (NB x Q) and slack are written.
  // Very large z is scaled by a power of two first (scaling.hpp: the QP is homogeneous in z and
  // the bounds), so that nothing overflows; a solution that does not fit is kNumericalFailure.
  Status solve(const Eigen::Matrix<S, 3, Q>& z, Eigen::Matrix<S, NB, Q>& alpha, S& slack) {
    solver_.clear_iterations();
    const int e = power_of_two_exponent(largest_magnitude(z));
    const S down = power_of_two<S>(-e);
    for (int a = 0; a < Q; ++a) {  // v, and the screening's gap (0, never held, for scaled data)
      const int sa = Rows::stored(a);
      if (e == 0) {
        Eigen::Map<Coeffs>(v_ + a * NB) = vz_[sa].lazyProduct(z.col(a));
        rows_.gap_[a] = screening_gap(gap0_[sa], max_shift_[sa] * std::fabs(z(1, a)));
      } else {
        Eigen::Map<Coeffs>(v_ + a * NB) = vz_[sa].lazyProduct(z.col(a) * down);
        rows_.gap_[a] = 0;
      }
    }
    v_[Rows::kSlack] = slack_linear_ * down;  // the slack row's bounds (0, inf) need no scaling
    // Where the unconstrained minimiser provably holds every row, the bounds are not needed.
    const auto rows_hold = [&](int a, const S* w) {
      const int sa = Rows::stored(a);
      return e == 0 && rows_hold_by_products(rows_.g_[sa], rows_.soft_ + a * RB, lo_[sa], hi_[sa], shift_[sa],
                                             z(1, a), w + a * NB, w[Rows::kSlack]);
    };
    if (!solver_.solve_unconstrained(rows_, v_, rows_hold)) {
      for (int a = 0; a < Q; ++a) {
        const int sa = Rows::stored(a);
        const Eigen::Matrix<S, RB, 1> shift = shift_[sa] * (z(1, a) * down);
        if (e == 0) {
          Eigen::Map<Eigen::Matrix<S, RB, 1>>(b_lo_ + a * RB) = lo_[sa] + shift;
          Eigen::Map<Eigen::Matrix<S, RB, 1>>(b_hi_ + a * RB) = hi_[sa] + shift;
        } else {
          Eigen::Map<Eigen::Matrix<S, RB, 1>>(b_lo_ + a * RB) = lo_[sa] * down + shift;
          Eigen::Map<Eigen::Matrix<S, RB, 1>>(b_hi_ + a * RB) = hi_[sa] * down + shift;
        }
      }
      if constexpr (K > 0)
        for (int j = 0; j < rows_.num_coupled_; ++j) {
          b_lo_[rows_.first_coupled_ + j] = coupled_lo_[j] * down;
          b_hi_[rows_.first_coupled_ + j] = std::numeric_limits<S>::infinity();
        }
      if (e != 0 && bounds_underflow()) {  // scaled bounds that vanish are another problem
        solver_.reset();
        return Status::kNumericalFailure;
      }
      // each row's size for its tolerance: the limit (scaled with z), a coupled row's bound
      const Status s = solver_.solve(rows_, v_, b_lo_, b_hi_, limit_, down);
      if (s != Status::kOptimal) return s;
    }
    const S* w = solver_.w();
    const S up = power_of_two<S>(e);
    for (int a = 0; a < Q; ++a) {  // alpha = L^-T w
      const S* u = rinv_t_[Rows::stored(a)];
      const S* wa = w + a * NB;
      for (int i = 0; i < NB; ++i) {
        S sum = 0;
        for (int j = i; j < NB; ++j) sum += *u++ * wa[j];
        alpha(i, a) = sum * up;
      }
    }
    slack = w[Rows::kSlack] * up / sqrt_rho_;
    if (!all_finite(alpha) || !std::isfinite(slack) || (rows_.hard_block_rows_ && !hard_rows_hold(alpha, z, e))) {
      solver_.reset();
      return Status::kNumericalFailure;
    }
    return Status::kOptimal;
  }

  // Every hard row in the original variables: C alpha_a within lo + shift v0 to 10 feasibility
  // tolerances of its limit, plus the rounding of the row's value and bound, plus the solver's
  // floor for a limit of 0 (scaled by 2^e like the solve). The certificate holds the rows in the
  // solver's variables w = L' alpha; alpha = L^-T w can lose that accuracy where H is
  // ill-conditioned (a position weight of 2e-9 and no control weight, with a control limit of
  // 1e11: the fuzzer found a node 4e-8 of the limit out after a certified solve).
  bool hard_rows_hold(const Eigen::Matrix<S, NB, Q>& alpha, const Eigen::Matrix<S, 3, Q>& z, int e) const {
    const S eps = std::numeric_limits<S>::epsilon();
    const S floor = std::ldexp(S(64 * (kVars + 2)) * std::numeric_limits<S>::denorm_min(), e);
    for (int a = 0; a < Q; ++a) {
      if (!hard_[a]) continue;
      for (int r = 0; r < RB; ++r) {
        if (rows_.soft_[a * RB + r] != 0) continue;
        S value = 0, mag = 0;
        for (int j = 0; j < NB; ++j) {
          const S t = c_(r, j) * alpha(j, a);
          value += t, mag += std::fabs(t);
        }
        const int sa = Rows::stored(a);
        const S scale = row_scale_[sa](r), shift = shift_[sa](r) * z(1, a);
        const S lo = lo_[sa](r) + shift, hi = hi_[sa](r) + shift;  // -+inf stays
        const S tol = 10 * SolverTolerances<S>::feasibility * limit_[a * RB + r] +
                      4 * eps * (S(NB + 2) * mag * scale + std::fabs(shift) + larger_finite_magnitude(lo, hi)) +
                      floor;
        value *= scale;
        if (value - hi > tol || lo - value > tol) return false;
      }
    }
    return true;
  }

 private:
  // The slack row's size for its tolerance (its bound, 0, has none): the largest w_s that a soft
  // row's limit is worth, limit_r / soft_r. A w_s within its tolerance below 0 tightens soft
  // rows by a negligible part of their limits; a tolerance of the rounding of 0 alone could not
  // be met, since w_s comes out of solves with the soft rows (1e-35, not 0).
  void set_slack_row_size() {
    S size = 0;
    for (int a = 0; a < Q; ++a)
      for (int r = 0; r < RB; ++r)
        if (rows_.soft_[a * RB + r] > 0) size = std::fmax(size, limit_[a * RB + r] / rows_.soft_[a * RB + r]);
    limit_[Rows::kSlackRow] = size;
  }

  Rows rows_;
  Eigen::Matrix<S, RB, NB, kRowMajor<NB>> c_;  // the rows on alpha, as transcribed (every axis)
  bool hard_[Q] = {};  // axis a has a row with softness 0 (in S; any: rows_.hard_block_rows_)
  // per stored axis
  S rinv_t_[kStoredAxes][NB * (NB + 1) / 2];  // L^-T, upper triangular, packed by rows
  Eigen::Matrix<S, NB, 3> vz_[kStoredAxes];
  Eigen::Matrix<S, RB, 1> lo_[kStoredAxes], hi_[kStoredAxes], shift_[kStoredAxes];
  Eigen::Matrix<S, RB, 1> row_scale_[kStoredAxes];  // 1 / each row's norm before normalising
  S gap0_[kStoredAxes] = {}, max_shift_[kStoredAxes] = {};  // screening_gap's data (set_bounds)
  S v_[kVars];                   // L^-1 F z per axis, then the slack's linear term
  S b_lo_[kRows], b_hi_[kRows];  // the bounds of w (scaled with z)
  S limit_[kRows];  // each row's size for its tolerance: |limit| normalised like its bounds
                    // (not v_max - v0), a coupled row's |bound|
  Eigen::Matrix<S, (K > 0 ? kBasisRows : 1), (K > 0 ? NB : 1), kRowMajor<(K > 0 ? NB : 1)>> basis_[K > 0 && !Identical ? 3 : 1];
  S coupled_lo_[Rows::kStore];
  S sqrt_rho_ = 1;
  S slack_linear_ = 0;  // mu / sqrt(rho): the exact penalty in w_s
  ActiveSetSolver<Rows> solver_;
};

}  // namespace mpc3
