// libFuzzer target: the minimum common scaling factor (scale_factor.hpp, a primal active-set LP in
// R^4). From the bytes: two polytopes of 4 to 6 faces (boxes, or random half-spaces; now and then
// invalid: b <= 0, unbounded, a zero or non-finite normal) and two poses of any position and
// attitude (now and then a non-unit quaternion). Properties:
//  * invalid bodies or poses give kInvalidData; valid ones kOptimal, kIterationLimit or
//    kNumericalFailure, never anything else;
//  * kOptimal: s agrees with a brute-force LP in long double (every vertex of the 4-dimensional
//    feasible set, i.e. every nonsingular 4-subset of the rows) to 1e-7 relative; the witness
//    lies in both bodies scaled by s; z >= 0 with sum z_j b_j = 1; ds/dr_c = -ds/dr_t;
//  * at most max_iterations changes per LP.
#include <mpc3/scale_factor.hpp>

#include "fuzz_support.hpp"

namespace {

constexpr int kF = 6;
using Poly = mpc3::Polytope<kF, double>;
using Vec3 = Eigen::Vector3d;

Poly body(fuzz::Input& in, bool& valid) {
  const int kind = in.range(0, 3);
  if (kind == 0) {
    const Vec3 h(in.chance(8) ? in.real(-6, 6, true) : 0.05 + in.unit(), 0.05 + in.unit(),
                 in.chance(8) ? -1.0 : 0.05 + in.unit());
    const Poly p = Poly::box(h);
    valid = h.allFinite() && (h.array() > 0).all();
    return p;
  }
  // a tetrahedron's normals (they positively span R^3), perturbed, plus random faces
  const int n = in.range(4, kF);
  double a[3 * kF], b[kF];
  const double tet[12] = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < 3; ++i) a[3 * j + i] = (j < 4 ? tet[3 * j + i] : 0.0) + in.moderate(j < 4 ? 0.3 : 1.0);
    b[j] = in.chance(8) ? in.real(-12, 6, true) : 0.05 + in.unit();
  }
  if (in.chance(6)) a[3 * in.range(0, n - 1)] = std::nan("");
  if (in.chance(6)) b[in.range(0, n - 1)] = -in.unit();
  const Poly p = Poly::from_halfspaces(a, b, n);
  valid = p.valid();
  return p;
}

mpc3::Pose<double> pose(fuzz::Input& in) {
  const Vec3 r(in.moderate(2), in.moderate(2), in.chance(16) ? in.real(-12, 300) : in.moderate(2));
  double q[4];
  double n = 0;
  for (double& c : q) c = 2 * in.unit() - 1, n += c * c;
  n = std::sqrt(n);
  if (!(n > 1e-3)) q[0] = 1, n = 1;
  const double stretch = in.chance(8) ? 1 + in.moderate(1) : 1.0;  // a non-unit quaternion
  return mpc3::Pose<double>::from_quaternion(r, stretch * q[0] / n, q[1] / n, q[2] / n, q[3] / n);
}

