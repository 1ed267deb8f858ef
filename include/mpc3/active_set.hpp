// A dual active-set QP solver (Goldfarb-Idnani family, as in DAQP) with fixed-capacity storage.
//
// It solves, in the transformed variable u = R x + R^-T f of a problem whose Hessian H = R'R is
// factorised once,
//     min 0.5 |u|^2   s.t.   lo_i <= m_i u <= hi_i    (lo_i = hi_i: an equality row)
// where the rows m_i come from a Rows provider (below). The working set W holds (row, side) pairs
// with the Gram matrix E_W E_W' factorised as L D L' (unit lower L, packed). Only the bounds change
// between solves, so the previous W, its factorisation and its multipliers (which are dual
// feasible whatever the bounds) are a legal warm start.
//
// Rows concept (see DenseRows in dense_qp.hpp, BlockRows in block_qp.hpp): Scalar, kMaxRows,
// kMaxVars, rows(), vars(), and the "effective" rows e(i, side) = side c_i + d_i -- side +1: the
// row of "m u <= hi"; side -1: minus the row of "m u >= lo" -- through
//     dot(i, side, u) = e . u,   axpy(i, side, c, u): u += c e,   inner(i, si, j, sj) = e_i . e_j,
//     products(u, out): out_i = c_i . u for every row,   shared(i, u) = d_i . u,
//     inv_norm(i) = 1 / |e(i, +-1)|,   sides_differ(i): d_i != 0.
// A provider may give the two sides different rows (d_i != 0: a soft row relaxes both bounds
// with the same slack), so both sides of one row can be in W at once.
//
// Failure modes designed against (DESIGN.md section 3): a hard iteration cap, a stall guard, a
// singular-pivot test with the dual-ray step, a residual check before reporting optimal, and a cold
// start after any failure.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "status.hpp"

namespace mpc3 {

template <typename S>
struct SolverTolerances;
template <>
struct SolverTolerances<double> {
  static constexpr double feasibility = 1e-10;  // relative to 1 + |bound|
  static constexpr double pivot = 1e-12;        // relative to |e_j|^2
};
template <>
struct SolverTolerances<float> {
  static constexpr float feasibility = 2e-5f;
  static constexpr float pivot = 1e-6f;
};

template <typename Rows>
class ActiveSetSolver {
 public:
  using S = typename Rows::Scalar;
  static constexpr int kMaxRows = Rows::kMaxRows;
  static constexpr int kMaxVars = Rows::kMaxVars;
  static constexpr int kMaxActive = kMaxVars;  // a nonsingular W has at most vars() rows

  ActiveSetSolver() { reset(); }

  // Forget the working set: the next solve starts cold.
  void reset() {
    num_active_ = 0;
    for (int i = 0; i < kMaxRows; ++i) in_set_[i] = 0;
  }

  // Remove every working-set member whose row index is >= first (rows that are about to be
  // rewritten or withdrawn). Any subset of a dual feasible W is dual feasible, so the rest stays
  // a legal warm start.
  void drop_rows_from(int first) {
    for (int k = num_active_ - 1; k >= 0; --k)
      if (row_[k] >= first) remove(k);
  }

  void set_max_iterations(int n) { max_iterations_ = n > 0 ? n : 1; }
  int max_iterations() const { return max_iterations_; }
  int iterations() const { return iterations_; }
  int num_active() const { return num_active_; }

