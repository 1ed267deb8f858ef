// The active-set solver on a general dense QP with runtime sizes inside static storage:
//     min 0.5 x'Hx + f'x   s.t.   lo <= A x <= hi,
// H = L L' factorised once by setup(); per solve only f and the bounds change. Capacity is a
// template parameter (MaxVars, MaxRows); nothing is allocated.
#pragma once

#include <cmath>

#include "active_set.hpp"
#include "cholesky.hpp"
#include "scaling.hpp"

namespace mpc3 {

// Rows provider over a dense transformed row matrix M = A L^-T (row-major), each row scaled to
// unit norm (the bounds are scaled with it by DenseQp): an ill-scaled H puts entries of 1e150 in
// M, whose squares would overflow. Both sides of a row are the same row.
template <int MaxVars, int MaxRows, typename S>
class DenseRows {
 public:
  using Scalar = S;
  static constexpr int kMaxVars = MaxVars;
  static constexpr int kMaxRows = MaxRows;
  static constexpr int kBlocks = 0;  // no row acts on a part of the variables only (no screening)

  int rows() const { return rows_; }
  int vars() const { return vars_; }
  S* row(int i) { return m_ + i * MaxVars; }
  const S* row(int i) const { return m_ + i * MaxVars; }
  void resize(int vars, int rows) { vars_ = vars, rows_ = rows; }
  // After the rows are written: scale each to unit norm (computed without overflow) and keep
  // the factor for the bounds. False if an entry is not finite. A zero row stays zero.
  bool normalize() {
    for (int i = 0; i < rows_; ++i) {
      S* r = row(i);
      S big = 0;
      for (int j = 0; j < vars_; ++j) big = std::fmax(big, std::fabs(r[j]));
      if (!std::isfinite(big)) return false;
      S sum = 0;
      for (int j = 0; j < vars_ && big > 0; ++j) sum += (r[j] / big) * (r[j] / big);
      const S n = big * std::sqrt(sum);
      if (!(n > 0)) {
        row_scale_[i] = 1;
        continue;
      }
      for (int j = 0; j < vars_; ++j) r[j] /= n;  // not * (1 / n): 1 / n may be subnormal
      row_scale_[i] = 1 / n;
    }
    return true;
  }
  // 1 / the row's norm before normalize() (the bounds' factor; 1 for a zero row).
  S row_scale(int i) const { return row_scale_[i]; }
  S inv_norm(int) const { return 1; }
  bool may_have_equalities() const { return true; }
  S shared(int, const S*) const { return 0; }
  void products(const S* u, S* out) const {
    for (int i = 0; i < rows_; ++i) out[i] = dot(i, 1, u);
  }
  S magnitude(int i, const S* u) const {
    const S* r = row(i);
    S s = 0;
    for (int j = 0; j < vars_; ++j) s += std::fabs(r[j] * u[j]);
    return s;
  }

  S product_accurate(int i, const S* u) const {
    CompensatedDot<S> s;
    const S* r = row(i);
    for (int j = 0; j < vars_; ++j) s.add(r[j], u[j]);
    return s.value();
  }
  bool sides_differ(int) const { return false; }
  int parallel(int) const { return -1; }  // (BlockRows::parallel)
  S dot(int i, int side, const S* u) const {
    const S* r = row(i);
    S s = 0;
    for (int j = 0; j < vars_; ++j) s += r[j] * u[j];
    return side < 0 ? -s : s;
  }
  void axpy(int i, int side, S c, S* u) const {
    const S* r = row(i);
    if (side < 0) c = -c;
    for (int j = 0; j < vars_; ++j) u[j] += c * r[j];
  }
  S inner(int i, int si, int j, int sj) const {
    const S *a = row(i), *b = row(j);
    S s = 0;
    for (int k = 0; k < vars_; ++k) s += a[k] * b[k];
    return si * sj < 0 ? -s : s;
  }

 private:
  int vars_ = 0, rows_ = 0;
  S m_[MaxRows * MaxVars];
  S row_scale_[MaxRows > 0 ? MaxRows : 1];
};

template <int MaxVars, int MaxRows, typename S = double>
class DenseQp {
 public:
  static constexpr int kMaxVars = MaxVars;
  static constexpr int kMaxRows = MaxRows;

