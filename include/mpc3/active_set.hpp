// A dual active-set QP solver (Goldfarb-Idnani family, as in DAQP) with fixed-capacity storage.
//
// It solves, in the transformed variable u = R x + R^-T f of a problem whose Hessian H = R'R is
// factorised once, with the shift v = R^-T f kept apart (w = u - v = R x),
//     min 0.5 |w + v|^2   s.t.   lo_i <= m_i w <= hi_i    (lo_i = hi_i: an equality row)
// where the rows m_i come from a Rows provider (below) and lo, hi are the problem's own bounds.
// The working set W holds (row, side) pairs with the Gram matrix E_W E_W' factorised as L D L'
// (unit lower L, packed). Only v and the bounds change between solves, so the previous W, its
// factorisation and its multipliers (which are dual feasible whatever the bounds) are a legal
// warm start.
//
// Rows concept (see DenseRows in dense_qp.hpp, BlockRows in block_qp.hpp): Scalar, kMaxRows,
// kMaxVars, rows(), vars(), and the "effective" rows e(i, side) = side c_i + d_i -- side +1: the
// row of "m w <= hi"; side -1: minus the row of "m w >= lo" -- through
//     dot(i, side, u) = e . u,   axpy(i, side, c, u): u += c e,   inner(i, si, j, sj) = e_i . e_j,
//     products(u, out): out_i = c_i . u for every row,   shared(i, u) = d_i . u,
//     magnitude(i, u) >= sum_j |e_ij u_j| (either side; the rounding scale of row i),
//     product_accurate(i, u) = c_i . u compensated (CompensatedDot: a certificate's close call),
//     inv_norm(i) = 1 / |e(i, +-1)|,   sides_differ(i): d_i != 0,
//     may_have_equalities(): false if no row can have lo = hi with equal sides (skips the count),
//     kBlocks (0: none) with kRowsPerBlock, block_norm2(b, u), block_gap(b), products(u, out,
//     skip): rows [b kRowsPerBlock, (b + 1) kRowsPerBlock) of norm 1 acting on a block of the
//     variables and the shared slack only, |u|^2 there, a lower bound on min(hi_i, -lo_i) over
//     them for this solve's bounds, and the products of the blocks not skipped.
// A provider may give the two sides different rows (d_i != 0: a soft row relaxes both bounds
// with the same slack), so both sides of one row can be in W at once.
//
// Failure modes designed against (DESIGN.md section 3): a hard iteration cap, a stall guard, a
// singular-pivot test with the dual-ray step, a certificate before reporting optimal, and a cold
// start after any failure.
//
// The certificate. The iteration computes u = -E_W' lambda and w = u - v, so w carries a rounding
// error of about eps |v| whatever the size of the solution: with a large v (large state errors)
// and small bounds a tolerance relative to the transformed bound enforced nothing, and with large
// multipliers (a nearly infeasible hard set) a tolerance relative to the rounding of u accepted
// anything. So before kOptimal: one step of refinement of w on the active rows, whose residuals
// b_W - E_W w are computed from the bounds themselves (no v, no cancellation; at a vertex of W
// this makes w exact), then every row is checked against its own bounds with a tolerance relative
// to those bounds plus the rounding of that row's product -- never relative to v or to the
// multipliers. A solution that cannot be certified is kNumericalFailure, never kOptimal.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "status.hpp"

namespace mpc3 {

// A dot product accumulated as if in twice the working precision (Ogita, Rump and Oishi's Dot2:
// each product split exactly by an fma, each sum by TwoSum): its error is a few eps of the value
// plus eps^2 of sum_j |a_j b_j|, however much the terms cancel.
template <typename S>
struct CompensatedDot {
  S sum = 0, err = 0;
  void add(S a, S b) {
    const S p = a * b, ep = std::fma(a, b, -p);
    const S s = sum + p, z = s - sum;
    err += ep + ((sum - (s - z)) + (p - z));
    sum = s;
  }
  S value() const { return sum + err; }
};

// The larger of |lo| and |hi| over the finite ones (0 if neither is): a row's own scale, the
// relative part of its tolerances.
template <typename S>
S larger_finite_magnitude(S lo, S hi) {
  const S a = std::isfinite(lo) ? std::fabs(lo) : S(0), b = std::isfinite(hi) ? std::fabs(hi) : S(0);
  return a > b ? a : b;
}

template <typename S>
struct SolverTolerances;
template <>
struct SolverTolerances<double> {
  static constexpr double feasibility = 1e-9;   // relative to the row's larger finite bound
  static constexpr double pivot = 1e-6;  // |e_j|^2 below which a pivot is recomputed (append)
};
template <>
struct SolverTolerances<float> {
  static constexpr float feasibility = 2e-5f;
  static constexpr float pivot = 1e-3f;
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
    y_valid_ = 0;
    for (int i = 0; i < kMaxRows; ++i) in_set_[i] = 0;
    for (int b = 0; b < kBlocks; ++b) block_members_[b] = 0;
  }

  // Remove every working-set member whose row index is >= first (rows that are about to be
  // rewritten or withdrawn). Any subset of a dual feasible W is dual feasible, so the rest stays
  // a legal warm start.
  void drop_rows_from(int first) {
    for (int k = num_active_ - 1; k >= 0; --k)
      if (row_[k] >= first) remove(k);
  }

  // The working set's members, (row, side) for k < num_active() (side +1 upper, -1 lower, 0 an
  // equality), for a caller that keeps one to start a later solve from (seed).
  int member_row(int k) const { return row_[k]; }
  int member_side(int k) const { return side_[k]; }

  // Start the next solve from the members (row[k], side[k]), k < count, instead of the last
  // working set. Each enters with multiplier 0, so the set is dual feasible whatever it is, and
  // a legal start; a member dependent on those before it is left out. The solve then removes
  // the members that do not belong (zero steps) and adds what is missing, as after any warm
  // start; one whose bounds no longer suit (working_set_valid) makes it start cold.
  void seed(const Rows& rows, const int* row, const std::int8_t* side, int count) {
    reset();
    v_ = nullptr;  // the shifts of the bounds are the next solve's (vdot_), not a stale v's
    for (int k = 0; k < count; ++k) append_with(rows, row[k], side[k], 0);
  }