  // Solve for the row bounds lo, hi (length rows(); +-infinity allowed, lo <= hi checked by the
  // caller). On kOptimal, u() is the transformed solution. On any other status W is cleared.
  Status solve(const Rows& rows, const S* lo, const S* hi) {
    iterations_ = 0;
    int equalities = 0;
    for (int i = 0; i < rows.rows(); ++i) equalities += is_equality(rows, i, lo[i], hi[i]) ? 1 : 0;
    if (!working_set_valid(lo, hi, equalities)) reset();
    if (num_active_ == 0 && equalities > 0 && !add_equalities(rows, lo, hi))
      return fail(Status::kInfeasible);
    bool refactored = false;
    int degenerate_run = 0, refinements = 0;
    const int stall_limit = 2 * kMaxActive + 10;
    for (;;) {
      solve_kkt(lo, hi);
      int block = -1;
      S step = 1;
      for (int k = 0; k < num_active_; ++k) {
        if (side_[k] == 0 || lambda_star_[k] >= 0) continue;
        const S t = lambda_[k] / (lambda_[k] - lambda_star_[k]);
        if (block < 0 || t < step) step = t, block = k;
      }
      if (block >= 0) {  // partial dual step to the first multiplier that reaches zero
        for (int k = 0; k < num_active_; ++k) lambda_[k] += step * (lambda_star_[k] - lambda_[k]);
        degenerate_run = step > 0 ? 0 : degenerate_run + 1;
        remove(block);
        if (++iterations_ >= max_iterations_) return fail(Status::kIterationLimit);
        if (degenerate_run > stall_limit) return fail(Status::kStalled);
        continue;
      }
      for (int k = 0; k < num_active_; ++k) lambda_[k] = lambda_star_[k];
      primal_from_multipliers(rows);

      int add_row = 0, add_side = 0;
      most_violated(rows, lo, hi, add_row, add_side);
      if (add_side == 0 && num_active_ > 0 && refinements < 2) {
        // Apparently optimal: one step of iterative refinement on E_W E_W' lambda = -d_W first.
        // The normal equations square the conditioning of W; without this the active rows can
        // be off by ~1e-10 and, with large multipliers, the objective by ~1e-9 relative.
        ++refinements;
        refine(rows, lo, hi);
        bool clamped = false;
        for (int k = 0; k < num_active_; ++k)
          if (side_[k] != 0 && lambda_[k] < 0) lambda_[k] = 0, clamped = true;
        if (clamped) primal_from_multipliers(rows);
        most_violated(rows, lo, hi, add_row, add_side);
      }
      if (add_side == 0) {
        if (residual_ok(rows, lo, hi)) return Status::kOptimal;
        // Ill-conditioned W: iterative refinement of the multipliers on E_W E_W' lambda = -d_W
        // usually restores the residual; if not, refactorise once from scratch.
        for (int r = 0; r < 2; ++r) {
          refine(rows, lo, hi);
          most_violated(rows, lo, hi, add_row, add_side);
          if (add_side == 0 && residual_ok(rows, lo, hi)) return Status::kOptimal;
        }
        if (refactored) return fail(Status::kNumericalFailure);
        refactor(rows);
        refactored = true;
        continue;
      }
      // Add the most violated constraint; while it is linearly dependent on W, take the dual ray
      // step that removes a blocking constraint (or proves infeasibility).
      S lambda_new = 0;
      for (;;) {
        if (append(rows, add_row, add_side)) break;
        int blk = -1;
        S t = 0;
        for (int k = 0; k < num_active_; ++k) {
          if (side_[k] == 0 || ray_[k] >= 0) continue;
          const S tk = -lambda_[k] / ray_[k];
          if (blk < 0 || tk < t) t = tk, blk = k;
        }
        if (blk < 0) return fail(Status::kInfeasible);
        for (int k = 0; k < num_active_; ++k) lambda_[k] += t * ray_[k];
        lambda_new += t;
        degenerate_run = t > 0 ? 0 : degenerate_run + 1;
        remove(blk);
        if (++iterations_ >= max_iterations_) return fail(Status::kIterationLimit);
        if (degenerate_run > stall_limit) return fail(Status::kStalled);
      }
      lambda_[num_active_ - 1] = lambda_new;
      if (++iterations_ >= max_iterations_) return fail(Status::kIterationLimit);
    }
  }

  const S* u() const { return u_; }

  // Multiplier of each row in the sign convention of the original rows: > 0 at the upper bound,
  // < 0 at the lower bound (for rows whose two sides differ, the sum of both sides' values).
  void multipliers(int num_rows, S* out) const {
    for (int i = 0; i < num_rows; ++i) out[i] = 0;
    for (int k = 0; k < num_active_; ++k) out[row_[k]] += (side_[k] < 0 ? -lambda_[k] : lambda_[k]);
  }

 private:
  enum : std::uint8_t { kUpper = 1, kLower = 2 };

  // lo = hi is an equality row unless its two sides differ (a soft row with lo = hi is two
  // inequalities that the slack relaxes).
  static bool is_equality(const Rows& rows, int i, S lo, S hi) {
    return lo == hi && !rows.sides_differ(i);
  }
  static S tol(S bound) { return SolverTolerances<S>::feasibility * (1 + std::fabs(bound)); }
  static S bound_of(int side, S lo, S hi) { return side < 0 ? -lo : hi; }
  static std::uint8_t flag_of(int side) { return side < 0 ? kLower : kUpper; }

  Status fail(Status s) {
    reset();
    return s;
  }

  // A warm start is kept only while each member still refers to a finite bound of the same kind
  // (equality or inequality) and every equality row is a member.
  bool working_set_valid(const S* lo, const S* hi, int equalities) const {
    int eq_members = 0;
    for (int k = 0; k < num_active_; ++k) {
      const int i = row_[k];
      // an equality member must still be an equality, an inequality member must not be one
      if ((side_[k] == 0) != (lo[i] == hi[i])) return false;
      if (side_[k] == 0) ++eq_members;
      const S b = side_[k] < 0 ? lo[i] : hi[i];
      if (!std::isfinite(b)) return false;
    }
    return equalities == eq_members;
  }

