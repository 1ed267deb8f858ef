// The minimum common scaling factor of two convex polytopes and its gradients (DESIGN.md
// section 4; Tracy, Howell, Manchester, "Differentiable collision detection", ICRA 2023).
//
// Body i (chaser c, target t) is {x : A_i R_i'(x - r_i) <= b_i}; scaled by s about its own origin
// it is {x : A_i R_i'(x - r_i) <= s b_i}. The factor is the LP in x = [p; s]
//     min s   s.t.   A_i R_i'(p - r_i) <= s b_i,   i = c, t,
// s* > 1: separated, s* < 1: overlapping, s* = 1: touching. With the dual z >= 0 (one multiplier
// per face, for the unit-normal rows that Polytope stores), sum_j z_j b_j = 1 and
// R_c A_c' z_c + R_t A_t' z_t = 0, and by LP sensitivity (the Lagrangian's derivative at the
// optimum)
//     ds/dr_c   = -R_c A_c' z_c = -ds/dr_t,
//     ds/dphi_c = (A_c' z_c) x y_c,   y_c = R_c'(p* - r_c),   for R_c <- R_c Exp(phi)
// (phi in the body frame: the constraint value a'R'(p - r) changes by -a'(phi x y) = phi.(a x y)),
// and the same for the target. tests/cpp/test_scale_factor.cpp checks the signs by central
// differences.
//
// Solver: a primal active-set method in R^4 (the simplex method once it is at a vertex) from the
// feasible start p = r_c, s = max(0, max_j a_tj'R_t'(r_c - r_t) / b_tj): the chaser rows hold at
// p = r_c for every s >= 0, the target rows by the choice of s. Each step projects -c onto the
// null space of the working rows (modified Gram-Schmidt, updated as rows enter and leave: at most
// 4 rows; the projection is applied twice, since near-parallel faces give a tiny direction and a
// long step), moves to the first blocking row (Harris two-pass ratio test), or, when stationary,
// drops the most negative multiplier. After a zero-length step Bland's rule (lowest index) is
// used until progress resumes, so degenerate vertices cannot cycle. A stationary point with fewer
// than 4 working rows (an optimal face) is moved to a vertex of that face; the vertex is then
// computed afresh from its four rows alone, and checked (feasibility, multiplier signs,
// stationarity).
// Coordinates are shifted to r_c, so conditioning does not depend on where the pair is. Static
// sizes, no heap (stack: about (Fc + Ft) * 100 bytes plus 1 kB).
//
// Degenerate cases (which (sub)gradient is returned; all deterministic):
//  * Coincident origins (r_c = r_t): s* = 0, the minimum of s. The gradients and z are returned
//    as zero (0 is the minimum-norm subgradient of ds/dr; s stays 0 under any rotation, so
//    ds/dphi = 0 is exact). Flag kScaleCoincident.
//  * Non-unique dual (the centre line r_t - r_c passes through an edge or vertex of the Minkowski
//    difference; the optimal vertex has more than 4 active rows): z is the average of the
//    distinct optimal basic duals at the vertex (the vertices of the dual optimal set), so ds/dr
//    is the average of the adjacent facets' gradients. On an edge that is the midpoint of the
//    subdifferential, which equals the central difference in every direction (s is the max of
//    two linear functions there). "Active" is within ScaleFactorTolerances::active (1e-9 of the
//    relative offset), so relative positions within about that of an edge get the average.
//    Enumerated only for up to kMaxEnumeratedActive active rows;
//    beyond that the final basis's dual is returned (and at most 16 distinct duals are averaged).
//    A candidate basis whose dual (its multipliers within the sign tolerance of 0 set to 0) fails
//    the final basis's stationarity check is left out: two nearly antiparallel faces of a tiny
//    body, all of whose faces are active within the absolute tolerance, give such bases.
//    Flag kScaleDualSet.
//  * Non-unique contact point (parallel faces or edges: the touching scaled bodies share a
//    segment or polygon P*, which lies in the plane orthogonal to n = ds/dr_t): ds/dr is unique,
//    ds/dphi depends on p* linearly. p* is the centre of P*'s bounding box in a fixed in-plane
//    frame (u, v) built from n, found by four small LPs (max/min of u.p and v.p over P*). For a
//    centrally symmetric P* (a segment, or the rectangle of two box faces) that is its centre,
//    and ds/dphi is then the symmetric (central-difference) derivative; in general it lies in
//    the convex hull of the one-sided gradients. (If the box centre falls outside P*, the mean of
//    the four extreme points is used.) Triggered when the optimum is a face of the LP, or a
//    vertex with a multiplier below ScaleFactorTolerances::dual (relative): faces parallel to
//    about that count as parallel. Flag kScaleContactSet.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <utility>

#include "polytope.hpp"
#include "status.hpp"