// min s over the rows of the LP, by enumeration of the vertices (long double).
long double brute_force_s(const Poly& c, const mpc3::Pose<double>& pc, const Poly& t,
                          const mpc3::Pose<double>& pt) {
  using L = long double;
  L g[2 * kF][4], h[2 * kF];
  int m = 0;
  const Vec3 rel = pt.position - pc.position;
  for (int j = 0; j < c.num_faces(); ++j, ++m) {
    const Vec3 nrm = pc.rotation * c.normals().row(j).transpose();
    for (int i = 0; i < 3; ++i) g[m][i] = nrm(i);
    g[m][3] = -c.offsets()(j), h[m] = 0;
  }
  for (int j = 0; j < t.num_faces(); ++j, ++m) {
    const Vec3 nrm = pt.rotation * t.normals().row(j).transpose();
    for (int i = 0; i < 3; ++i) g[m][i] = nrm(i);
    g[m][3] = -t.offsets()(j), h[m] = nrm.dot(rel);
  }
  L best = std::numeric_limits<L>::infinity();
  int idx[4];
  for (idx[0] = 0; idx[0] < m; ++idx[0])
    for (idx[1] = idx[0] + 1; idx[1] < m; ++idx[1])
      for (idx[2] = idx[1] + 1; idx[2] < m; ++idx[2])
        for (idx[3] = idx[2] + 1; idx[3] < m; ++idx[3]) {
          L M[4][5];
          for (int r = 0; r < 4; ++r) {
            for (int k = 0; k < 4; ++k) M[r][k] = g[idx[r]][k];
            M[r][4] = h[idx[r]];
          }
          bool singular = false;
          for (int col = 0; col < 4 && !singular; ++col) {  // Gauss-Jordan, partial pivoting
            int piv = col;
            for (int r = col + 1; r < 4; ++r)
              if (std::fabs(M[r][col]) > std::fabs(M[piv][col])) piv = r;
            if (!(std::fabs(M[piv][col]) > 1e-12L)) singular = true;
            if (singular) break;
            for (int k = 0; k < 5; ++k) std::swap(M[col][k], M[piv][k]);
            for (int r = 0; r < 4; ++r) {
              if (r == col) continue;
              const L f = M[r][col] / M[col][col];
              for (int k = col; k < 5; ++k) M[r][k] -= f * M[col][k];
            }
          }
          if (singular) continue;
          L x[4];
          for (int k = 0; k < 4; ++k) x[k] = M[k][4] / M[k][k];
          // Feasible to the rounding of the vertex: x is off by up to cond eps |x|_inf (long
          // double: 1e-12 leaves room for a condition of 1e7), which moves row r by
          // sum_k |g_rk| of that. An absolute tolerance (it was 1e-9) accepted vertices that are
          // not feasible when a row's terms are small (a target face with b = 1.3e-3 at an
          // offset of 1.6e-7 broken by 6.6e-10 gave s = 5.5e-7 for the true 1.05e-6); one
          // relative to the row's own terms, sum_k |g_rk x_k|, rejected the true vertex when
          // that row's terms were small and x's rounding came from the others (a chaser face
          // with b = 2e-10 off by 1.2e-19 in a vertex of size 13.6: s 2.3e-5 too large).
          L xmax = 0;
          for (int k = 0; k < 4; ++k) xmax = std::fmax(xmax, std::fabs(x[k]));
          bool feasible = true;
          for (int r = 0; r < m && feasible; ++r) {
            L v = -h[r], size = 0;
            for (int k = 0; k < 4; ++k) v += g[r][k] * x[k], size += std::fabs(g[r][k]);
            feasible = v <= 1e-12L * (std::fabs(h[r]) + size * xmax);
          }
          if (feasible && x[3] < best) best = x[3];
        }
  return best;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  bool vc = false, vt = false;
  const Poly chaser = body(in, vc), target = body(in, vt);
  const mpc3::Pose<double> pc = pose(in), pt = pose(in);
  const int cap = in.chance(24) ? in.range(0, 8) : 100;
  const auto r = mpc3::scale_factor(chaser, pc, target, pt, cap);
  const bool valid = vc && vt && pc.valid() && pt.valid() && cap > 0 &&
                     (pt.position - pc.position).allFinite();
  FUZZ_CHECK(valid == (r.status != mpc3::Status::kInvalidData), "valid %d, status %d", int(valid), int(r.status));
  if (!valid) return 0;
  FUZZ_CHECK(r.status == mpc3::Status::kOptimal || r.status == mpc3::Status::kIterationLimit ||
                 r.status == mpc3::Status::kNumericalFailure,
             "status %d", int(r.status));
  if (r.status != mpc3::Status::kOptimal) {
    FUZZ_CHECK(std::isnan(r.s), "s set on a failure");
    return 0;
  }
  FUZZ_CHECK(r.s >= 0 && std::isfinite(r.s), "s = %g", r.s);
  // Slivers (a body 1e-8 thick and 1e6 long, which the 1e-9 boundedness test lets through) make
  // the LP ill-posed: HiGHS, a brute force in long double and mpc3 then give three values 0.5 %
  // apart. The numbers are checked for bodies whose circumradius is within 1e4 of the distance
  // of their nearest face (a ball about the origin inside them).
  const double aspect = std::fmax(chaser.circumradius() / chaser.offsets().head(chaser.num_faces()).minCoeff(),
                                  target.circumradius() / target.offsets().head(target.num_faces()).minCoeff());
  if (!(aspect <= 1e4)) return 0;
  const long double s = brute_force_s(chaser, pc, target, pt);
  const double scale = 1 + (pt.position - pc.position).norm();
  FUZZ_CHECK(std::fabs(r.s - s) <= 1e-7L * (1 + s) * scale, "s = %.17g, brute force %.17Lg", r.s, s);
  FUZZ_CHECK((r.ds_dr_chaser + r.ds_dr_target).norm() <= 1e-12 * (1 + r.ds_dr_chaser.norm()), "ds/dr_c != -ds/dr_t");
  if (!(r.flags & mpc3::kScaleCoincident)) {
    // z >= 0 to the LP's dual tolerance (ScaleFactorTolerances::dual, 1e-9 of the largest z):
    // multipliers of -4e-10 are returned as they are (not clamped)
    const double zmax = std::fmax(r.z_chaser.maxCoeff(), r.z_target.maxCoeff());
    const double ztol = 2 * mpc3::ScaleFactorTolerances<double>::dual * zmax;
    double sum = 0;
    for (int j = 0; j < chaser.num_faces(); ++j) {
      FUZZ_CHECK(r.z_chaser(j) >= -ztol, "z_c < 0");
      sum += r.z_chaser(j) * chaser.offsets()(j);
    }
    for (int j = 0; j < target.num_faces(); ++j) {
      FUZZ_CHECK(r.z_target(j) >= -ztol, "z_t < 0");
      sum += r.z_target(j) * target.offsets()(j);
    }
    FUZZ_CHECK(std::fabs(sum - 1) <= 1e-6, "sum z b = %.17g", sum);
  }
  // the witness lies in both bodies scaled by s (about their own origins); it is returned in
  // the world frame, r_c + p, so it carries the rounding of the bodies' absolute positions
  const double where = 8 * std::numeric_limits<double>::epsilon() * (pc.position.norm() + pt.position.norm());
  for (int body_i = 0; body_i < 2; ++body_i) {
    const Poly& p = body_i == 0 ? chaser : target;
    const mpc3::Pose<double>& q = body_i == 0 ? pc : pt;
    const Vec3 y = q.rotation.transpose() * (r.witness - q.position);
    for (int j = 0; j < p.num_faces(); ++j)
      FUZZ_CHECK(p.normals().row(j).dot(y) <= r.s * p.offsets()(j) + 1e-7 * scale + where, "witness outside body %d", body_i);
  }
  FUZZ_CHECK(r.iterations <= 5 * cap, "%d iterations, cap %d per LP", r.iterations, cap);
  return 0;
}