  void set_max_iterations(int n) { max_iterations_ = n > 0 ? n : 1; }
  int max_iterations() const { return max_iterations_; }
  int iterations() const { return iterations_; }
  // For a caller that returns before solve() (invalid data, a scaled bound that underflows):
  // iterations() then counts this call's work, 0, not the previous solve's.
  void clear_iterations() { iterations_ = 0; }
  int num_active() const { return num_active_; }

  // Solve for the shift v (length vars(); nullptr: zero) and the row bounds lo, hi (length rows();
  // +-infinity allowed, finite v and lo <= hi checked by the caller). scale (nullptr: the larger
  // finite bound) is each row's own size, to which its feasibility tolerance is relative: a
  // caller whose bounds are a limit plus a state-dependent shift (v_max - v0) passes the limit's,
  // so that a large v0 does not loosen the limit (the shift's rounding is allowed for apart),
  // times scale_factor.
  // On kOptimal, w() is the solution. On any other status W is cleared. Every loop is bounded:
  // at most max_iterations active-set changes, each O(rows vars).
  Status solve(const Rows& rows, const S* v, const S* lo, const S* hi, const S* scale = nullptr,
               S scale_factor = 1) {
    iterations_ = 0;
    v_ = v;
    scale_ = scale;
    scale_factor_ = scale_factor;
    v_norm_ = 0;
    if (v)
      for (int j = 0; j < rows.vars(); ++j) v_norm_ += std::fabs(v[j]);
    int equalities = 0;
    if (rows.may_have_equalities())
      for (int i = 0; i < rows.rows(); ++i) equalities += is_equality(rows, i, lo[i], hi[i]) ? 1 : 0;
    if (!working_set_valid(lo, hi, equalities)) reset();
    for (int k = 0; k < num_active_; ++k) vdot_[k] = shift_of(rows, row_[k], side_[k]);
    y_valid_ = 0;  // new bounds and v
    if (num_active_ == 0 && equalities > 0 && !add_equalities(rows, lo, hi))
      return fail(Status::kInfeasible);
    bool refactored = false, skip_search = false;
    int degenerate_run = 0, missed = 0, replaced = 0;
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
      const bool searched = !skip_search;
      if (searched) most_violated(rows, lo, hi, noise_, add_row, add_side);
      const bool found_by_search = searched && add_side != 0;  // (products_ and w_ are the search's)
      skip_search = false;
      if (add_side == 0) {
        // Apparently optimal: certify (refine w on W, then every row against its own bounds).
        const Verdict c = certify(rows, lo, hi, searched, add_row, add_side);
        if (c == Verdict::kCertified) return Status::kOptimal;
        if (c == Verdict::kResidual) {
          // Ill-conditioned W: refactorise once from scratch and go on; a second time, give up.
          if (refactored) return fail(Status::kNumericalFailure);
          refactor(rows);
          refactored = true;
          continue;
        }
        // A row the search could not see through the rounding of u is violated: add it, a
        // bounded number of times (the search may drop it again).
        if (++missed > kMaxActive) return fail(Status::kNumericalFailure);
      }
      // A member parallel to the entering row on its side (Rows::parallel: the same direction,
      // other bounds and softness) is the row it takes over from: it leaves now, its multiplier
      // passed on, instead of by the next iteration's dual step (where a transfer reaches its
      // speed limit, the velocity at t0 + Ts takes over from the mean control, on each axis).
      // Any multipliers >= 0 are a legal start. At most kMaxActive times a solve, so that two
      // such rows cannot take turns forever.
      // Where one block's row takes over, the other blocks' rows often do too (every axis reaches
      // its speed limit at once): those violated at this w are swapped in the same iteration
      // (takeovers), not one iteration each, found before append() reuses w_. The members they
      // replace leave together, the last in W first (leave()).
      // swap[0] is the search's row (it enters below), swap[1..swaps) the takeovers' rows.
      S lambda_new = 0;
      int swap[kBlocks + 1], swaps = 0;
      S swap_lambda[kBlocks + 1];
      std::int8_t swap_side[kBlocks + 1];
      const int parallel = rows.parallel(add_row);
      if (parallel >= 0 && replaced < kMaxActive && in_set_[parallel] == flag_of(add_side)) {
        swap[0] = add_row;
        swaps = 1;
        if (found_by_search)
          swaps += takeovers(rows, lo, hi, block_of(add_row), kMaxActive - 1 - replaced, swap + 1);
        leave(rows, swap, swaps, swap_lambda, swap_side);
        lambda_new = swap_lambda[0];
        replaced += swaps;
      }
      // Add the most violated constraint; while it is linearly dependent on W, take the dual ray
      // step that removes a blocking constraint (or proves infeasibility).
      for (;;) {
        if (append(rows, add_row, add_side)) break;
        int blk = -1;
        S t = 0;
        for (int k = 0; k < num_active_; ++k) {
          if (side_[k] == 0 || ray()[k] >= 0) continue;
          const S tk = -lambda_[k] / ray()[k];
          if (blk < 0 || tk < t) t = tk, blk = k;
        }
        if (blk < 0) {
          if (farkas(rows, lo, hi, add_row, add_side)) return fail(Status::kInfeasible);
          // The bounds are consistent: the row only looked violated through the rounding of
          // u (large v). Certify what there is instead of adding it.
          skip_search = true;
          break;
        }
        for (int k = 0; k < num_active_; ++k) lambda_[k] += t * ray()[k];
        lambda_new += t;
        degenerate_run = t > 0 ? 0 : degenerate_run + 1;
        remove(blk);
        if (++iterations_ >= max_iterations_) return fail(Status::kIterationLimit);
        if (degenerate_run > stall_limit) return fail(Status::kStalled);
      }
      if (!skip_search) lambda_[num_active_ - 1] = lambda_new;
      if (++iterations_ >= max_iterations_) return fail(Status::kIterationLimit);
      for (int t = 1; t < swaps; ++t) {
        append_with(rows, swap[t], swap_side[t], swap_lambda[t]);
        if (++iterations_ >= max_iterations_) return fail(Status::kIterationLimit);
      }
    }
  }

  // The step that needs no solve: with W empty and only block rows in use, w = -v (the
  // unconstrained minimiser) is the solution if every block provably holds there (block_holds),
  // which needs the blocks' gaps but not the bounds. A held block's gap is > 0, so none of its rows
  // is an equality either. True: w() is that solution, as solve() would have certified it (the
  // same w to the bit, no iteration). False: only w() is overwritten; call solve(). A caller that
  // forms the bounds per solve can leave them unformed when this answers: near the target, where
  // most steps of a docking loop are, forming them and the solve's passes were half a step.
  // rows_hold(b, w), where the provider knows the bounds: block b's rows all provably within
  // them at w, each side strictly (rows_hold_by_products in block_qp.hpp), for a block whose
  // norm alone cannot show it.
  template <typename RowsHold>
  bool solve_unconstrained(const Rows& rows, const S* v, const RowsHold& rows_hold) {
    iterations_ = 0;
    if constexpr (Rows::kBlocks > 0) {
      if (num_active_ != 0 || !v || rows.rows() != Rows::kBlocks * Rows::kRowsPerBlock) return false;
      for (int j = 0; j < rows.vars(); ++j) w_[j] = S(0) - v[j];  // solve()'s u - v with u = 0
      for (int b = 0; b < Rows::kBlocks; ++b)
        if (!block_holds(rows, b) && !rows_hold(b, static_cast<const S*>(w_))) return false;
      return true;
    }
    return false;
  }
  bool solve_unconstrained(const Rows& rows, const S* v) {
    return solve_unconstrained(rows, v, [](int, const S*) { return false; });
  }

  // The solution w = R x after kOptimal (certified against the bounds).
  const S* w() const { return w_; }

  // Multiplier of each row in the sign convention of the original rows: > 0 at the upper bound,
  // < 0 at the lower bound (for rows whose two sides differ, the sum of both sides' values).
  void multipliers(int num_rows, S* out) const {
    for (int i = 0; i < num_rows; ++i) out[i] = 0;
    for (int k = 0; k < num_active_; ++k) out[row_[k]] += (side_[k] < 0 ? -lambda_[k] : lambda_[k]);
  }

 private:
  enum : std::uint8_t { kUpper = 1, kLower = 2 };
  enum class Verdict { kCertified, kViolated, kResidual };
  static constexpr S eps() { return std::numeric_limits<S>::epsilon(); }
  static constexpr int kMaxPolish = 40;  // refinement passes of the certificate (a bound)
  static constexpr S kFarkasReach = S(1e6);  // how far out infeasibility is proven (farkas)

  // lo = hi is an equality row unless its two sides differ (a soft row with lo = hi is two
  // inequalities that the slack relaxes).
  static bool is_equality(const Rows& rows, int i, S lo, S hi) {
    return lo == hi && !rows.sides_differ(i);
  }
  static S bound_of(int side, S lo, S hi) { return side < 0 ? -lo : hi; }
  // How far a row with product c (the block part) and shared part d (the slack's) lies beyond
  // its bound on `side`: c + d - hi above, lo - (c - d) below (the slack relaxes both).
  static S excess(int side, S c, S d, S lo, S hi) { return side < 0 ? d - c + lo : c + d - hi; }
  static std::uint8_t flag_of(int side) { return side < 0 ? kLower : kUpper; }
  // A row that neither the search nor the certificate checks: both sides in W, or a hard row
  // with one side in W (the other is exactly dependent on it).
  static bool in_working_set(const Rows& rows, int i, std::uint8_t in) {
    return in == (kUpper | kLower) || (in != 0 && !rows.sides_differ(i));
  }
  // Row i's sides outside W (flags in) violated beyond tol, by value up / dn: the one violated
  // most in distance (value times inv, the inverse row norm), if more than worst, becomes
  // (worst, row, side).
  static void track_violation(std::uint8_t in, int i, S up, S dn, S tol, S inv, S& worst, int& row,
                              int& side) {
    if (!(in & kUpper) && up > tol && up * inv > worst) worst = up * inv, row = i, side = 1;
    if (!(in & kLower) && dn > tol && dn * inv > worst) worst = dn * inv, row = i, side = -1;
  }
  // Rounding of one row product relative to sum_j |e_ij u_j| (a dot product of vars() terms).
  S rounding(const Rows& rows) const { return S(2) * S(rows.vars() + 2) * eps(); }
  // The absolute rounding of a row's product where its values are subnormal: each term is off by
  // up to denorm_min / 2, and each refinement's correction is quantised the same way (a limit of
  // 0 pinned by 12 rows settled 61 denorm_min out). Below BlockQp::hard_rows_hold's floor,
  // 64 (vars + 2) denorm_min, with tolerance()'s 4 (vars + 2) beside it.
  S subnormal_rounding(const Rows& rows) const {
    return S(32) * S(rows.vars() + 2) * std::numeric_limits<S>::denorm_min();
  }
  // Row i's own tolerance: feasibility relative to the row's size, plus the rounding of the
  // (shifted) bounds, plus the absolute rounding of subnormal arithmetic (a limit of exactly 0 --
  // u_min = u_max = 0 -- has no size: its row is polished until the value is subnormal, where
  // each product of the row's dot is off by up to denorm_min / 2). Not the least normal number:
  // that is 2^52 times larger, and after the scaling of large data (2^-997 at |x| = 1e300) it
  // exceeded the scaled limits themselves, so kOptimal plans broke a 1e-3 limit by up to 9e-5 of
  // it. The rounding of the row's product (rounding() times its magnitude) is added where a
  // check needs it.
  S tolerance(const Rows& rows, int i, const S* lo, const S* hi) const {
    const S b = larger_finite_magnitude(lo[i], hi[i]), size = scale_ ? scale_[i] * scale_factor_ : b;
    return SolverTolerances<S>::feasibility * size + rounding(rows) * b +
           S(4) * S(rows.vars() + 2) * std::numeric_limits<S>::denorm_min();
  }
  S shift_of(const Rows& rows, int row, int side) const {
    return v_ ? rows.dot(row, side == 0 ? 1 : side, v_) : S(0);
  }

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
      // dependent: the row's value is fixed by W. Infeasible only if the combination proves it
      // (farkas, both signs); else redundant within the rounding of the ray -- a ray off by
      // 1e-16 on a row bounded by 1 had "implied" 1e-16 for rows bounded by 0, and consistent
      // rows were infeasible -- and the certificate checks the row like any other.
      if (farkas(rows, lo, hi, i, 0)) return false;
    }
    return true;
  }

  // A dependent entering row with no blocking member: y = (1, ray_W) >= 0 on the inequality
  // members combines the rows to (about) zero, so every feasible w has y'E w <= y'b. Infeasible
  // only if that combined bound, computed from the bounds alone (no v), is negative beyond its
  // rounding: the search's "violation" of the row carries the rounding of u, which for large v
  // exceeds the bounds, and a row violated only by that had made a feasible problem infeasible.
  // The combination itself is checked as a vector, r = e_new + sum_k ray_k e_k = 0 to rounding:
  // with W full or ill-conditioned the ray is only as accurate as W's conditioning, and a
  // combination of soft rows can never vanish (their slack entries add up), yet an inaccurate
  // ray once made an all-soft (always feasible) problem "infeasible".
  // What the combination proves: every feasible w has r . w <= beta, so none lies within
  // |w|_inf <= rho while beta < -|r|_1 rho. A residual r that is only rounding may stand for an
  // exact zero (a true certificate) or for rows that meet far out: rows 2e-11 rad apart held
  // together at |x| = 6e9 with a margin of 8e-6, and their r of 7e-14 had been read as zero.
  // So the proof is accepted only out to kFarkasReach times the problem's own size in w, the
  // metric of the cost (|v|, the unconstrained minimiser, plus the largest finite bound or limit
  // over its row norm: a velocity limit of 10 pinned at v0 = 10 leaves shifted bounds of one ulp,
  // no size): kInfeasible means no point within that reach holds the rows, and one beyond it
  // would cost 1e12 times the problem's scale. A problem feasible only farther out is not proven
  // infeasible (the caller ends in kNumericalFailure instead).
  // A combination with weight on a soft row proves nothing: the shared slack relaxes every soft
  // row at once, so r has a slack entry of the sign that lets w's slack entry satisfy r . w <=
  // beta. It may be lost in r's rounding (softness 1e-6 against a control weight of 1e-12), and
  // an all-soft problem, always feasible, was "infeasible".
  // side 0: an equality row found dependent on W (add_equalities); either sign of beta proves.
  bool farkas(const Rows& rows, const S* lo, const S* hi, int row, int side) {
    if (rows.sides_differ(row)) return false;
    for (int k = 0; k < num_active_; ++k)
      if (side_[k] != 0 && ray()[k] > 0 && rows.sides_differ(row_[k])) return false;
    const int s = side == 0 ? 1 : side;
    S beta = bound_of(s, lo[row], hi[row]), size = std::fabs(beta);
    S length = 1 / rows.inv_norm(row);
    S reach = 0;  // each row's size: its bounds, or its limit where the bounds are shifted by it
    for (int i = 0; i < rows.rows(); ++i) {
      const S bound = larger_finite_magnitude(lo[i], hi[i]);
      const S own = scale_ ? std::fmax(bound, scale_[i] * scale_factor_) : bound;
      reach = std::fmax(reach, own * rows.inv_norm(i));
    }
    reach += v_norm_;
    for (int k = 0; k < num_active_; ++k) {
      const S b = ray()[k] * bound_of(side_[k] == 0 ? 1 : side_[k], lo[row_[k]], hi[row_[k]]);
      beta += b, size += std::fabs(b);
    }
    const S* r_vec = ray_residual(rows, row, s, length);
    S r = 0, r1 = 0;
    for (int j = 0; j < rows.vars(); ++j) r = std::fmax(r, std::fabs(r_vec[j])), r1 += std::fabs(r_vec[j]);
    const S noise = 64 * eps() * S(rows.vars()) * length;
    const S proven = SolverTolerances<S>::feasibility * size + (r1 + noise) * kFarkasReach * reach;
    return r <= noise && (side == 0 ? std::fabs(beta) : -beta) > proven;
  }

  // A failed append's ray is kept in lambda_star_'s storage: it is used before the next KKT
  // solve writes lambda*, never beside it (one per-member vector fewer).
  S* ray() { return lambda_star_; }
  // A residual vector of vars() entries (append's dependence test, farkas) is formed in the
  // search's products' storage: each is followed by a KKT solve and a new search (or, after
  // farkas, a certificate that forms the products again) before products_ is read.
  S* scratch() {
    if constexpr (kProductsHoldVars) return products_;
    return scratch_;
  }
  // The combination r = e_new + sum_k ray_k e_k of the entering (row, side s) with W by the ray
  // in ray(), formed in scratch(); length gains sum_k |ray_k| |e_k|, the scale of r's rounding
  // (append's dependence test, farkas). Out of line: it is off the ordinary path, and inlined
  // twice it tipped GCC's inlining of the solve into Controller<8,6>'s slow code (+4 % on the M7).
  [[gnu::noinline]] const S* ray_residual(const Rows& rows, int row, int s, S& length) {
    S* r = scratch();
    for (int j = 0; j < rows.vars(); ++j) r[j] = 0;
    rows.axpy(row, s, 1, r);
    for (int k = 0; k < num_active_; ++k) {
      rows.axpy(row_[k], side_[k] == 0 ? 1 : side_[k], ray()[k], r);
      length += std::fabs(ray()[k]) / rows.inv_norm(row_[k]);
    }
    return r;
  }

  S& L(int i, int j) { return l_[i * (i - 1) / 2 + j]; }
  S L(int i, int j) const { return l_[i * (i - 1) / 2 + j]; }

  // Append (row, side) to W, extending L D L'. If the entering row is (numerically) dependent on W,
  // W is left unchanged, ray() holds p with e_new = -sum_k p_k e_k, and false is returned.
  bool append(const Rows& rows, int row, int side) {
    const int m = num_active_;
    const int s = side == 0 ? 1 : side;
    const S nrm = rows.inner(row, s, row, s);
    S* y = w_;  // y = L^-1 r, in w_'s storage: the KKT solve that follows an append writes w again
    for (int k = 0; k < m; ++k) y[k] = rows.inner(row_[k], side_[k] == 0 ? 1 : side_[k], row, s);
    forward(y);
    S pivot = nrm;
    for (int k = 0; k < m; ++k) pivot -= y[k] * y[k] / d_[k];
    const bool full = m >= rows.vars();
    if (full || !(pivot > SolverTolerances<S>::pivot * nrm)) {
      for (int k = 0; k < m; ++k) ray()[k] = y[k];
      backward(ray());  // G^-1 r = L^-T D^-1 y
      for (int k = 0; k < m; ++k) ray()[k] = -ray()[k];
      // A small pivot is a difference of nearly equal terms whose rounding grows with the
      // conditioning of W: it let a tenth row into a 9-dimensional span (multipliers 1e16,
      // a wrong "optimum"). The distance of e_new from span(W) computed as a vector,
      // r = e_new + sum_k ray_k e_k, is accurate to the rounding of that sum, and decides: the
      // row is dependent only if |r| is within that rounding. (A fixed angle would do worse the
      // other way: rows 5e-9 rad apart with bounds 3e-5 apart were "parallel", hence
      // infeasible, although points 4e3 out held both.)
      if (!full) {
        S size = std::sqrt(nrm);
        const S* r_vec = ray_residual(rows, row, s, size);
        pivot = 0;
        for (int j = 0; j < rows.vars(); ++j) pivot += r_vec[j] * r_vec[j];
        const S noise = 64 * eps() * S(rows.vars()) * size;
        if (!(pivot > noise * noise) || !std::isfinite(pivot)) return false;
      }
      if (full || !(pivot > 0)) return false;
    }
    if (m > 0)
      for (int k = 0; k < m; ++k) L(m, k) = y[k] / d_[k];
    d_[m] = pivot;
    row_[m] = static_cast<RowIndex>(row);
    side_[m] = static_cast<std::int8_t>(side);
    lambda_[m] = 0;
    vdot_[m] = shift_of(rows, row, side);
    in_set_[row] = static_cast<std::uint8_t>(in_set_[row] | (side == 0 ? (kUpper | kLower) : flag_of(side)));
    if (block_of(row) < kBlocks) ++block_members_[block_of(row)];
    num_active_ = m + 1;
    return true;
  }

  // Remove W member k: a rank-one update of the trailing factor, then close the gap. Out of line:
  // inlined at solve()'s three calls, it cost the Teensy image 5.5 KB.
  [[gnu::noinline]] void remove(int k) {
    const int m = num_active_;
    if (y_valid_ > k) y_valid_ = k;
    in_set_[row_[k]] &= static_cast<std::uint8_t>(side_[k] == 0 ? 0 : ~flag_of(side_[k]));
    if (block_of(row_[k]) < kBlocks) --block_members_[block_of(row_[k])];
    S a = d_[k];
    S* work = lambda_star_;  // free between a step's multipliers and the next KKT solve
    for (int i = k + 1; i < m; ++i) work[i] = L(i, k);
    for (int j = k + 1; j < m; ++j) {
      const S p = work[j];
      const S dj = d_[j] + a * p * p;
      const S b = p * a / dj;
      a = d_[j] * a / dj;
      d_[j] = dj;
      for (int i = j + 1; i < m; ++i) {
        work[i] -= p * L(i, j);
        L(i, j) += b * work[i];
      }
    }
    for (int i = k + 1; i < m; ++i) {
      for (int j = 0; j < k; ++j) L(i - 1, j) = L(i, j);
      for (int j = k + 1; j < i; ++j) L(i - 1, j - 1) = L(i, j);
      d_[i - 1] = d_[i];
      row_[i - 1] = row_[i];
      side_[i - 1] = side_[i];
      lambda_[i - 1] = lambda_[i];
      vdot_[i - 1] = vdot_[i];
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
    for (int k = 0; k < m; ++k) append_with(rows, row[k], side[k], lam[k]);
  }

  // x <- L^-1 x and x <- L^-T D^-1 x, in place: with both, x <- (E_W E_W')^-1 x. Both walk L by
  // its packed rows (L^-T as the axpy form: each x_i, once final, leaves the entries before it).
  void forward(S* x) const {
    for (int k = 1; k < num_active_; ++k) {
      const S* lk = &l_[k * (k - 1) / 2];
      S t = x[k];
      for (int j = 0; j < k; ++j) t -= lk[j] * x[j];
      x[k] = t;
    }
  }
  // Always inlined: left to its heuristics, GCC compiled Controller<8,6>'s steps 4 % slower on
  // the M7 (mean and worst step) after unrelated changes elsewhere, e.g. in the controller's
  // members; inlined, the figures stay put.
  [[gnu::always_inline]] void backward(S* x) const {
    for (int k = 0; k < num_active_; ++k) x[k] /= d_[k];
    for (int i = num_active_ - 1; i > 0; --i) {
      const S* li = &l_[i * (i - 1) / 2];
      const S xi = x[i];
      for (int j = 0; j < i; ++j) x[j] -= li[j] * xi;
    }
  }

  // lambda* = -(E_W E_W')^-1 d_W, d the bounds of u = w + v: b_k + e_k . v. Its forward half
  // y = L^-1 (-d_W) is kept between the iterations of a solve: an append leaves y's entries as
  // they were (L gains a last row), a removal those before the removed member; only the rest is
  // formed (forward()'s loop fused with the right-hand side: the same operations, the same values,
  // and 0.6 % fewer M7 instructions a step than calling it).
  void solve_kkt(const S* lo, const S* hi) {
    for (int k = y_valid_; k < num_active_; ++k) {
      const S* lk = &l_[k * (k - 1) / 2];
      S t = -(bound_of(side_[k], lo[row_[k]], hi[row_[k]]) + vdot_[k]);
      for (int j = 0; j < k; ++j) t -= lk[j] * y_[j];
      y_[k] = t;
    }
    y_valid_ = num_active_;
    for (int k = 0; k < num_active_; ++k) lambda_star_[k] = y_[k];
    backward(lambda_star_);
  }

  // u = -E_W' lambda, w = u - v, and the rounding noise of both, which bounds how well the search
  // can see a row: with large multipliers (a nearly infeasible hard set) or a large v it exceeds
  // the bounds themselves. It only stops the search; the certificate never uses it.
  void primal_from_multipliers(const Rows& rows) {
    const int n = rows.vars();
    for (int j = 0; j < n; ++j) w_[j] = 0;  // u, then w = u - v in place
    S sum = v_norm_;
    for (int k = 0; k < num_active_; ++k) {
      rows.axpy(row_[k], side_[k] == 0 ? 1 : side_[k], -lambda_[k], w_);
      sum += std::fabs(lambda_[k]) / rows.inv_norm(row_[k]);
    }
    S big = 0;
    for (int j = 0; j < n; ++j) {
      if (v_) w_[j] -= v_[j];
      big = std::fmax(big, std::fabs(w_[j]));
    }
    noise_ = 4 * eps() * sum + rounding(rows) * big * std::sqrt(S(n));
  }

  // The bound outside W violated most in distance (violation / row norm, as DAQP: raw values
  // would favour rows of large norm) at w; side 0 if none is violated beyond the row's tolerance
  // plus extra (scaled by the row norm). Ties: lowest index. A hard row whose other side is in W
  // is skipped: that side is exactly dependent (-e), and lo <= hi, so it can only look violated
  // through rounding -- adding it made W singular and let the multipliers diverge.
  // The same pass makes the certificate's check of these rows at this w, kept in cert_row_,
  // cert_side_: when the search finds nothing and certify() need not refine w, that is its
  // verdict, and the rows are not passed over a second time (a third of a warm step's work). It
  // checks them against their own tolerances; only if one is beyond its own does the full check
  // (check_rows, with the rounding of each product) run.
  // With blocks (Rows::kBlocks > 0), a block that block_holds() proves within its bounds is
  // neither multiplied nor scanned: near the target, where most steps are, every block.
  void most_violated(const Rows& rows, const S* lo, const S* hi, S extra, int& row, int& side) {
    S worst = 0, cert_worst = 0;
    side = 0;
    cert_side_ = 0;
    const auto scan = [&](int i) {
      const S c = products_[i], d = rows.shared(i, w_);
      const S up = excess(1, c, d, lo[i], hi[i]), dn = excess(-1, c, d, lo[i], hi[i]);  // -inf: no bound
      if (!(up > 0) && !(dn > 0)) return;  // within its bounds (most rows): no tolerance needed
      const std::uint8_t in = in_set_[i];
      if (in != 0) {  // a member's row: a side in W is the certificate's to check, not the search's
        if (in_working_set(rows, i, in)) return;
        const bool up_outside = !(in & kUpper) && up > 0, dn_outside = !(in & kLower) && dn > 0;
        if (!up_outside && !dn_outside) return;
      }
      const S inv = rows.inv_norm(i);
      // once a row enters (side != 0) the certificate's verdict is not needed: only a row that
      // would beat the entering one needs its tolerance
      if (side != 0 && !(up * inv > worst) && !(dn * inv > worst)) return;
      const S own = tolerance(rows, i, lo, hi);
      track_violation(in, i, up, dn, own + extra / inv, inv, worst, row, side);
      if (side != 0) return;  // a row enters: the certificate's verdict is not needed
      track_violation(in, i, up, dn, own, inv, cert_worst, cert_row_, cert_side_);
    };
    bool held[kBlocks] = {}, screened = false;
    for (int b = 0; b < Rows::kBlocks; ++b) screened = (held[b] = block_holds(rows, b)) || screened;
    if (!screened) {
      rows.products(w_, products_);
      for (int i = 0; i < rows.rows(); ++i) scan(i);
    } else if constexpr (Rows::kBlocks > 0) {  // the blocks not held, then the rest
      constexpr int kPer = Rows::kRowsPerBlock;
      rows.products(w_, products_, held);
      for (int b = 0; b < Rows::kBlocks; ++b)
        for (int i = b * kPer; i < (held[b] ? b * kPer : (b + 1) * kPer); ++i) scan(i);
      for (int i = Rows::kBlocks * kPer; i < rows.rows(); ++i) scan(i);
    }
    // A row beyond its own tolerance (rare): the certificate's full check of every row decides
    // (with every product: a held block's were not formed).
    if (side == 0 && cert_side_ != 0) {
      if (screened) rows.products(w_, products_);
      check_rows(rows, lo, hi, cert_row_, cert_side_);
    }
  }

  // Rows outside W, one per block other than `skip` and at most `most`, that take over from a
  // parallel member (Rows::parallel) as the search's entering row did: violated beyond the
  // search's threshold on the member's side at this w, by this search's products (a block with
  // a member is never held, so its products are formed). Into row[], their count returned.
  int takeovers(const Rows& rows, const S* lo, const S* hi, int skip, int most, int* row) const {
    int n = 0;
    if constexpr (Rows::kBlocks > 0) {
      constexpr int kPer = Rows::kRowsPerBlock;
      for (int b = 0; b < Rows::kBlocks && n < most; ++b) {
        if (b == skip || block_members_[b] == 0) continue;
        for (int i = b * kPer; i < (b + 1) * kPer; ++i) {
          const int p = rows.parallel(i);
          if (p < 0 || in_set_[i] != 0 || !(in_set_[p] == kUpper || in_set_[p] == kLower)) continue;
          const S c = products_[i], d = rows.shared(i, w_);
          const S violation = excess(in_set_[p] == kUpper ? 1 : -1, c, d, lo[i], hi[i]);
          if (violation > tolerance(rows, i, lo, hi) + noise_ / rows.inv_norm(i)) {
            row[n++] = i;
            break;
          }
        }
      }
    }
    return n;
  }

  // The parallel members of row[0..count) (each in its own block) leave W, their multipliers
  // and sides into lambda[], side[]. The last in W leaves first: a removal updates only the
  // factor's rows after it. Out of line: it is rare.
  [[gnu::noinline]] void leave(const Rows& rows, const int* row, int count, S* lambda,
                             std::int8_t* side) {
    int at[kBlocks + 1];  // each member's place in W; -1 once it has left
    for (int j = 0; j < count; ++j) {
      const int member = rows.parallel(row[j]);
      int k = 0;
      while (row_[k] != member) ++k;
      at[j] = k, lambda[j] = lambda_[k], side[j] = side_[k];
    }
    for (int left = 0; left < count; ++left) {
      int last = 0;
      for (int j = 1; j < count; ++j) last = at[j] > at[last] ? j : last;
      remove(at[last]);
      at[last] = -1;
    }
  }
  // Row `row` enters W with multiplier lambda (>= 0: a seed's 0, refactor's kept one, a
  // takeover's member's). A dependent row is not forced in, and W is one smaller, which is as
  // legal (any subset of a dual feasible W is). Out of line: none of its callers is hot.
  [[gnu::noinline]] void append_with(const Rows& rows, int row, int side, S lambda) {
    if (append(rows, row, side)) lambda_[num_active_ - 1] = lambda;
  }

  // Block b's rows all hold at w, proven without their products. Its rows have norm 1 and act on
  // the block's variables and the slack only, so |e . w| <= r, r the norm of w there (Cauchy-
  // Schwarz); r below the provider's gap (<= every min(hi, -lo) of the block) puts every side
  // strictly within its bound: the search's c + d - hi and d - c + lo are then negative as
  // computed too, since the factor (1 + 64 (vars + 4) eps) exceeds the rounding of the products,
  // of the rows' norms, of r^2 and of gap^2 (a normal number: no subnormal rounding beside it).
  // A block with a W member is not held: certify() reads its members' products.
  bool block_holds(const Rows& rows, int b) const {
    if constexpr (Rows::kBlocks > 0) {
      if (block_members_[b] != 0) return false;
      const S gap = rows.block_gap(b), gap2 = gap * gap;
      const S margin = 1 + S(64 * (rows.vars() + 4)) * eps();
      return gap2 >= std::numeric_limits<S>::min() && rows.block_norm2(b, w_) * margin < gap2;
    }
    return false;
  }

  // One step of refinement of w on the active rows: E_W dw = r (the minimum-norm correction),
  // r_k = b_k - e_k . w, with lambda updated to keep w + v = -E_W' lambda. The residuals come
  // from the bounds and w only, so they are as accurate as the data. A row within its own
  // tolerance whose residual is also within the rounding of its product is left (r_k = 0):
  // correcting it corrects nothing, and its correction moved the other rows by the rounding of
  // it, so that rows of limit 0 (whose tolerance is subnormal) never settled beside a row of
  // ordinary size (u_min = u_max = 0 with a soft velocity limit in use: an axis pinned at 4e-28
  // against 3e-322 by the correction of a velocity row's last ulp, kNumericalFailure on 83 of
  // 2,400 steps). A row beyond its tolerance is corrected whatever its rounding (certify()).
  void polish(const Rows& rows, const S* lo, const S* hi) {
    const int m = num_active_;
    for (int k = 0; k < m; ++k) {
      const int i = row_[k], s = side_[k] == 0 ? 1 : side_[k];
      const S r = bound_of(s, lo[i], hi[i]) - rows.dot(i, s, w_), a = std::fabs(r);
      const bool settled = a <= tolerance(rows, i, lo, hi) &&
                           a <= rounding(rows) * rows.magnitude(i, w_) + subnormal_rounding(rows);
      lambda_star_[k] = settled ? S(0) : r;
    }
    forward(lambda_star_);
    backward(lambda_star_);
    for (int k = 0; k < m; ++k) {
      rows.axpy(row_[k], side_[k] == 0 ? 1 : side_[k], lambda_star_[k], w_);
      lambda_[k] -= lambda_star_[k];
    }
  }

  // Before reporting optimal (KKT in the problem's own bounds; stationarity holds by
  // construction, w + v = -E_W' lambda): w finite, W rows at their bounds, multipliers of the
  // right sign (up to rounding), every other row within its bounds, each to
  //     feasibility * (larger finite bound of the row) + rounding of the row's product.
  // kViolated names the most violated row outside W in (row, side).
  Verdict certify(const Rows& rows, const S* lo, const S* hi, bool products_current, int& row,
                  int& side) {
    const int n = rows.vars(), m = num_active_;
    // First w as the search left it (products_current: products_ and cert_row_ are the
    // search's at this w): for ordinary data W holds there to the rows' own tolerances, and
    // nothing is refined or recomputed. Otherwise each refinement pass shrinks the error of w by
    // about eps cond(E_W E_W'), from eps |v| to the rounding of w: one pass for ordinary data, up
    // to a few dozen when |v| exceeds the bounds by 1e300. Stop when W holds or a pass no longer
    // halves any row's residual.
    S last[kMaxActive];  // each row's residual after the previous pass
    bool refined = false;
    for (int pass = 0;; ++pass) {
      for (int j = 0; j < n; ++j)
        if (!std::isfinite(w_[j])) return Verdict::kResidual;
      bool at_bounds = true, exact = true, progress = false;
      for (int k = 0; k < m; ++k) {
        const int i = row_[k], s = side_[k] == 0 ? 1 : side_[k];
        // the search's products are at this w on the first pass (e . w = +-c . w + d . w)
        const S e = pass == 0 && products_current ? (s < 0 ? -products_[i] : products_[i]) + rows.shared(i, w_)
                                                  : rows.dot(i, s, w_);
        const S r = std::fabs(e - bound_of(s, lo[i], hi[i]));
        // within the first of tolerance()'s terms (all >= 0), the row's size: within its own
        const bool within_size = scale_ && r <= SolverTolerances<S>::feasibility * scale_[i] * scale_factor_;
        const S own = within_size ? S(0) : tolerance(rows, i, lo, hi);
        if (!within_size && !(r <= own)) {
          // within the rounding of its product, relative and (subnormal values) absolute
          at_bounds = at_bounds && r <= own + rounding(rows) * rows.magnitude(i, w_) + subnormal_rounding(rows);
          exact = false;
          progress = progress || pass <= 1 || r < last[k] / 2;
        }
        last[k] = r;
      }
      // Within the rows' own tolerances: done. Within only the rounding of a row's product (a
      // row whose terms cancel 1e7-fold, mag >> bound) a residual is still a broken limit in the
      // original units (1.2e-8 of u_max, from the fuzzer): polish on while a pass halves some
      // row's residual. Per row, not the worst of them: a soft row of another axis, at its
      // rounding floor (w of 61 against bounds of 1e-263), had stopped the passes while a hard
      // row was still 3.5e-8 of its limit out.
      if (exact) break;
      if (refined && (!progress || pass > kMaxPolish)) {
        if (at_bounds) break;
        return Verdict::kResidual;
      }
      polish(rows, lo, hi);
      refined = true;
    }
    S lmax = 0;
    for (int k = 0; k < m; ++k) lmax = std::fmax(lmax, std::fabs(lambda_[k]));
    for (int k = 0; k < m; ++k) {
      if (side_[k] == 0 || lambda_[k] >= 0) continue;
      if (-lambda_[k] > 16 * eps() * lmax) return Verdict::kResidual;
      lambda_[k] = 0;  // zero within rounding (a degenerate row)
    }
    if (!refined && products_current) {  // the search's pass checked every row at this w
      row = cert_row_, side = cert_side_;
      return side == 0 ? Verdict::kCertified : Verdict::kViolated;
    }
    rows.products(w_, products_);
    check_rows(rows, lo, hi, row, side);
    return side == 0 ? Verdict::kCertified : Verdict::kViolated;
  }

  // The certificate's check of the rows outside W at w (products_ at w): the one violated
  // most in (row, side), side 0 if none. A side is violated beyond the row's own tolerance plus
  // the rounding of its product; where only that rounding separates it from the own tolerance,
  // the product is formed again, compensated, and that value decides: the rounding bound mag is
  // loose (for BlockRows sqrt(NB) times the axis's largest |w_j|), and a warm step on data of
  // 1e200 had passed a row 1.26e-9 of its limit out (property finding 3).
  void check_rows(const Rows& rows, const S* lo, const S* hi, int& row, int& side) {
    S worst = 0;
    side = 0;
    for (int i = 0; i < rows.rows(); ++i) {
      const std::uint8_t in = in_set_[i];
      if (in_working_set(rows, i, in)) continue;
      const S c = products_[i], d = rows.shared(i, w_), own = tolerance(rows, i, lo, hi);
      S up = excess(1, c, d, lo[i], hi[i]), dn = excess(-1, c, d, lo[i], hi[i]);
      S tol = own + rounding(rows) * rows.magnitude(i, w_);
      if ((up > own || dn > own) && !(up > tol || dn > tol)) {
        const S exact = rows.product_accurate(i, w_);
        up = excess(1, exact, d, lo[i], hi[i]), dn = excess(-1, exact, d, lo[i], hi[i]);
        tol = own + S(4) * eps() * (std::fabs(exact) + std::fabs(d));
      }
      track_violation(in, i, up, dn, tol, rows.inv_norm(i), worst, row, side);
    }
  }

  int max_iterations_ = 1000;
  int iterations_ = 0;
  int num_active_ = 0;
  // a member's row, in the smallest type that holds every row index (1 B instead of 4 a member
  // at Controller<3,3>)
  using RowIndex = std::conditional_t<(kMaxRows <= 256), std::uint8_t,
                                      std::conditional_t<(kMaxRows <= 32768), std::int16_t, int>>;
  RowIndex row_[kMaxActive];
  std::int8_t side_[kMaxActive];  // +1 upper, -1 lower, 0 equality (free multiplier)
  S lambda_[kMaxActive];
  S lambda_star_[kMaxActive];
  S y_[kMaxActive];  // L^-1 (-d_W) for the first y_valid_ members (solve_kkt)
  int y_valid_ = 0;
  S d_[kMaxActive];
  S vdot_[kMaxActive];  // e_k . v of each member: the shift of its bound in u
  S l_[kMaxActive * (kMaxActive - 1) / 2 + 1];
  // scratch(): products_ where it holds vars() entries (BlockRows: always), else its own
  static constexpr bool kProductsHoldVars = kMaxRows >= kMaxVars;
  S scratch_[kProductsHoldVars ? 1 : kMaxVars];
  S w_[kMaxVars];
  const S* v_ = nullptr;      // during solve()
  const S* scale_ = nullptr;  // during solve()
  S scale_factor_ = 1;
  S v_norm_ = 0;
  S noise_ = 0;
  S products_[kMaxRows];
  int cert_row_ = 0, cert_side_ = 0;  // the certificate's verdict at the search's w
  std::uint8_t in_set_[kMaxRows];
  // Screening (most_violated): each block's W members.
  static constexpr int kBlocks = Rows::kBlocks > 0 ? Rows::kBlocks : 1;
  static constexpr int block_of(int row) {
    if constexpr (Rows::kBlocks > 0) return row / Rows::kRowsPerBlock;
    return kBlocks;  // none
  }
  std::uint8_t block_members_[kBlocks];
};

}  // namespace mpc3