namespace mpc3 {

template <typename S>
struct ScaleFactorTolerances;
template <>
struct ScaleFactorTolerances<double> {
  static constexpr double feasibility = 1e-10;  // a row holds if g.x <= h + feasibility (1 + |h|)
  static constexpr double active = 1e-9;        // a row is active at the optimum within this
  static constexpr double dual = 1e-9;          // multipliers below dual * max multiplier are 0
  static constexpr double pivot = 1e-10;        // a working row dependent on the others
  static constexpr double direction = 1e-12;    // a projected direction that is zero
};
template <>
struct ScaleFactorTolerances<float> {
  static constexpr float feasibility = 2e-5f;
  static constexpr float active = 1e-4f;
  static constexpr float dual = 1e-4f;
  static constexpr float pivot = 1e-4f;
  static constexpr float direction = 1e-6f;
};

enum ScaleFactorFlags : unsigned {
  kScaleCoincident = 1u,  // r_c = r_t: s* = 0, zero gradients
  kScaleDualSet = 2u,     // the dual was not unique: z averaged over the optimal basic duals
  kScaleContactSet = 4u,  // the contact point was not unique: p* is the contact set's centre
};

// Plain data (maps onto a C struct of fixed arrays). Faces beyond num_faces() have z = 0.
template <int Fc, int Ft = Fc, typename Scalar = double>
struct ScaleFactorResult {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Status status = Status::kInvalidData;
  Scalar s = std::numeric_limits<Scalar>::quiet_NaN();  // s*
  Vec3 witness = Vec3::Constant(std::numeric_limits<Scalar>::quiet_NaN());  // p*, world frame
  Eigen::Matrix<Scalar, Fc, 1> z_chaser = Eigen::Matrix<Scalar, Fc, 1>::Zero();
  Eigen::Matrix<Scalar, Ft, 1> z_target = Eigen::Matrix<Scalar, Ft, 1>::Zero();
  Vec3 ds_dr_chaser = Vec3::Zero(), ds_dr_target = Vec3::Zero();      // world frame
  Vec3 ds_dphi_chaser = Vec3::Zero(), ds_dphi_target = Vec3::Zero();  // body frames
  int iterations = 0;  // active-set changes, all LPs together
  unsigned flags = 0;  // ScaleFactorFlags
};

// The optimal basis of a scale-factor LP: the four rows (chaser faces 0..Fc-1, then target faces)
// whose intersection is the optimal vertex. Kept by the caller between calls of scale_factor for
// the same pair of bodies: the next LP starts by checking that basis, and as long as the same
// facet pair is in contact (the common case between control steps) that check is the whole
// solve. Any basis is safe to pass: it is used only if it is primal and dual feasible.
struct ScaleFactorBasis {
  int rows[4] = {-1, -1, -1, -1};
  bool valid() const { return rows[0] >= 0; }
};

namespace detail {

// min c'x s.t. g_j . x <= h_j (j < rows), x in R^4, from a feasible x and working set w.
template <int M, typename S>
class SmallLP {
 public:
  using Vec4 = Eigen::Matrix<S, 4, 1>;
  using Tol = ScaleFactorTolerances<S>;

  int rows = 0;
  Eigen::Matrix<S, M, 4, Eigen::RowMajor> g = Eigen::Matrix<S, M, 4, Eigen::RowMajor>::Zero();
  Eigen::Matrix<S, M, 1> h = Eigen::Matrix<S, M, 1>::Zero();  // g, h: rows beyond `rows` unread
  Vec4 x = Vec4::Zero();
  int w[4] = {0, 0, 0, 0};
  int k = 0;
  S lambda[4] = {0, 0, 0, 0};  // multipliers of w after kOptimal
  int iterations = 0;

  // After a change of g: the row norms follow on first use (a warm start that holds needs none),
  // and the kept factors of a basis are stale.
  void rows_changed() {
    norms_ready_ = false;
    lu_rows_[0] = -1;
  }
  // Feasibility tolerances of solve() and to_vertex(); call after filling h.
  void prepare() {
    for (int j = 0; j < rows; ++j) tol_[j] = Tol::feasibility * (1 + std::fabs(h(j)));
  }
  S tol(int j) const { return tol_[j]; }  // after prepare()

  void set_working(const int* rows_in, int n) {
    for (int j = 0; j < rows; ++j) in_w_[j] = false;
    k = n;
    factored_ = 0;
    for (int i = 0; i < n; ++i) w[i] = rows_in[i], in_w_[rows_in[i]] = true;
  }