  // Cold start: W = the equality rows. A dependent equality that holds is redundant and skipped;
  // one that does not is infeasible.
  bool add_equalities(const Rows& rows, const S* lo, const S* hi) {
    for (int i = 0; i < rows.rows(); ++i) {
      if (!is_equality(rows, i, lo[i], hi[i])) continue;
      if (append(rows, i, 0)) {
        lambda_[num_active_ - 1] = 0;
        continue;
      }
      // dependent: the ray r satisfies e_i = sum_k -ray_k e_k, so the row's value is fixed by W
      S implied = 0;
      for (int k = 0; k < num_active_; ++k) implied -= ray_[k] * hi[row_[k]];
      if (std::fabs(implied - hi[i]) > tol(hi[i])) return false;
    }
    return true;
  }

  S& L(int i, int j) { return l_[i * (i - 1) / 2 + j]; }
  S L(int i, int j) const { return l_[i * (i - 1) / 2 + j]; }

  // Append (row, side) to W, extending L D L'. If the entering row is (numerically) dependent on W,
  // W is left unchanged, ray_ holds p with e_new = -sum_k ray_k e_k, and false is returned.
  bool append(const Rows& rows, int row, int side) {
    const int m = num_active_;
    const int s = side == 0 ? 1 : side;
    const S nrm = rows.inner(row, s, row, s);
    for (int k = 0; k < m; ++k) work_[k] = rows.inner(row_[k], side_[k] == 0 ? 1 : side_[k], row, s);
    forward(work_);  // y = L^-1 r
    S pivot = nrm;
    for (int k = 0; k < m; ++k) pivot -= work_[k] * work_[k] / d_[k];
    if (m >= rows.vars() || !(pivot > SolverTolerances<S>::pivot * nrm)) {
      for (int k = 0; k < m; ++k) ray_[k] = work_[k];
      backward(ray_);  // G^-1 r = L^-T D^-1 y
      for (int k = 0; k < m; ++k) ray_[k] = -ray_[k];
      return false;
    }
    if (m > 0)
      for (int k = 0; k < m; ++k) L(m, k) = work_[k] / d_[k];
    d_[m] = pivot;
    row_[m] = row;
    side_[m] = static_cast<std::int8_t>(side);
    lambda_[m] = 0;
    in_set_[row] = static_cast<std::uint8_t>(in_set_[row] | (side == 0 ? (kUpper | kLower) : flag_of(side)));
    num_active_ = m + 1;
    return true;
  }

  // Remove W member k: a rank-one update of the trailing factor, then close the gap.
  void remove(int k) {
    const int m = num_active_;
    in_set_[row_[k]] &= static_cast<std::uint8_t>(side_[k] == 0 ? 0 : ~flag_of(side_[k]));
    S a = d_[k];
    for (int i = k + 1; i < m; ++i) work_[i] = L(i, k);
    for (int j = k + 1; j < m; ++j) {
      const S p = work_[j];
      const S dj = d_[j] + a * p * p;
      const S b = p * a / dj;
      a = d_[j] * a / dj;
      d_[j] = dj;
      for (int i = j + 1; i < m; ++i) {
        work_[i] -= p * L(i, j);
        L(i, j) += b * work_[i];
      }
    }
    for (int i = k + 1; i < m; ++i) {
      for (int j = 0; j < k; ++j) L(i - 1, j) = L(i, j);
      for (int j = k + 1; j < i; ++j) L(i - 1, j - 1) = L(i, j);
      d_[i - 1] = d_[i];
      row_[i - 1] = row_[i];
      side_[i - 1] = side_[i];
      lambda_[i - 1] = lambda_[i];
    }
    num_active_ = m - 1;
  }

  // Factorise the Gram matrix of W from scratch (after a failed residual check).
  void refactor(const Rows& rows) {
    const int m = num_active_;
    int row[kMaxActive];
    std::int8_t side[kMaxActive];
    S lam[kMaxActive];
    for (int k = 0; k < m; ++k) row[k] = row_[k], side[k] = side_[k], lam[k] = lambda_[k];
    reset();
    for (int k = 0; k < m; ++k)
      if (append(rows, row[k], side[k])) lambda_[num_active_ - 1] = lam[k];
  }

  // x <- L^-1 x and x <- L^-T D^-1 x, in place: with both, x <- (E_W E_W')^-1 x.
  void forward(S* x) const {
    for (int k = 0; k < num_active_; ++k)
      for (int j = 0; j < k; ++j) x[k] -= L(k, j) * x[j];
  }
  void backward(S* x) const {
    for (int k = num_active_ - 1; k >= 0; --k) {
      x[k] /= d_[k];
      for (int i = k + 1; i < num_active_; ++i) x[k] -= L(i, k) * x[i];
    }
  }