  int vars() const { return vars_; }
  int rows() const { return rows_; }
  int iterations() const { return solver_.iterations(); }
  void reset() { solver_.reset(); }
  void set_max_iterations(int n) { solver_.set_max_iterations(n); }
  int max_iterations() const { return solver_.max_iterations(); }

  // H: vars x vars symmetric positive definite, A: rows x vars, both row-major. On failure
  // (sizes, non-finite entries, asymmetry beyond 1e3 eps max|H|, not positive definite) nothing
  // changes. The lower triangle of H is the one used.
  Status setup(int vars, int rows, const S* H, const S* A) {
    if (vars < 1 || vars > MaxVars || rows < 0 || rows > MaxRows || !H || (rows > 0 && !A))
      return Status::kInvalidData;
    S scale = 0;
    for (int i = 0; i < vars * vars; ++i) {
      if (!std::isfinite(H[i])) return Status::kInvalidData;
      scale = std::fmax(scale, std::fabs(H[i]));
    }
    for (int i = 0; i < rows * vars; ++i)
      if (!std::isfinite(A[i])) return Status::kInvalidData;
    for (int i = 0; i < vars; ++i)
      for (int j = 0; j < i; ++j)
        if (std::fabs(H[i * vars + j] - H[j * vars + i]) > S(1e3) * eps() * scale)
          return Status::kInvalidData;
    for (int i = 0; i < vars; ++i)
      for (int j = 0; j < vars; ++j) work_l_[i * MaxVars + j] = H[i * vars + j];
    if (!cholesky_in_place(work_l_, vars, MaxVars, S(1e2) * eps())) return Status::kInvalidData;
    // M row i = L^-1 a_i, normalised. An ill-scaled H can make an entry overflow: every row is
    // checked before anything is stored, so that a failure leaves the previous problem intact.
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < vars; ++j) v_[j] = A[i * vars + j];
      lower_solve(work_l_, vars, MaxVars, v_);
      for (int j = 0; j < vars; ++j)
        if (!std::isfinite(v_[j])) return Status::kInvalidData;
    }
    for (int i = 0; i < vars * MaxVars; ++i) l_[i] = work_l_[i];
    vars_ = vars, rows_ = rows;
    rows_m_.resize(vars, rows);
    for (int i = 0; i < rows * vars; ++i) a_[i] = A[i];
    for (int i = 0; i < rows; ++i) {
      S* m = rows_m_.row(i);
      for (int j = 0; j < vars; ++j) m[j] = A[i * vars + j];
      lower_solve(l_, vars, MaxVars, m);
    }
    rows_m_.normalize();
    solver_.reset();
    return Status::kOptimal;
  }

  // x (vars) and, if not null, multipliers lambda (rows): H x + f + A'lambda = 0, lambda_i > 0 at
  // an upper bound and < 0 at a lower one. Bad bounds (NaN, lo > hi, lo = +inf, hi = -inf) or a
  // non-finite f give kInvalidData and change nothing. kOptimal only for a solution certified
  // against the bounds (active_set.hpp); a solution (or a multiplier) that overflows is
  // kNumericalFailure. x and lambda are written only on kOptimal.
  Status solve(const S* f, const S* lo, const S* hi, S* x, S* lambda = nullptr) {
    solver_.clear_iterations();
    if (vars_ == 0 || !f || !x || (rows_ > 0 && (!lo || !hi))) return Status::kInvalidData;
    S big = 0;
    for (int j = 0; j < vars_; ++j) {
      if (!std::isfinite(f[j])) return Status::kInvalidData;
      big = std::fmax(big, std::fabs(f[j]));
    }
    for (int i = 0; i < rows_; ++i) {
      if (std::isnan(lo[i]) || std::isnan(hi[i]) || lo[i] > hi[i] || lo[i] == inf() ||
          hi[i] == -inf())
        return Status::kInvalidData;
      if (std::isfinite(lo[i])) big = std::fmax(big, std::fabs(lo[i]));
      if (std::isfinite(hi[i])) big = std::fmax(big, std::fabs(hi[i]));
    }
    // The problem is homogeneous in (f, bounds): very large data is scaled by a power of two
    // (exact) so that L^-1 f and the multipliers cannot overflow.
    const int e = power_of_two_exponent(big);
    const S down = power_of_two<S>(-e);
    for (int j = 0; j < vars_; ++j) v_[j] = f[j] * down;
    lower_solve(l_, vars_, MaxVars, v_);  // v = L^-1 f
    for (int i = 0; i < rows_; ++i) {  // the bounds of the normalised rows (+-inf stays)
      lo_[i] = lo[i] * down * rows_m_.row_scale(i);
      hi_[i] = hi[i] * down * rows_m_.row_scale(i);
      // A bound that underflows is another problem (x = 0 for an equality far from 0): refuse.
      if (underflows(lo[i], lo_[i]) || underflows(hi[i], hi_[i])) {
        solver_.reset();
        return Status::kNumericalFailure;
      }
    }
    const Status s = solver_.solve(rows_m_, v_, lo_, hi_);
    if (s != Status::kOptimal) return s;
    const S* w = solver_.w();
    const S up = power_of_two<S>(e);
    for (int j = 0; j < vars_; ++j) work_x_[j] = w[j];
    lower_transpose_solve(l_, vars_, MaxVars, work_x_);  // x = L^-T w
    // The solver certified the rows in w; x = L^-T w adds the rounding of that solve, about
    // eps cond(L) |x|. A row that sees only small components of an x with huge ones (H nearly
    // singular, f large) is then off by far more than its bound allows: check the rows as given.
    if (!rows_hold(work_x_, lo_, hi_)) {
      solver_.reset();
      return Status::kNumericalFailure;
    }
    for (int j = 0; j < vars_; ++j)
      if (!std::isfinite(work_x_[j] * up)) {
        solver_.reset();
        return Status::kNumericalFailure;
      }
    if (lambda) {  // back to the rows as given: lambda_i |m_i| = lambda_i / row_scale_i
      solver_.multipliers(rows_, work_lambda_);
      for (int i = 0; i < rows_; ++i) {
        work_lambda_[i] = work_lambda_[i] * rows_m_.row_scale(i) * up;
        if (!std::isfinite(work_lambda_[i])) {  // past double's range (found by fuzzing)
          solver_.reset();
          return Status::kNumericalFailure;
        }
      }
      for (int i = 0; i < rows_; ++i) lambda[i] = work_lambda_[i];
    }
    for (int j = 0; j < vars_; ++j) x[j] = work_x_[j] * up;
    return s;
  }

 private:
  static constexpr S eps() { return std::numeric_limits<S>::epsilon(); }
  static constexpr S inf() { return std::numeric_limits<S>::infinity(); }
  // a_i . x (x scaled by down, like the bounds) within the bounds of the normalised rows
  // (lo_, hi_ hold them times row_scale_i): 1e-9 of the larger finite bound plus the rounding of
  // the product.
  bool rows_hold(const S* x, const S* lo, const S* hi) const {
    const S rounding = S(4) * S(vars_ + 2) * eps();
    for (int i = 0; i < rows_; ++i) {
      const S k = rows_m_.row_scale(i);
      S ax = 0, mag = 0;
      for (int j = 0; j < vars_; ++j) {
        const S t = a_[i * vars_ + j] * k * x[j];
        ax += t, mag += std::fabs(t);
      }
      const S tol = SolverTolerances<S>::feasibility * larger_finite_magnitude(lo[i], hi[i]) + rounding * mag;
      if (ax > hi[i] + tol || ax < lo[i] - tol || !std::isfinite(ax)) return false;
    }
    return true;
  }
  static bool underflows(S given, S scaled) {
    return given != 0 && std::fabs(scaled) < std::numeric_limits<S>::min();
  }

  int vars_ = 0, rows_ = 0;
  S l_[MaxVars * MaxVars];
  S work_l_[MaxVars * MaxVars];
  S a_[MaxRows * MaxVars > 0 ? MaxRows * MaxVars : 1];  // the rows as given (the final check)
  S v_[MaxVars];
  S work_x_[MaxVars];
  S lo_[MaxRows > 0 ? MaxRows : 1], hi_[MaxRows > 0 ? MaxRows : 1];
  S work_lambda_[MaxRows > 0 ? MaxRows : 1];  // the multipliers, written out only when all fit
  DenseRows<MaxVars, MaxRows, S> rows_m_;
  ActiveSetSolver<DenseRows<MaxVars, MaxRows, S>> solver_;
};

}  // namespace mpc3