  Status solve(const Vec4& c, int max_iterations) {
    bool bland = false;
    const S cn = c.norm();
    for (;;) {
      if (!factor()) return Status::kNumericalFailure;
      S qc[4];
      for (int i = 0; i < k; ++i) qc[i] = q_.row(i).dot(c.transpose());
      // d = -(I - Q'Q) c, projected twice: near a degenerate optimum (faces nearly parallel) d is
      // tiny and the step long, and one projection leaves g_w . d ~ eps |c|, which the long step
      // would turn into a violation of the working rows; the second makes it ~ eps |d|.
      Vec4 d = -c;
      for (int pass = 0; pass < 2; ++pass)
        for (int i = 0; i < k; ++i) d -= q_.row(i).dot(d.transpose()) * q_.row(i).transpose();
      const S dn = d.norm();
      if (dn > Tol::direction * cn) {
        S t = 0;
        const int r = ratio_test(d, dn, bland, t);
        if (r < 0) return Status::kNumericalFailure;  // no bound: impossible for valid bodies
        x += t * d;
        w[k++] = r;
        in_w_[r] = true;
        bland = t * dn <= tol_[r];
        if (++iterations >= max_iterations) return Status::kIterationLimit;
        continue;
      }
      solve_multipliers(qc);
      S most = 0;
      for (int i = 0; i < k; ++i) most = lambda[i] > most ? lambda[i] : most;
      int drop = -1;
      for (int i = 0; i < k; ++i) {
        if (!(lambda[i] < -Tol::dual * most)) continue;
        if (drop < 0 || (bland ? w[i] < w[drop] : lambda[i] < lambda[drop])) drop = i;
      }
      if (drop < 0) return Status::kOptimal;
      in_w_[w[drop]] = false;
      for (int i = drop; i + 1 < k; ++i) w[i] = w[i + 1];
      --k;
      factored_ = factored_ < drop ? factored_ : drop;  // rows before the dropped one keep Q, L
      if (++iterations >= max_iterations) return Status::kIterationLimit;
    }
  }

  // From a stationary point with k < 4 working rows (an optimal face of dimension 4 - k) to a
  // vertex of that face: move along null-space directions of the working rows (the projections of
  // e_1..e_4, the first that is not zero; c . d = 0 there, so the objective is unchanged) to the
  // first blocking row, either way the face is bounded. False if the face is unbounded or the
  // rows become dependent.
  bool to_vertex() {
    while (k < 4) {
      if (!factor()) return false;
      Vec4 d = Vec4::Zero();
      for (int e = 0; e < 4; ++e) {
        d = Vec4::Unit(e);
        for (int i = 0; i < k; ++i) d -= q_(i, e) * q_.row(i).transpose();
        if (d.norm() > S(0.1)) break;  // some e_i has |projection| >= 1/2 when k < 4
      }
      d.normalize();
      S t = 0;
      int r = ratio_test(d, 1, true, t);
      if (r < 0) d = -d, r = ratio_test(d, 1, true, t);
      if (r < 0) return false;
      x += t * d;
      w[k++] = r;
      in_w_[r] = true;
    }
    return factor();
  }

  // max_i |e_4 + sum lambda g_w|_i: how far the multipliers are from stationary for min s.
  S stationarity() const {
    Vec4 stat(0, 0, 0, 1);
    for (int i = 0; i < k; ++i) stat += lambda[i] * g.row(w[i]).transpose();
    return stat.cwiseAbs().maxCoeff();
  }

  // Multipliers of a full working set (k = 4) for c = e_4; false if the rows are dependent.
  bool basis_multipliers() {
    if (k != 4 || !factor()) return false;
    S qc[4];
    for (int i = 0; i < 4; ++i) qc[i] = q_(i, 3);
    solve_multipliers(qc);
    return true;
  }

  // The scale-factor LP's right-hand sides are linear in the bodies' relative position r, h = H r:
  // h_j = 0 for the rows before linear_from (the chaser's), h_j = g_j[0:3] . r for the others
  // (the target's). set_offset(r) fills h, and from_basis finds the vertex as a map of r.
  int linear_from = 0;
  void set_offset(const Eigen::Matrix<S, 3, 1>& r) {
    r_ = r;
    for (int j = 0; j < linear_from; ++j) h(j) = 0;
    for (int j = linear_from; j < rows; ++j) h(j) = offset_row(j).dot(r.transpose());
  }
  // Row j of H.
  Eigen::Matrix<S, 1, 3> offset_row(int j) const {
    return j < linear_from ? Eigen::Matrix<S, 1, 3>::Zero().eval() : g.row(j).template head<3>().eval();
  }

  // x and the multipliers from the basis rows_in (ascending) alone, for set_offset(r)'s h: the
  // vertex g_w x = h_w and g_w' lambda = -e_4, by Gaussian elimination with partial pivoting
  // (backward stable; exact on exact data, such as axis-aligned boxes). h_w = H_w r, so the vertex
  // is x = K r with K = g_w^-1 H_w, and K, the factors, the multipliers and their checks depend
  // on g alone: those of the last basis factored are kept (until rows_changed()), and a basis
  // seen before costs the 4 x 3 product. True if the multipliers are dual feasible and
  // stationary (within kStationary); whether the vertex is feasible is the caller's check. (The
  // working rows' flags, which only solve() and to_vertex() read, after set_working, are left.)
  static constexpr S kStationary = 100 * Tol::feasibility;  // of |c| = 1
  [[gnu::noinline]] bool from_basis(const int* rows_in) {
    bool kept = true;
    for (int i = 0; i < 4; ++i) kept = kept && lu_rows_[i] == rows_in[i];
    if (!kept)
      for (int i = 0; i < 4; ++i)
        if (rows_in[i] < 0 || rows_in[i] >= rows) return false;
    for (int i = 0; i < 4; ++i) w[i] = rows_in[i];
    k = 4;
    factored_ = 0;
    if (!kept && !factor_basis()) return false;
    for (int i = 0; i < 4; ++i) lambda[i] = lu_lambda_[i];
    x = vertex_map_ * r_;
    return lu_dual_;
  }
  S lambda_max = 0, lambda_min = 0;  // of lambda, after from_basis