  // lambda* = -(E_W E_W')^-1 d_W
  void solve_kkt(const S* lo, const S* hi) {
    for (int k = 0; k < num_active_; ++k)
      lambda_star_[k] = -bound_of(side_[k], lo[row_[k]], hi[row_[k]]);
    forward(lambda_star_);
    backward(lambda_star_);
  }

  // One step of iterative refinement: lambda += G^-1 (E u - d), u = -E' lambda.
  void refine(const Rows& rows, const S* lo, const S* hi) {
    const int m = num_active_;
    for (int k = 0; k < m; ++k) {
      const int s = side_[k] == 0 ? 1 : side_[k];
      lambda_star_[k] = rows.dot(row_[k], s, u_) - bound_of(s, lo[row_[k]], hi[row_[k]]);
    }
    forward(lambda_star_);
    backward(lambda_star_);
    for (int k = 0; k < m; ++k) lambda_[k] += lambda_star_[k];
    primal_from_multipliers(rows);
  }

  // u = -E_W' lambda, and the rounding noise of that sum, which bounds how well any row can be
  // checked: with large multipliers (a nearly infeasible hard set) it dominates the tolerance.
  void primal_from_multipliers(const Rows& rows) {
    for (int j = 0; j < rows.vars(); ++j) u_[j] = 0;
    S sum = 0;
    for (int k = 0; k < num_active_; ++k) {
      rows.axpy(row_[k], side_[k] == 0 ? 1 : side_[k], -lambda_[k], u_);
      sum += std::fabs(lambda_[k]) / rows.inv_norm(row_[k]);
    }
    noise_ = 4 * std::numeric_limits<S>::epsilon() * sum;
  }

  // The bound outside W violated most in distance (violation / row norm, as DAQP: raw values
  // would favour rows of large norm); side 0 if none is violated beyond tolerance. Ties: lowest.
  void most_violated(const Rows& rows, const S* lo, const S* hi, int& row, int& side) {
    // Infinite bounds need no test: the violation is then -inf. With W empty, u = 0 (the common
    // warm step with nothing active) and the violations are the bounds themselves.
    S worst = 0;
    side = 0;
    if (num_active_ == 0) {
      for (int i = 0; i < rows.rows(); ++i) {
        if (-hi[i] > tol(hi[i]) && -hi[i] * rows.inv_norm(i) > worst)
          worst = -hi[i] * rows.inv_norm(i), row = i, side = 1;
        if (lo[i] > tol(lo[i]) && lo[i] * rows.inv_norm(i) > worst)
          worst = lo[i] * rows.inv_norm(i), row = i, side = -1;
      }
      return;
    }
    rows.products(u_, products_);
    for (int i = 0; i < rows.rows(); ++i) {
      const S c = products_[i], d = rows.shared(i, u_);
      const S up = c + d - hi[i], dn = d - c + lo[i];
      if (!(in_set_[i] & kUpper) && up > tol(hi[i]) + noise_ && up * rows.inv_norm(i) > worst)
        worst = up * rows.inv_norm(i), row = i, side = 1;
      if (!(in_set_[i] & kLower) && dn > tol(lo[i]) + noise_ && dn * rows.inv_norm(i) > worst)
        worst = dn * rows.inv_norm(i), row = i, side = -1;
    }
  }

  // Before reporting optimal: finite, W rows hold with equality, multipliers have their signs.
  bool residual_ok(const Rows& rows, const S* lo, const S* hi) const {
    for (int j = 0; j < rows.vars(); ++j)
      if (!std::isfinite(u_[j])) return false;
    for (int k = 0; k < num_active_; ++k) {
      const int s = side_[k] == 0 ? 1 : side_[k];
      const S b = bound_of(s, lo[row_[k]], hi[row_[k]]);
      if (std::fabs(rows.dot(row_[k], s, u_) - b) > 100 * tol(b) + noise_) return false;
      if (side_[k] != 0 && lambda_[k] < 0) return false;
    }
    return true;
  }

  int max_iterations_ = 1000;
  int iterations_ = 0;
  int num_active_ = 0;
  int row_[kMaxActive];
  std::int8_t side_[kMaxActive];  // +1 upper, -1 lower, 0 equality (free multiplier)
  S lambda_[kMaxActive];
  S lambda_star_[kMaxActive];
  S ray_[kMaxActive];
  S work_[kMaxActive];
  S d_[kMaxActive];
  S l_[kMaxActive * (kMaxActive - 1) / 2 + 1];
  S u_[kMaxVars];
  S noise_ = 0;
  S products_[kMaxRows];
  std::uint8_t in_set_[kMaxRows];
};

}  // namespace mpc3