  // After from_basis: whether every row holds at x (within 10 feasibility tolerances) and, if
  // so, the rows active there (within Tol::active), ascending.
  template <int A>
  [[gnu::noinline]] bool vertex_feasible(int (&act)[A], int& na) const {
    const Eigen::Matrix<S, M, 1> slack = h - g * x;  // all M rows in one product, the rest unread
    na = 0;
    for (int j = 0; j < rows; ++j) {
      const S size = 1 + std::fabs(h(j));
      if (!(slack(j) >= -10 * Tol::feasibility * size)) return false;
      if (slack(j) <= Tol::active * size) act[na++] = j;
    }
    return true;
  }

 private:
  using Mat4 = Eigen::Matrix<S, 4, 4, Eigen::RowMajor>;

  // from_basis's work for a basis not kept: the factors, the multipliers and their checks, and
  // the vertex's map K. Out of line: inlined at both of solve()'s from_basis calls it added
  // 2.7 KB to the Teensy image.
  [[gnu::noinline]] bool factor_basis() {
    for (int i = 0; i < 4; ++i) lu_.row(i) = g.row(w[i]);
    lu_rows_[0] = -1;
    if (!lu4()) return false;
    const Vec4 lam = lu_solve_transpose(Vec4(0, 0, 0, -1));
    lambda_max = 0, lambda_min = std::numeric_limits<S>::infinity();
    for (int i = 0; i < 4; ++i) {
      lambda[i] = lu_lambda_[i] = lam(i);
      lambda_max = lambda[i] > lambda_max ? lambda[i] : lambda_max;
      lambda_min = lambda[i] < lambda_min ? lambda[i] : lambda_min;
    }
    lu_dual_ = lambda_max > 0 && lambda_min >= -Tol::dual * lambda_max && stationarity() <= kStationary;
    Rhs3 hw;  // h_w = hw r
    for (int i = 0; i < 4; ++i) hw.row(i) = offset_row(w[i]);
    vertex_map_ = lu_solve(hw);
    for (int i = 0; i < 4; ++i) lu_rows_[i] = w[i];
    return true;
  }

  // The basis matrix g_w (in lu_) factored in place as P g_w = L U by Gaussian elimination with
  // partial pivoting (L unit lower, row i of the factors is row perm_[i] of g_w); false if it is
  // (nearly) singular. One factorisation serves the vertex's map and the multipliers.
  bool lu4() {
    const S scale = lu_.cwiseAbs().maxCoeff();
    for (int i = 0; i < 4; ++i) perm_[i] = i;
    for (int c = 0; c < 4; ++c) {
      int p = c;
      for (int r = c + 1; r < 4; ++r)
        if (std::fabs(lu_(r, c)) > std::fabs(lu_(p, c))) p = r;
      if (!(std::fabs(lu_(p, c)) > Tol::pivot * scale)) return false;
      if (p != c) lu_.row(p).swap(lu_.row(c)), std::swap(perm_[p], perm_[c]);
      for (int r = c + 1; r < 4; ++r) {
        const S f = lu_(r, c) / lu_(c, c);
        lu_(r, c) = f;
        for (int j = c + 1; j < 4; ++j) lu_(r, j) -= f * lu_(c, j);
      }
    }
    return true;
  }
  // g_w^-1 b for three right-hand sides: L y = P b, U x = y.
  using Rhs3 = Eigen::Matrix<S, 4, 3, Eigen::RowMajor>;
  Rhs3 lu_solve(const Rhs3& b) const {
    Rhs3 y;
    for (int i = 0; i < 4; ++i) {
      y.row(i) = b.row(perm_[i]);
      for (int j = 0; j < i; ++j) y.row(i) -= lu_(i, j) * y.row(j);
    }
    for (int i = 3; i >= 0; --i) {
      for (int j = i + 1; j < 4; ++j) y.row(i) -= lu_(i, j) * y.row(j);
      y.row(i) /= lu_(i, i);
    }
    return y;
  }
  // g_w'^-1 c: g_w' = U' L' P, so U' t = c, L' r = t and y = P' r.
  Vec4 lu_solve_transpose(const Vec4& c) const {
    Vec4 t, y;
    for (int i = 0; i < 4; ++i) {
      t(i) = c(i);
      for (int j = 0; j < i; ++j) t(i) -= lu_(j, i) * t(j);
      t(i) /= lu_(i, i);
    }
    for (int i = 3; i >= 0; --i)
      for (int j = i + 1; j < 4; ++j) t(i) -= lu_(j, i) * t(j);
    for (int i = 0; i < 4; ++i) y(perm_[i]) = t(i);
    return y;
  }

  // Modified Gram-Schmidt with one reorthogonalisation: w-rows = L Q, Q orthonormal rows. Only
  // the rows from factored_ on are (re)computed: an added row is appended, a dropped one
  // invalidates the rows after it.
  bool factor() {
    if (!norms_ready_) {
      for (int j = 0; j < rows; ++j) norm_[j] = g.row(j).norm();
      norms_ready_ = true;
    }
    for (int i = factored_; i < k; ++i) {
      Vec4 v = g.row(w[i]).transpose();
      for (int j = 0; j < i; ++j) l_(i, j) = 0;
      for (int pass = 0; pass < 2; ++pass)
        for (int j = 0; j < i; ++j) {
          const S cj = q_.row(j).dot(v.transpose());
          v -= cj * q_.row(j).transpose();
          l_(i, j) += cj;
        }
      const S nv = v.norm();
      if (!(nv > Tol::pivot * norm_[w[i]])) return false;
      l_(i, i) = nv;
      q_.row(i) = (v / nv).transpose();
      factored_ = i + 1;
    }
    return true;
  }

  // Stationarity c + sum_i lambda_i g_w(i) = 0 on the working rows: L' lambda = -Q c.
  void solve_multipliers(const S* qc) {
    for (int i = k - 1; i >= 0; --i) {
      S z = -qc[i];
      for (int j = i + 1; j < k; ++j) z -= l_(j, i) * lambda[j];
      lambda[i] = z / l_(i, i);
    }
  }

  // Harris: the largest step any row allows with its tolerance, then among the rows that block
  // within it the best-conditioned one (Bland: the lowest index). The step is the exact ratio of
  // the chosen row (slack clamped at 0: a row violated within tolerance gives a zero step).
  int ratio_test(const Vec4& d, S dn, bool bland, S& t) const {
    S theta = std::numeric_limits<S>::infinity();
    S gd[M], sl[M];
    for (int j = 0; j < rows; ++j) {
      gd[j] = 0;
      if (in_w_[j]) continue;
      const S v = g.row(j).dot(d.transpose());
      if (!(v > Tol::direction * dn * norm_[j])) continue;
      gd[j] = v;
      const S s = h(j) - g.row(j).dot(x.transpose());
      sl[j] = s > 0 ? s : S(0);
      const S tj = (sl[j] + tol_[j]) / v;
      theta = tj < theta ? tj : theta;
    }
    if (!(theta < std::numeric_limits<S>::infinity())) return -1;
    int r = -1;
    for (int j = 0; j < rows; ++j) {
      if (!(gd[j] > 0) || sl[j] / gd[j] > theta) continue;
      if (r < 0 || (!bland && gd[j] / norm_[j] > gd[r] / norm_[r])) r = j;
    }
    if (r < 0) return -1;  // not reached (the row that set theta qualifies), but never index -1
    t = sl[r] / gd[r];
    return r;
  }

  Eigen::Matrix<S, 4, 4, Eigen::RowMajor> q_ = Eigen::Matrix<S, 4, 4, Eigen::RowMajor>::Zero();
  Eigen::Matrix<S, 4, 4> l_ = Eigen::Matrix<S, 4, 4>::Zero();
  S norm_[M];  // of each row (factor(), ratio_test())
  bool norms_ready_ = false;
  S tol_[M];
  bool in_w_[M];
  int factored_ = 0;  // leading working rows whose Q, L rows are current
  Mat4 lu_;  // from_basis's factors (lu4) of the rows lu_rows_ (-1: none)
  int perm_[4] = {0, 1, 2, 3};
  int lu_rows_[4] = {-1, -1, -1, -1};
  S lu_lambda_[4] = {0, 0, 0, 0};  // that basis's multipliers for min s,
  bool lu_dual_ = false;           // and whether they are dual feasible and stationary
  Eigen::Matrix<S, 4, 3> vertex_map_ = Eigen::Matrix<S, 4, 3>::Zero();  // K: the vertex is K r
  Eigen::Matrix<S, 3, 1> r_ = Eigen::Matrix<S, 3, 1>::Zero();  // set_offset's
};

}  // namespace detail

constexpr int kMaxEnumeratedActive = 8;  // C(8, 4) = 70 bases at most, each a 4 x 4 solve

namespace detail {

// The scale-factor LP of one pair of bodies whose attitudes are fixed, at any positions: the
// controller's nodes over a step, or a path past an obstacle. The LP's matrix (the faces' normals
// in the world frame) depends on the attitudes alone, so it is built once, and the factors of the
// last basis factored are kept with it: a warm start whose basis is still optimal then costs the
// vertex's 4 x 4 solve and the rows' feasibility. The result is a function of the optimal basis,
// so it is the same, to the bit, as a fresh pair's (test_scale_factor's test_pair_reuse). The
// bodies and rotations must outlive the pair; the caller has checked them and max_iterations
// (the controller checks its KeepOutScene once per step; checking each rotation again cost a
// tenth of each LP).
template <int Fc, int Ft, typename Scalar>
class ScaleFactorPair {
 public:
  using S = Scalar;
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  using Mat3 = Eigen::Matrix<S, 3, 3>;
  using Result = ScaleFactorResult<Fc, Ft, S>;

  ScaleFactorPair(const Polytope<Fc, S>& chaser, const Mat3& rotation_c, const Polytope<Ft, S>& target,
                  const Mat3& rotation_t)
      : chaser_(chaser), target_(target), Rc_(rotation_c), Rt_(rotation_t) {
    const int nc = chaser.num_faces(), nt = target.num_faces();
    // Row j: the face's normal in the world frame, A_j R', and -b_j; the target's rows follow
    // the chaser's faces, overwriting the zero rows beyond them.
    lp_.g.template topLeftCorner<Fc, 3>() = chaser.normals() * rotation_c.transpose();
    lp_.g.template block<Ft, 3>(nc, 0) = target.normals() * rotation_t.transpose();
    for (int j = 0; j < nc; ++j) lp_.g(j, 3) = -chaser.offsets()(j);
    for (int j = 0; j < nt; ++j) lp_.g(nc + j, 3) = -target.offsets()(j);
    lp_.linear_from = nc;  // h_j = 0 for the chaser's rows, the target's rows times r for its own
    lp_.rows_changed();
  }

  // s* and its gradients with the chaser at position_c and the target at position_t (any values:
  // a non-finite offset between them is kInvalidData); see scale_factor below.
  Result solve(const Vec3& position_c, const Vec3& position_t, int max_iterations,
               bool contact_point, ScaleFactorBasis* basis);

 private:
  static constexpr int M = Fc + Ft + 1;  // both bodies' faces and the s <= s* row of the extent LPs
  const Polytope<Fc, S>& chaser_;
  const Polytope<Ft, S>& target_;
  const Mat3 &Rc_, &Rt_;
  SmallLP<M, S> lp_;
};

template <int Fc, int Ft, typename Scalar>
ScaleFactorResult<Fc, Ft, Scalar> ScaleFactorPair<Fc, Ft, Scalar>::solve(
    const Vec3& position_c, const Vec3& position_t, int max_iterations, bool contact_point,
    ScaleFactorBasis* basis) {
  using Vec4 = Eigen::Matrix<S, 4, 1>;
  using Tol = ScaleFactorTolerances<S>;
  Result res;
  const Vec3 rel = position_t - position_c;  // the origin is moved to r_c
  if (!rel.allFinite()) return res;
  const int nc = chaser_.num_faces(), nt = target_.num_faces();
  const auto& Ac = chaser_.normals();
  const auto& At = target_.normals();
  const auto& bt = target_.offsets();
  const ScaleFactorBasis warm = basis ? *basis : ScaleFactorBasis();  // basis is reset below
  SmallLP<M, S>& lp = lp_;
  lp.rows = nc + nt;
  lp.iterations = 0;
  lp.set_offset(rel);

  // r_c = r_t: the target's gauge vanishes only at its origin, so some h_j < 0 unless it is there.
  bool coincident = true;
  for (int j = 0; j < nt; ++j) coincident = coincident && !(lp.h(nc + j) < 0);
  if (basis) *basis = ScaleFactorBasis();  // until this call succeeds
  if (coincident) {
    res.status = Status::kOptimal;
    res.s = 0;
    res.witness = position_c;
    res.flags = kScaleCoincident;
    return res;
  }

  // The residual check of the vertex from_basis found: the multipliers' signs and stationarity
  // (from_basis), s* > 0, primal feasibility; with it, the rows active at the vertex.
  int act[M], na = 0;
  const auto vertex_checks = [&]() {
    const S sstar = lp.x(3);
    return std::isfinite(sstar) && sstar > 0 && lp.vertex_feasible(act, na);
  };

  const Vec4 e4(0, 0, 0, 1);
  int optimal[4];
  if (warm.valid() && lp.from_basis(warm.rows) && vertex_checks()) {
    for (int i = 0; i < 4; ++i) optimal[i] = warm.rows[i];
  } else {
    // Feasible start p = r_c (0 here): the target's rows need s >= -h_j / b_j.
    S s0 = 0;
    int j0 = -1;
    for (int j = 0; j < nt; ++j) {
      if (!(lp.h(nc + j) < 0)) continue;
      const S v = -lp.h(nc + j) / bt(j);
      if (j0 < 0 || v > s0) s0 = v, j0 = nc + j;
    }
    lp.prepare();
    lp.x << 0, 0, 0, s0;
    lp.set_working(&j0, 1);
    const Status st = lp.solve(e4, max_iterations);
    res.iterations = lp.iterations;
    if (st != Status::kOptimal) {
      res.status = st;
      return res;
    }
    // A stationary point with fewer than 4 working rows: the optimum is a face (parallel faces,
    // the contact point is not unique). Move to a vertex of it (c . d = 0 along the face), where
    // the active rows determine the optimal duals.
    if (lp.k < 4 && !lp.to_vertex()) {
      res.status = Status::kNumericalFailure;
      return res;
    }
    // The vertex and multipliers from the optimal basis alone, as a warm start computes them:
    // the same basis gives the same answer to the bit either way (the rows added on a face get
    // multipliers of rounding size, which the contact-set test below sees as zero).
    for (int i = 0; i < 4; ++i) optimal[i] = lp.w[i];
    for (int i = 1; i < 4; ++i)
      for (int j = i; j > 0 && optimal[j] < optimal[j - 1]; --j) {
        const int t = optimal[j];
        optimal[j] = optimal[j - 1], optimal[j - 1] = t;
      }
    if (!(lp.from_basis(optimal) && vertex_checks())) {
      res.status = Status::kNumericalFailure;
      return res;
    }
  }
  const Vec4 xs = lp.x;
  const S sstar = xs(3);
  // z on its support, the rows where it may be nonzero (0 elsewhere): z[support[i]] = zs[i]
  S zs[kMaxEnumeratedActive];  // (8 >= 4)
  for (int i = 0; i < 4; ++i) zs[i] = lp.lambda[i];  // lp.w is optimal
  const int* support = optimal;
  int support_size = 4;

  // Non-unique dual: average the distinct optimal basic duals at this vertex.
  if (na > 4 && na <= kMaxEnumeratedActive) {
    constexpr int kMaxDuals = 16;  // distinct dual vertices kept (an MD vertex has few facets)
    S duals[kMaxDuals][kMaxEnumeratedActive];
    int nd = 0;
    int sub[4];
    for (int a = 0; a < na; ++a)
      for (int b = a + 1; b < na; ++b)
        for (int c = b + 1; c < na; ++c)
          for (int e = c + 1; e < na; ++e) {
            sub[0] = act[a], sub[1] = act[b], sub[2] = act[c], sub[3] = act[e];
            lp.set_working(sub, 4);
            if (!lp.basis_multipliers()) continue;
            S mx = 0;
            bool feasible = true;
            for (int i = 0; i < 4; ++i) mx = lp.lambda[i] > mx ? lp.lambda[i] : mx;
            for (int i = 0; i < 4; ++i) feasible = feasible && lp.lambda[i] >= -Tol::dual * mx;
            if (!feasible || !(mx > 0)) continue;
            // The dual as it would be averaged (negative multipliers within the tolerance set
            // to 0) must be stationary, as the final basis's is: a basis of two nearly
            // antiparallel faces is nonsingular but so ill-conditioned that its multipliers (up
            // to 1e11 on a body 1e-11 across, all of whose faces are active within the absolute
            // tolerance) are no dual at all, and the relative sign tolerance then admits
            // multipliers of -20.
            for (int i = 0; i < 4; ++i) lp.lambda[i] = lp.lambda[i] > 0 ? lp.lambda[i] : S(0);
            if (!(lp.stationarity() <= lp.kStationary)) continue;
            S cand[kMaxEnumeratedActive];
            for (int i = 0; i < na; ++i) cand[i] = 0;
            const int pos[4] = {a, b, c, e};
            for (int i = 0; i < 4; ++i) cand[pos[i]] = lp.lambda[i];
            bool seen = false;
            for (int q = 0; q < nd && !seen; ++q) {
              S diff = 0;
              for (int i = 0; i < na; ++i) diff = std::fmax(diff, std::fabs(duals[q][i] - cand[i]));
              seen = diff <= 1e3 * Tol::dual * mx;
            }
            if (!seen && nd < kMaxDuals) {
              for (int i = 0; i < na; ++i) duals[nd][i] = cand[i];
              ++nd;
            }
          }
    if (nd > 0) {
      for (int i = 0; i < na; ++i) zs[i] = 0;
      for (int q = 0; q < nd; ++q)
        for (int i = 0; i < na; ++i) zs[i] += duals[q][i] / S(nd);
      support = act, support_size = na;
      if (nd > 1) res.flags |= kScaleDualSet;
    }
  }

  // Gradient of s in the positions (the separating normal), from both bodies' multipliers.
  Vec3 azc = Vec3::Zero(), azt = Vec3::Zero();
  for (int i = 0; i < support_size; ++i) {
    const int j = support[i];
    if (j < nc) azc += zs[i] * Ac.row(j).transpose();
    else azt += zs[i] * At.row(j - nc).transpose();
  }
  const Vec3 grad = (Rt_ * azt - Rc_ * azc) / S(2);  // ds/dr_c = -R_c A_c' z_c = R_t A_t' z_t

  // Non-unique contact point: centre of P* = {p : [p; s*] feasible} in the plane orthogonal to n.
  Vec3 p = xs.template head<3>();
  if (contact_point && (na > 4 || lp.lambda_min <= Tol::dual * lp.lambda_max) && grad.norm() > 0) {
    const Vec3 n = grad.normalized();
    int axis = 0;  // the coordinate axis least aligned with n
    for (int i = 1; i < 3; ++i)
      if (std::fabs(n(i)) < std::fabs(n(axis))) axis = i;
    const Vec3 u = n.cross(Vec3::Unit(axis)).normalized();
    const Vec3 v = n.cross(u);
    lp.rows = nc + nt + 1;
    lp.g.row(nc + nt) << 0, 0, 0, 1;
    lp.h(nc + nt) = sstar;
    lp.rows_changed();
    lp.prepare();
    const int srow = nc + nt;
    const Vec3 dirs[4] = {-u, u, -v, v};
    Vec3 ext[4];
    bool ok = true;
    for (int q = 0; q < 4 && ok; ++q) {
      lp.x = xs;
      lp.set_working(&srow, 1);
      lp.iterations = 0;
      Vec4 c;
      c << dirs[q], 0;
      ok = lp.solve(c, max_iterations) == Status::kOptimal;
      res.iterations += lp.iterations;
      ext[q] = lp.x.template head<3>();
    }
    if (ok) {
      const S umax = u.dot(ext[0]), umin = u.dot(ext[1]), vmax = v.dot(ext[2]),
              vmin = v.dot(ext[3]);
      const S scale = 1 + rel.norm();
      if (umax - umin > Tol::active * scale || vmax - vmin > Tol::active * scale) {
        Vec3 centre = p + u * ((umax + umin) / 2 - u.dot(p)) + v * ((vmax + vmin) / 2 - v.dot(p));
        Vec4 xc;
        xc << centre, sstar;
        bool inside = true;
        for (int j = 0; j < nc + nt && inside; ++j)
          inside = lp.g.row(j).dot(xc.transpose()) - lp.h(j) <= 10 * lp.tol(j);
        if (!inside) centre = (ext[0] + ext[1] + ext[2] + ext[3]) / S(4);
        p = centre;
        res.flags |= kScaleContactSet;
      }
    }
  }

  if (basis)
    for (int i = 0; i < 4; ++i) basis->rows[i] = optimal[i];
  res.status = Status::kOptimal;
  res.s = sstar;
  res.witness = position_c + p;
  for (int i = 0; i < support_size; ++i) {
    const int j = support[i];
    if (j < nc) res.z_chaser(j) = zs[i];
    else res.z_target(j - nc) = zs[i];
  }
  res.ds_dr_chaser = grad;
  res.ds_dr_target = -grad;
  const Vec3 yc = Rc_.transpose() * p;
  const Vec3 yt = Rt_.transpose() * (p - rel);
  res.ds_dphi_chaser = azc.cross(yc);
  res.ds_dphi_target = azt.cross(yt);
  return res;
}

// scale_factor for bodies, rotations and max_iterations the caller has checked: one LP of a fresh
// pair.
template <int Fc, int Ft, typename Scalar>
ScaleFactorResult<Fc, Ft, Scalar> scale_factor_of_valid(const Polytope<Fc, Scalar>& chaser,
                                                        const Pose<Scalar>& pose_c,
                                                        const Polytope<Ft, Scalar>& target,
                                                        const Pose<Scalar>& pose_t,
                                                        int max_iterations, bool contact_point,
                                                        ScaleFactorBasis* basis) {
  ScaleFactorPair<Fc, Ft, Scalar> pair(chaser, pose_c.rotation, target, pose_t.rotation);
  return pair.solve(pose_c.position, pose_t.position, max_iterations, contact_point, basis);
}

}  // namespace detail

// s* and its gradients for a chaser and a target. With basis (in and out), the LP starts from
// that basis if it is still optimal, and the optimal basis is written back (invalid after a
// failure); the result is a function of the optimal basis, so it is the same, to the bit, with
// or without a warm start. max_iterations bounds each LP (the main one
// and, in the contact-set case, each of the four extent LPs). With contact_point = false the
// contact-set centre is not searched (no extent LPs): s, z and ds/dr are the same, the witness
// and ds/dphi are those of the LP's vertex (what the controller's keep-out rows need: they use
// s and ds/dr only, and two boxes with parallel faces are the common case). Status: kOptimal; kInvalidData for
// an invalid polytope (see Polytope::valid()), an invalid pose (non-finite, not a rotation, a
// rejected quaternion) or max_iterations <= 0; kIterationLimit; kNumericalFailure if the
// working rows become dependent or the final residual check fails. Only kOptimal fills s* and
// the gradients (otherwise s and witness are NaN).
template <int Fc, int Ft, typename Scalar>
ScaleFactorResult<Fc, Ft, Scalar> scale_factor(const Polytope<Fc, Scalar>& chaser,
                                               const Pose<Scalar>& pose_c,
                                               const Polytope<Ft, Scalar>& target,
                                               const Pose<Scalar>& pose_t,
                                               int max_iterations = 100,
                                               bool contact_point = true,
                                               ScaleFactorBasis* basis = nullptr) {
  if (!chaser.valid() || !target.valid() || !pose_c.valid() || !pose_t.valid() ||
      max_iterations <= 0)
    return ScaleFactorResult<Fc, Ft, Scalar>();
  return detail::scale_factor_of_valid(chaser, pose_c, target, pose_t, max_iterations,
                                       contact_point, basis);
}

}  // namespace mpc3
