// The minimum scaling factor (scale_factor.hpp) and polytopes (polytope.hpp): closed forms for
// boxes, invariances, invalid input, central-difference checks of ds/dr and ds/dphi, the
// degenerate cases and their documented (sub)gradients, and the time of one solve.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "mpc3/scale_factor.hpp"
#include "random.hpp"

namespace {

constexpr int F = 20;
using Body = mpc3::Polytope<F>;
using Pose = mpc3::Pose<double>;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Result = mpc3::ScaleFactorResult<F, F, double>;

Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0, -w(2), w(1), w(2), 0, -w(0), -w(1), w(0), 0;
  return m;
}
Mat3 expmap(const Vec3& phi) {  // Rodrigues
  const double t = phi.norm();
  if (t < 1e-300) return Mat3::Identity();
  const Mat3 k = skew(phi / t);
  return Mat3::Identity() + std::sin(t) * k + (1 - std::cos(t)) * k * k;
}
Vec3 unit(check::Random& rng) {
  Vec3 v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}
Pose random_pose(check::Random& rng, const Vec3& r) {
  const double w = rng.normal(), x = rng.normal(), y = rng.normal(), z = rng.normal();
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  return Pose::from_quaternion(r, w / n, x / n, y / n, z / n);
}
// Random hull of nf faces from random unit normals, offsets in [0.4, 1.2], resampled until bounded.
Body random_hull(check::Random& rng, int nf) {
  for (;;) {
    double a[3 * F], b[F];
    for (int j = 0; j < nf; ++j) {
      const Vec3 n = unit(rng);
      for (int k = 0; k < 3; ++k) a[3 * j + k] = n(k);
      b[j] = rng.uniform(0.4, 1.2);
    }
    Body p = Body::from_halfspaces(a, b, nf);
    if (p.valid()) return p;
  }
}
Body random_body(check::Random& rng) {
  switch (rng.integer(0, 2)) {
    case 0: {
      const double h = rng.uniform(0.2, 1.0);
      return Body::box(Vec3(h, h, h));
    }
    case 1: return Body::box(Vec3(rng.uniform(0.1, 1), rng.uniform(0.1, 1), rng.uniform(0.1, 1)));
    default: return random_hull(rng, rng.integer(8, 20));
  }
}
Result solve(const Body& c, const Pose& pc, const Body& t, const Pose& pt) {
  return mpc3::scale_factor(c, pc, t, pt);
}
// Indices of faces with a nonzero multiplier: the facet of s that is active.
unsigned long long support(const Result& r) {
  unsigned long long m = 0;
  const double mx = std::max(r.z_chaser.maxCoeff(), r.z_target.maxCoeff());
  for (int j = 0; j < F; ++j) {
    if (r.z_chaser(j) > 1e-9 * mx) m |= 1ull << j;
    if (r.z_target(j) > 1e-9 * mx) m |= 1ull << (F + j);
  }
  return m;
}

void test_polytope_validation() {
  const double inf = std::numeric_limits<double>::infinity();
  CHECK(Body::box(Vec3(1, 2, 3)).valid());
  CHECK(Body::box(Vec3(1, 2, 3)).num_faces() == 6);
  CHECK(Body::box(Vec3(1, 0, 3)).defect() == mpc3::PolytopeDefect::kNonPositiveOffset);
  CHECK(Body::box(Vec3(1, -1, 3)).defect() == mpc3::PolytopeDefect::kNonPositiveOffset);
  CHECK(Body::box(Vec3(1, NAN, 3)).defect() == mpc3::PolytopeDefect::kNonFinite);
  CHECK(Body::box(Vec3(1, inf, 3)).defect() == mpc3::PolytopeDefect::kNonFinite);
  // a tetrahedron, rows not normalised: stored with unit normals, b scaled alike
  const double a[12] = {0, 0, -2, -2, 0, 0, 0, -2, 0, 2, 2, 2};
  const double b[4] = {1, 1, 1, 2};
  const Body tet = Body::from_halfspaces(a, b, 4);
  CHECK(tet.valid());
  CHECK_NEAR(tet.normals().row(3).norm(), 1, 1e-15);
  CHECK_NEAR(tet.offsets()(3), 2 / std::sqrt(12.0), 1e-15);
  CHECK_NEAR(tet.offsets()(0), 0.5, 1e-15);
  // the Eigen overload
  Eigen::Matrix<double, 4, 3> A;
  A << 0, 0, -2, -2, 0, 0, 0, -2, 0, 2, 2, 2;
  CHECK(Body::from_halfspaces(A, Eigen::Vector4d(1, 1, 1, 2)).valid());
  // unbounded: a cube without its -z face; normals in a plane; all parallel; a cone
  const double open[15] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  const double ones[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  CHECK(Body::from_halfspaces(open, ones, 5).defect() == mpc3::PolytopeDefect::kUnbounded);
  const double flat[12] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0};
  CHECK(Body::from_halfspaces(flat, ones, 4).defect() == mpc3::PolytopeDefect::kUnbounded);
  const double par[12] = {1, 0, 0, -1, 0, 0, 2, 0, 0, -3, 0, 0};
  CHECK(Body::from_halfspaces(par, ones, 4).defect() == mpc3::PolytopeDefect::kUnbounded);
  const double cone[12] = {1, 0, -1, -1, 0, -1, 0, 1, -1, 0, -1, -1};  // recedes along +z
  CHECK(Body::from_halfspaces(cone, ones, 4).defect() == mpc3::PolytopeDefect::kUnbounded);
  const double zero[12] = {0, 0, -1, -1, 0, 0, 0, 0, 0, 1, 1, 1};
  CHECK(Body::from_halfspaces(zero, ones, 4).defect() == mpc3::PolytopeDefect::kZeroNormal);
  const double nanrow[12] = {0, 0, -1, -1, 0, 0, 0, NAN, 0, 1, 1, 1};
  CHECK(Body::from_halfspaces(nanrow, ones, 4).defect() == mpc3::PolytopeDefect::kNonFinite);
  CHECK(Body::from_halfspaces(a, ones, 3).defect() == mpc3::PolytopeDefect::kFaceCount);
  CHECK(Body::from_halfspaces(a, ones, F + 1).defect() == mpc3::PolytopeDefect::kFaceCount);
  CHECK(!Body().valid());
  // random hulls come out bounded (the generator resamples); check the rejection rate is sane
  check::Random rng(7);
  int rejected = 0;
  for (int i = 0; i < 200; ++i) {
    double aa[3 * 8], bb[8];
    for (int j = 0; j < 8; ++j) {
      const Vec3 n = unit(rng);
      for (int k = 0; k < 3; ++k) aa[3 * j + k] = n(k);
      bb[j] = 1;
    }
    rejected += Body::from_halfspaces(aa, bb, 8).valid() ? 0 : 1;
  }
  std::printf("random 8-face hulls rejected as unbounded: %d of 200\n", rejected);
  CHECK(rejected > 0 && rejected < 200);
}

void test_pose_validation() {
  const Vec3 r(1, 2, 3);
  CHECK(Pose::from_quaternion(r, 1, 0, 0, 0).valid());
  CHECK(Pose::from_quaternion(r, 0.5, 0.5, 0.5, 0.5).valid());
  CHECK(Pose::from_quaternion(r, 1 + 1e-8, 0, 0, 0).valid());  // within tolerance: normalised
  CHECK(!Pose::from_quaternion(r, 1.01, 0, 0, 0).valid());
  CHECK(!Pose::from_quaternion(r, 0.99, 0, 0, 0).valid());
  CHECK(!Pose::from_quaternion(r, 0, 0, 0, 0).valid());
  CHECK(!Pose::from_quaternion(r, NAN, 0, 0, 0).valid());
  CHECK(!Pose::from_quaternion(Vec3(NAN, 0, 0), 1, 0, 0, 0).valid());
  // Pose::valid itself: finite, orthonormal columns (each of R'R - I within the tolerance), proper
  const Mat3 q = Pose::from_quaternion(r, 0.5, 0.5, 0.5, 0.5).rotation;
  CHECK(Pose(Vec3(1e300, -1e300, 0), q).valid());  // huge but finite
  CHECK(!Pose(Vec3(INFINITY, 0, 0), q).valid());
  CHECK(!Pose(r, -q).valid());                       // a reflection: orthonormal, det -1
  CHECK(!Pose(r, 1.001 * q).valid());                // column norms
  for (int i = 0; i < 9; ++i) {
    Mat3 m = q;
    m(i) += 1e-3;  // one entry off: a norm or an angle between two columns
    CHECK(!Pose(r, m).valid());
    m(i) = q(i) + 1e-13;  // within the tolerance
    CHECK(Pose(r, m).valid());
    m(i) = NAN;
    CHECK(!Pose(r, m).valid());
  }
  // a quaternion rotation agrees with the axis-angle one: 90 deg about z
  const double c = std::sqrt(0.5);
  const Pose p = Pose::from_quaternion(r, c, 0, 0, c);
  CHECK((p.rotation - expmap(Vec3(0, 0, 1.5707963267948966))).cwiseAbs().maxCoeff() < 1e-15);
  Mat3 bad = Mat3::Identity();
  bad(0, 0) = 1.001;
  CHECK(!Pose(r, bad).valid());
  CHECK(!Pose(r, -Mat3::Identity()).valid());  // a reflection
}

void test_invalid_input() {
  const Body box = Body::box(Vec3(1, 1, 1));
  const Pose id;
  const Pose far(Vec3(5, 0, 0), Mat3::Identity());
  CHECK(solve(box, id, box, far).status == mpc3::Status::kOptimal);
  const Body bad_b = Body::box(Vec3(1, -1, 1));
  const double open[15] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  const double ones[5] = {1, 1, 1, 1, 1};
  const Body unbounded = Body::from_halfspaces(open, ones, 5);
  Result r = solve(bad_b, id, box, far);
  CHECK(r.status == mpc3::Status::kInvalidData && std::isnan(r.s));
  CHECK(solve(box, id, bad_b, far).status == mpc3::Status::kInvalidData);
  CHECK(solve(box, id, unbounded, far).status == mpc3::Status::kInvalidData);
  CHECK(solve(box, Pose(Vec3(NAN, 0, 0), Mat3::Identity()), box, far).status ==
        mpc3::Status::kInvalidData);
  CHECK(solve(box, id, box, Pose(Vec3(1, 0, 0), Mat3::Constant(NAN))).status ==
        mpc3::Status::kInvalidData);
  CHECK(solve(box, id, box, Pose::from_quaternion(Vec3(5, 0, 0), 1.001, 0, 0, 0)).status ==
        mpc3::Status::kInvalidData);
  CHECK(solve(box, Pose(Vec3(1e308, 0, 0), Mat3::Identity()), box,
              Pose(Vec3(-1e308, 0, 0), Mat3::Identity()))
            .status == mpc3::Status::kInvalidData);  // r_t - r_c overflows
  CHECK(mpc3::scale_factor(box, id, box, far, 0).status == mpc3::Status::kInvalidData);
  CHECK(mpc3::scale_factor(box, id, box, far, 1).status == mpc3::Status::kIterationLimit);
}

// Axis-aligned boxes: s = max_i |dr_i| / (hc_i + ht_i); with a common rotation Q, in Q's frame.
void test_boxes_closed_form() {
  check::Random rng(11);
  double worst = 0;
  int extent_lps_skipped = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec3 hc(rng.uniform(0.1, 2), rng.uniform(0.1, 2), rng.uniform(0.1, 2));
    const Vec3 ht(rng.uniform(0.1, 2), rng.uniform(0.1, 2), rng.uniform(0.1, 2));
    const Vec3 rc(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Vec3 dr(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Mat3 Q = i % 2 ? random_pose(rng, Vec3::Zero()).rotation : Mat3::Identity();
    const Result r = solve(Body::box(hc), Pose(rc, Q), Body::box(ht), Pose(rc + Q * dr, Q));
    double s = 0;
    for (int k = 0; k < 3; ++k) s = std::max(s, std::fabs(dr(k)) / (hc(k) + ht(k)));
    CHECK(r.status == mpc3::Status::kOptimal);
    worst = std::max(worst, std::fabs(r.s - s) / s);
    // strong duality s* = -h'z in the original frame, and sum z b = 1
    const double zb = r.z_chaser.head<6>().dot(Eigen::Matrix<double, 6, 1>(
                          hc(0), hc(0), hc(1), hc(1), hc(2), hc(2))) +
                      r.z_target.head<6>().dot(Eigen::Matrix<double, 6, 1>(
                          ht(0), ht(0), ht(1), ht(1), ht(2), ht(2)));
    CHECK_NEAR(zb, 1, 1e-12);
    // Euler: s is 1-homogeneous in r_t - r_c, so ds/dr_t . (r_t - r_c) = s
    CHECK_NEAR(r.ds_dr_target.dot(Q * dr), r.s, 1e-12 * (1 + r.s));
    CHECK((r.ds_dr_target + r.ds_dr_chaser).norm() == 0);
    // Without the contact-point search: the same s, z and ds/dr, no extent LPs.
    const Result v = mpc3::scale_factor(Body::box(hc), Pose(rc, Q), Body::box(ht), Pose(rc + Q * dr, Q),
                                        100, false);
    CHECK(v.status == mpc3::Status::kOptimal && v.s == r.s && v.z_chaser == r.z_chaser &&
          v.z_target == r.z_target && v.ds_dr_chaser == r.ds_dr_chaser);
    CHECK(!(v.flags & mpc3::kScaleContactSet) && v.iterations <= r.iterations);
    extent_lps_skipped += (r.flags & mpc3::kScaleContactSet) ? 1 : 0;
  }
  std::printf("boxes: worst relative error against the closed form %.2e; %d of 500 pairs had a "
              "contact set (extent LPs, skipped with contact_point = false)\n", worst,
              extent_lps_skipped);
  CHECK(extent_lps_skipped > 100);  // parallel faces: the common case of two boxes
  CHECK(worst < 1e-13);

  // Touching face to face: s = 1 exactly (dyadic data).
  const Result t = solve(Body::box(Vec3(1, 1, 1)), Pose(), Body::box(Vec3(0.5, 2, 2)),
                         Pose(Vec3(1.5, 0.25, -0.5), Mat3::Identity()));
  std::printf("touching boxes: s - 1 = %.3g\n", t.s - 1);
  CHECK(t.status == mpc3::Status::kOptimal && t.s == 1);
  // ... and with both rotated by the same (inexact) rotation: 1 to rounding
  const Mat3 Q = expmap(Vec3(0.3, -0.7, 0.2));
  const Result tq = solve(Body::box(Vec3(1, 1, 1)), Pose(Vec3(1, 2, 3), Q), Body::box(Vec3(0.5, 2, 2)),
                          Pose(Vec3(1, 2, 3) + Q * Vec3(1.5, 0.25, -0.5), Q));
  CHECK_NEAR(tq.s, 1, 1e-15);
}

// Overlap, homogeneity and determinism for random polytopes and attitudes.
void test_invariances() {
  check::Random rng(13);
  double worst_h = 0;
  int overlap = 0;
  for (int i = 0; i < 400; ++i) {
    const Body c = random_body(rng), t = random_body(rng);
    const Pose pc = random_pose(rng, Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)));
    const Vec3 d = unit(rng) * rng.uniform(0.2, 4);
    const Pose pt = random_pose(rng, pc.position + d);
    const Result r1 = solve(c, pc, t, pt);
    const double k = rng.uniform(0.1, 10);
    const Result rk = solve(c, pc, t, Pose(pc.position + k * d, pt.rotation));
    CHECK(r1.status == mpc3::Status::kOptimal && rk.status == mpc3::Status::kOptimal);
    worst_h = std::max(worst_h, std::fabs(rk.s - k * r1.s) / (k * r1.s));
    // the same call twice is bitwise identical
    const Result again = solve(c, pc, t, pt);
    CHECK(again.s == r1.s && again.witness == r1.witness && again.ds_dphi_chaser == r1.ds_dphi_chaser);
    // swapping the bodies gives the same s
    const Result sw = solve(t, pt, c, pc);
    CHECK_NEAR(sw.s, r1.s, 1e-12 * r1.s);
    // witness: in both bodies scaled by s*
    const Vec3 yc = pc.rotation.transpose() * (r1.witness - pc.position);
    const Vec3 yt = pt.rotation.transpose() * (r1.witness - pt.position);
    const int nc = c.num_faces(), nt = t.num_faces();
    CHECK(((c.normals().topRows(nc) * yc - r1.s * c.offsets().head(nc)).maxCoeff()) < 1e-9);
    CHECK(((t.normals().topRows(nt) * yt - r1.s * t.offsets().head(nt)).maxCoeff()) < 1e-9);
    // overlapping centres: the target's origin inside the chaser gives s < 1 (s <= its gauge)
    const double gauge_c = (c.normals().topRows(nc) * (pc.rotation.transpose() * d))
                               .cwiseQuotient(c.offsets().head(nc))
                               .maxCoeff();
    if (gauge_c < 1) {
      ++overlap;
      CHECK(r1.s < 1);
      CHECK(r1.s <= gauge_c * (1 + 1e-12));
    }
  }
  std::printf("homogeneity s(k d) = k s(d): worst relative error %.2e (%d with a centre inside)\n",
              worst_h, overlap);
  CHECK(worst_h < 1e-12);
  CHECK(overlap > 10);
  // coincident centres: s = 0 exactly, zero gradients
  const Body b = Body::box(Vec3(1, 2, 3));
  const Result z = solve(b, Pose(Vec3(1, 1, 1), expmap(Vec3(0.1, 0.2, 0.3))), b,
                         Pose(Vec3(1, 1, 1), Mat3::Identity()));
  CHECK(z.status == mpc3::Status::kOptimal && z.s == 0 && (z.flags & mpc3::kScaleCoincident));
  CHECK(z.ds_dr_chaser.norm() == 0 && z.ds_dphi_target.norm() == 0);
}

struct FdStats {
  double worst_r = 0, worst_phi = 0;
  int compared = 0, skipped = 0;
};

// Central differences of s in r_c, r_t, phi_c, phi_t, skipping components whose facet (the
// support of z) differs at -h, 0, +h.
void fd_check(const Body& c, const Pose& pc, const Body& t, const Pose& pt, FdStats& st,
              double h) {
  const Result r0 = solve(c, pc, t, pt);
  if (r0.status != mpc3::Status::kOptimal || r0.flags) {
    ++st.skipped;
    return;
  }
  const unsigned long long s0 = support(r0);
  const Vec3 an[4] = {r0.ds_dr_chaser, r0.ds_dr_target, r0.ds_dphi_chaser, r0.ds_dphi_target};
  for (int which = 0; which < 4; ++which) {
    Vec3 fd;
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      double sv[2];
      for (int side = 0; side < 2; ++side) {
        const double e = side ? h : -h;
        Pose qc = pc, qt = pt;
        const Vec3 ek = Vec3::Unit(k) * e;
        if (which == 0) qc.position += ek;
        if (which == 1) qt.position += ek;
        if (which == 2) qc.rotation = pc.rotation * expmap(ek);
        if (which == 3) qt.rotation = pt.rotation * expmap(ek);
        const Result r = solve(c, qc, t, qt);
        ok = ok && r.status == mpc3::Status::kOptimal && !r.flags && support(r) == s0;
        sv[side] = r.s;
      }
      fd(k) = (sv[1] - sv[0]) / (2 * h);
    }
    if (!ok) {
      ++st.skipped;
      continue;
    }
    ++st.compared;
    // ds/dr: relative to |ds/dr| (never small: ds/dr_t . (r_t - r_c) = s); ds/dphi can vanish
    // (a contact on the centre line), so relative to max(|ds/dphi|, 0.01 s).
    if (which < 2) {
      st.worst_r = std::max(st.worst_r, (fd - an[which]).norm() / an[which].norm());
    } else {
      st.worst_phi = std::max(st.worst_phi,
                              (fd - an[which]).norm() / std::max(an[which].norm(), 0.01 * r0.s));
    }
  }
}

void test_finite_differences() {
  check::Random rng(17);
  FdStats st;
  for (int i = 0; i < 600; ++i) {
    const Body c = random_body(rng), t = random_body(rng);
    const Pose pc = random_pose(rng, Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)));
    Pose pt = random_pose(rng, pc.position + unit(rng));
    // place the target so that s* is uniform in [0.3, 3] (s is 1-homogeneous)
    const double s1 = solve(c, pc, t, pt).s;
    pt.position = pc.position + (pt.position - pc.position) * (rng.uniform(0.3, 3) / s1);
    fd_check(c, pc, t, pt, st, 1e-6);
  }
  std::printf("finite differences (h = 1e-6): %d gradients compared, %d skipped (facet switch)\n",
              st.compared, st.skipped);
  std::printf("  worst relative error ds/dr %.2e, ds/dphi %.2e\n", st.worst_r, st.worst_phi);
  CHECK(st.compared > 1800);
  CHECK(st.worst_r <= 1e-6);
  CHECK(st.worst_phi <= 1e-6);
}

// Degenerate cases and the documented (sub)gradients.
// No heap: one call of each kind (generic, contact set, dual set, invalid) under the counter.
void test_no_heap() {
  check::Random rng(37);
  const Body c = random_hull(rng, 20), t = random_hull(rng, 12);
  const Body big = Body::box(Vec3(1, 1, 1)), half = Body::box(Vec3(0.5, 0.5, 0.5));
  const Pose pc = random_pose(rng, Vec3::Zero()), pt = random_pose(rng, Vec3(1, 2, 0.5));
  alloc_counter::count() = 0;
  alloc_counter::on() = true;
  const Result a = solve(c, pc, t, pt);
  const Result b = solve(big, Pose(), half, Pose(Vec3(3, 3, 0.5), Mat3::Identity()));
  const Result d = solve(big, Pose(), Body(), pt);
  alloc_counter::on() = false;
  CHECK(alloc_counter::count() == 0);
  CHECK(a.status == mpc3::Status::kOptimal && b.flags == (mpc3::kScaleDualSet | mpc3::kScaleContactSet));
  CHECK(d.status == mpc3::Status::kInvalidData);
}

void test_degenerate() {
  const Body big = Body::box(Vec3(1, 1, 1)), small = Body::box(Vec3(0.5, 0.6, 0.7));
  // (1) Parallel faces: contact set = rectangle y in [-0.8, 1.6], z in [-1.7, 1.1] on x = 2.
  // p* is its centre; ds/dphi is then the symmetric derivative (checked by central differences
  // with a small step: s has a kink in phi here, so the error is O(h), not O(h^2)).
  {
    check::Random rng(19);
    double worst = 0;
    for (int rep = 0; rep < 20; ++rep) {
      const Mat3 Q = rep == 0 ? Mat3::Identity() : random_pose(rng, Vec3::Zero()).rotation;
      const Vec3 o(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
      const Pose pc(o, Q), pt(o + Q * Vec3(3, 0.4, -0.3), Q);
      const Result r = solve(big, pc, small, pt);
      CHECK(r.status == mpc3::Status::kOptimal);
      CHECK_NEAR(r.s, 2, 1e-14);
      CHECK(r.flags & mpc3::kScaleContactSet);
      CHECK((r.witness - (o + Q * Vec3(2, 0.4, -0.3))).norm() < 1e-12);
      CHECK((r.ds_dr_target - Q * Vec3(1 / 1.5, 0, 0)).norm() < 1e-13);
      const double h = 1e-8;
      for (int which = 0; which < 2; ++which)
        for (int k = 0; k < 3; ++k) {
          Pose a = pc, b = pt, c2 = pc, d2 = pt;
          if (which == 0) a.rotation = Q * expmap(Vec3::Unit(k) * h), c2.rotation = Q * expmap(Vec3::Unit(k) * -h);
          if (which == 1) b.rotation = Q * expmap(Vec3::Unit(k) * h), d2.rotation = Q * expmap(Vec3::Unit(k) * -h);
          const double fd = (solve(big, a, small, b).s - solve(big, c2, small, d2).s) / (2 * h);
          const double an = which == 0 ? r.ds_dphi_chaser(k) : r.ds_dphi_target(k);
          worst = std::max(worst, std::fabs(fd - an));
        }
    }
    std::printf("parallel faces: worst |central difference - ds/dphi| %.2e (h = 1e-8)\n", worst);
    CHECK(worst < 1e-6);
  }
  // (2) Centre line through an edge of the Minkowski difference (and parallel edges): the
  // boxes' x and y facets tie. ds/dr_t = midpoint of (1/1.5, 0, 0) and (0, 1/1.5, 0); p* = the
  // midpoint of the contact segment x = y = 2, z in [-0.5, 1.5].
  {
    const Body half = Body::box(Vec3(0.5, 0.5, 0.5));
    const Result r = solve(big, Pose(), half, Pose(Vec3(3, 3, 0.5), Mat3::Identity()));
    CHECK(r.status == mpc3::Status::kOptimal && r.s == 2);
    CHECK(r.flags & mpc3::kScaleDualSet);
    CHECK(r.flags & mpc3::kScaleContactSet);
    CHECK((r.ds_dr_target - Vec3(1 / 3.0, 1 / 3.0, 0)).norm() < 1e-14);
    CHECK((r.witness - Vec3(2, 2, 0.5)).norm() < 1e-12);
    // (3) a vertex of the Minkowski difference: the mean of the three facet gradients
    const Result v = solve(big, Pose(), half, Pose(Vec3(3, 3, 3), Mat3::Identity()));
    CHECK(v.flags & mpc3::kScaleDualSet);
    CHECK((v.ds_dr_target - Vec3(2, 2, 2) / 9.0).norm() < 1e-14);
    CHECK((v.witness - Vec3(2, 2, 2)).norm() < 1e-12);
  }
  // (4) Random hulls and attitudes: an edge of the Minkowski difference. With fixed attitudes
  // s(rel) = g_A . rel on facet A (Euler), so bisect a segment of relative positions to a short
  // interval [a, b] with different facets A, B at its ends, then intersect the two linear pieces
  // (bisecting on the returned facet would stop at the edge of the degeneracy tolerance band,
  // ~1e-9 from the kink). There the returned ds/dr is the midpoint (g_A + g_B) / 2, which is
  // the central difference in every direction (s is the max of two linear functions).
  {
    check::Random rng(23);
    int tested = 0, flagged = 0;
    double worst = 0, worst_mid = 0;
    FdStats near;
    for (int i = 0; i < 400 && tested < 60; ++i) {
      const Body c = random_hull(rng, rng.integer(8, 20)), t = random_hull(rng, rng.integer(8, 20));
      const Pose pc = random_pose(rng, Vec3::Zero());
      Pose pa = random_pose(rng, unit(rng) * 3), pb = pa;
      pb.position = unit(rng) * 3;
      const unsigned long long sa = support(solve(c, pc, t, pa));
      if (sa == support(solve(c, pc, t, pb))) continue;
      for (int it = 0; it < 60 && (pa.position - pb.position).norm() > 1e-3; ++it) {
        Pose pm = pa;
        pm.position = (pa.position + pb.position) / 2;
        if (support(solve(c, pc, t, pm)) == sa) pa = pm; else pb = pm;
      }
      const Result ra = solve(c, pc, t, pa), rb = solve(c, pc, t, pb);
      if (ra.flags || rb.flags) continue;
      const Vec3 ga = ra.ds_dr_target, gb = rb.ds_dr_target, dab = pb.position - pa.position;
      const double tau = -(ga - gb).dot(pa.position) / (ga - gb).dot(dab);
      Pose pm = pa;
      pm.position = pa.position + tau * dab;
      const Result r = solve(c, pc, t, pm);
      if (r.status != mpc3::Status::kOptimal) continue;
      // a single edge between A and B: both linear pieces give s here
      if (std::fabs(ga.dot(pm.position) - r.s) > 1e-13 * r.s ||
          std::fabs(gb.dot(pm.position) - r.s) > 1e-13 * r.s)
        continue;
      ++tested;
      if (r.flags & mpc3::kScaleDualSet) ++flagged;
      worst_mid = std::max(worst_mid, (r.ds_dr_target - (ga + gb) / 2).norm() / r.ds_dr_target.norm());
      const double h = 1e-6;
      Vec3 fd;
      for (int k = 0; k < 3; ++k) {
        Pose p1 = pm, p2 = pm;
        p1.position(k) += h, p2.position(k) -= h;
        fd(k) = (solve(c, pc, t, p1).s - solve(c, pc, t, p2).s) / (2 * h);
      }
      worst = std::max(worst, (fd - r.ds_dr_target).norm() / r.ds_dr_target.norm());
      // 2e-6 off the edge (along the segment): steps of 1e-6 may cross it, which the switch
      // detection must catch
      Pose off = pm;
      off.position += 2e-6 * dab.normalized();
      fd_check(c, pc, t, off, near, 1e-6);
    }
    std::printf("Minkowski-difference edges (random hulls): %d found, %d flagged, worst rel. "
                "|ds/dr - midpoint| %.2e, |central difference - ds/dr| %.2e\n", tested, flagged,
                worst_mid, worst);
    CHECK(tested >= 30);
    CHECK(flagged == tested);
    CHECK(worst_mid < 1e-9);
    CHECK(worst < 1e-6);
    std::printf("  2e-6 from those edges (h = 1e-6): %d gradients compared, %d skipped (switch); "
                "worst relative error ds/dr %.2e, ds/dphi %.2e\n", near.compared, near.skipped,
                near.worst_r, near.worst_phi);
    CHECK(near.skipped > 0 && near.compared > 0);
    CHECK(near.worst_r <= 1e-6 && near.worst_phi <= 1e-6);
  }
}

// Found by fuzz_scale_factor (fuzz/corpus/fuzz_scale_factor/regression-ill-conditioned-dual*): a
// chaser about 1e-11 across, so at s = 9 all six of its faces are active within the absolute
// tolerance and the dual is averaged over every dual-feasible 4-subset of seven rows. Two of its
// faces are nearly antiparallel; a basis holding both had multipliers of 2e10 to 6e10, and the
// average's sum z b was 3.64 (the first input: its multipliers were not stationary) or 1.86 (the
// second: stationary, but with a multiplier of about -20 admitted by the relative sign tolerance
// and set to 0). Such a body is a point to the target, so ds/dr_c is the target face's gradient
// n / b (here t3, -y in the body, (0, 0, -1) in the world).
void test_ill_conditioned_dual() {
  using Small = mpc3::Polytope<6>;
  Mat3 perm, rc;
  perm << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  rc << 0.29497448585532682, 0.54524097138953009, -0.78466702225376317,
      -0.75629195516857095, -0.36865709144396663, -0.54047611184526556,
      -0.58396278241141897, 0.75286401962524241, 0.30361692428459375;
  for (int input = 0; input < 2; ++input) {
    double a[18] = {1.2197168576986281e-11, 1, 1.0710880429480769e-11,
                    0.4743484400719169, -0.61621539101618461, -0.6287067275575392,
                    -9.9999853007658277e-12, 1.2415398496152863e-11, 1,
                    1, -1.0717369785572739e-10, 1.1725040120399678e-10,
                    0.60506676637975065, 0.49539991718472726, 0.62327612682992883,
                    -1, 8.0198423408497891e-12, -3.5230824619929852e-11};
    double b[6] = {8.3776749965825726e-12, 3.38925129204593e-12, 9.1619433289610403e-12,
                   3.7769388466178551e-11, 0.90107508098252964, 1.8712874259004477e-11};
    Pose pc(Vec3(1.3128258604556322, 0.22227025870233774, -1.2562280604615808), rc);
    Pose pt(Vec3(1.8322953945025802, -0.0073994672524277123, 1.9999999990686774), perm);
    if (input == 1) {
      a[10] = -1.0718099891865864e-10, a[11] = 1.1725838872868829e-10, b[3] = 3.7771961454585071e-11;
      pc = Pose(Vec3(1.3128258604556322, 0.22227025870233774, -1.2500000009313226), perm);
      pt.position.setConstant(1.9999999990686774);
    }
    const Small chaser = Small::from_halfspaces(a, b, 6);
    const Small target = Small::box(Vec3(0.8781636494211853, 0.36048719375394284, 0.28228991427458822));
    CHECK(chaser.valid() && pc.valid() && pt.valid());
    const auto r = mpc3::scale_factor(chaser, pc, target, pt);
    CHECK(r.status == mpc3::Status::kOptimal);
    CHECK_NEAR(r.s, input == 0 ? 9.0328536374361458 : 9.0155768531685254, 1e-9);
    double sum = 0;
    for (int j = 0; j < 6; ++j) sum += r.z_chaser(j) * b[j] + r.z_target(j) * target.offsets()(j);
    const Vec3 balance = pc.rotation * chaser.normals().transpose() * r.z_chaser +
                         pt.rotation * target.normals().transpose() * r.z_target;
    std::printf("ill-conditioned dual (fuzz finding %d): sum z b - 1 = %.1e, |R_c A_c' z_c + R_t "
                "A_t' z_t| = %.1e, max z %.2e\n", input + 1, sum - 1, balance.norm(),
                std::max(r.z_chaser.maxCoeff(), r.z_target.maxCoeff()));
    CHECK(std::fabs(sum - 1) < 1e-9);
    CHECK(balance.norm() < 1e-8);
    CHECK((r.ds_dr_chaser - Vec3(0, 0, -1 / 0.36048719375394284)).norm() < 1e-9);
  }
}

// A sliver chaser (fuzz_scale_factor, 2026-12-22: three nearly parallel faces, one face of
// b = 2e-10) far from a box: s is the value of the LP enumerated in exact rational arithmetic
// over the same data (the harness's long-double brute force, not mpc3, was 2.3e-5 off there).
void test_sliver_chaser() {
  using Small = mpc3::Polytope<6>;
  const double a[18] = {0.57735005402635797, 0.57735005402635797, 0.57735069951592077,
                        0.57735027573292885, 0.57735026591797423, 0.57735026591797423,
                        0.57735026591797423, 0.57735027573292885, 0.57735026591797423,
                        0.57735026591797423, 0.57735026591797423, 0.57735027573292885,
                        9.9999999999999986e-09, 0.99999999999999978, -5.3000000009301577e-10,
                        -0.57735026918962573, -0.57735026918962573, -0.57735026918962573};
  const double b[6] = {0.33163855227609529, 5.7735027082545156e-06, 5.7735027082545156e-06,
                       5.7735027082545156e-06, 2.0249999996981931e-10, 0.22059137636406773};
  Mat3 rc, rt;
  rc << -0.44419486327722169, 0.0045794779261471019, -0.89591849619262509,
      -0.89591849619262509, 0.0028409178576016547, 0.44420938459883075,
      0.0045794779261471019, 0.99998547867839094, 0.0028409178576016547;
  rt << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const Small chaser = Small::from_halfspaces(a, b, 6);
  const Small target = Small::box(Vec3::Constant(0.2382352940738201));
  const Pose pc(Vec3::Constant(-1.2470588237047195), rc), pt(Vec3::Constant(1.9999999990686774), rt);
  CHECK(chaser.valid() && pc.valid() && pt.valid());
  const auto r = mpc3::scale_factor(chaser, pc, target, pt);
  CHECK(r.status == mpc3::Status::kOptimal);
  CHECK_NEAR(r.s, 13.629629617463591, 1e-11);
}

// Median time of one solve (with gradients) for two unit cubes in random poses, batches of 64.
template <int Cap>
double time_cubes(int& iters) {
  using Cube = mpc3::Polytope<Cap>;
  const Cube cube = Cube::box(Vec3(0.5, 0.5, 0.5));
  check::Random rng(29);
  constexpr int kPoses = 64, kBatches = 301;
  Pose pc[kPoses], pt[kPoses];
  for (int i = 0; i < kPoses; ++i) {
    pc[i] = random_pose(rng, Vec3::Zero());
    pt[i] = random_pose(rng, unit(rng) * rng.uniform(0.5, 4));
  }
  double times[kBatches];
  volatile double sink = 0;
  iters = 0;
  for (int b = 0; b < kBatches; ++b) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kPoses; ++i) {
      const auto r = mpc3::scale_factor(cube, pc[i], cube, pt[i]);
      sink = sink + r.s + r.ds_dphi_chaser(0);
      iters += b == 0 ? r.iterations : 0;
    }
    const auto t1 = std::chrono::steady_clock::now();
    times[b] = std::chrono::duration<double, std::nano>(t1 - t0).count() / kPoses;
  }
  std::sort(times, times + kBatches);
  CHECK(sink == sink);
  return times[kBatches / 2];
}

// Warm starts (ScaleFactorBasis): along a slow random walk of both poses, the warm LP gives the
// cold one's result to the bit and usually needs no active-set change; any basis is safe (a
// wrong one is only a slower start).
void test_warm_start() {
  check::Random rng(21);
  const Body c = random_body(rng), t = random_body(rng);
  Vec3 r = 2 * unit(rng), w = unit(rng);
  Mat3 Q = random_pose(rng, Vec3::Zero()).rotation;
  mpc3::ScaleFactorBasis basis, junk;
  int hits = 0, same = 0, steps = 2000;
  for (int i = 0; i < steps; ++i) {
    r += 0.003 * unit(rng);
    w = (w + 0.01 * unit(rng)).normalized();
    Q = Q * expmap(0.002 * unit(rng));
    const Pose pc(Vec3::Zero(), Q), pt(r, expmap(0.3 * w));
    const Result cold = mpc3::scale_factor(c, pc, t, pt);
    const Result warm = mpc3::scale_factor(c, pc, t, pt, 100, true, &basis);
    junk.rows[0] = rng.integer(0, 5), junk.rows[1] = rng.integer(6, 10);
    junk.rows[2] = rng.integer(11, 15), junk.rows[3] = rng.integer(16, 30);
    const Result odd = mpc3::scale_factor(c, pc, t, pt, 100, true, &junk);
    hits += warm.iterations == 0;
    same += cold.status == mpc3::Status::kOptimal && warm.status == cold.status && warm.s == cold.s &&
            warm.ds_dr_chaser == cold.ds_dr_chaser && warm.ds_dphi_chaser == cold.ds_dphi_chaser &&
            warm.z_chaser == cold.z_chaser && warm.z_target == cold.z_target &&
            odd.s == cold.s && odd.ds_dr_chaser == cold.ds_dr_chaser;
  }
  std::printf("warm start along a random walk: %d of %d solved from the previous basis, %d of %d "
              "identical to the cold solve\n", hits, steps, same, steps);
  CHECK(same == steps);
  CHECK(hits > steps * 8 / 10);
  mpc3::ScaleFactorBasis out_of_range;
  out_of_range.rows[0] = 0, out_of_range.rows[1] = 1, out_of_range.rows[2] = 2, out_of_range.rows[3] = 99;
  CHECK(mpc3::scale_factor(c, Pose(), t, Pose(r, Mat3::Identity()), 100, true, &out_of_range).status ==
        mpc3::Status::kOptimal);
  CHECK(out_of_range.valid() && out_of_range.rows[3] < 99);  // replaced by the optimal basis
}

// The controller's way (detail::ScaleFactorPair): one pair of bodies with fixed attitudes, solved
// at many positions with its matrix built once and the factors of its last basis kept. Every
// answer must be the one-shot scale_factor's for the same poses, to the bit: along random walks
// with jumps (new bases, factors refactored), with and without a basis passed, with the
// contact-point search now and then (it adds a row to the pair's matrix), and for aligned boxes,
// whose optima are faces and edges (the dual-set and contact-set cases).
bool same(const Result& a, const Result& b) {
  return a.status == b.status && a.flags == b.flags && a.iterations == b.iterations &&
         (a.s == b.s || (a.s != a.s && b.s != b.s)) && a.z_chaser == b.z_chaser &&
         a.z_target == b.z_target && a.ds_dr_chaser == b.ds_dr_chaser &&
         a.ds_dphi_chaser == b.ds_dphi_chaser && a.ds_dphi_target == b.ds_dphi_target &&
         (a.witness == b.witness || a.status != mpc3::Status::kOptimal);
}
void test_pair_reuse() {
  check::Random rng(22);
  int solves = 0, identical = 0, warm = 0, flagged = 0;
  for (int walk = 0; walk < 24; ++walk) {
    const bool aligned = walk % 3 == 0;
    const Body c = aligned ? Body::box(Vec3(0.3, 0.5, 0.4)) : random_body(rng);
    const Body t = aligned ? Body::box(Vec3(0.5, 0.3, 0.4)) : random_body(rng);
    const Mat3 Rc = aligned ? Mat3::Identity() : random_pose(rng, Vec3::Zero()).rotation;
    const Mat3 Rt = aligned ? Mat3::Identity() : random_pose(rng, Vec3::Zero()).rotation;
    const Vec3 rt = 2 * unit(rng);
    mpc3::detail::ScaleFactorPair<F, F, double> pair(c, Rc, t, Rt);
    mpc3::ScaleFactorBasis basis, one_shot_basis;
    Vec3 rc = Vec3::Zero();
    for (int i = 0; i < 200; ++i) {
      rc += (i % 50 == 49 ? 1.5 : 0.01) * unit(rng);  // mostly small steps, now and then a jump
      if (aligned && i % 4 == 0) rc = rt + Vec3(1.6, 0.2 * rng.integer(-2, 2), 0);  // on faces and edges
      const bool contact = i % 7 == 3, with_basis = i % 11 != 5;
      const Result r = pair.solve(rc, rt, 100, contact, with_basis ? &basis : nullptr);
      const Result ref = mpc3::scale_factor(c, Pose(rc, Rc), t, Pose(rt, Rt), 100, contact,
                                            with_basis ? &one_shot_basis : nullptr);
      ++solves;
      identical += same(r, ref);
      warm += with_basis && r.iterations == 0;
      flagged += (r.flags & (mpc3::kScaleDualSet | mpc3::kScaleContactSet)) != 0;
    }
  }
  std::printf("a pair reused along %d positions: %d identical to the one-shot solve, %d from the kept "
              "basis, %d with a dual or contact set\n", solves, identical, warm, flagged);
  CHECK(identical == solves);
  CHECK(warm > solves / 2);
  CHECK(flagged > 20);
}

void time_solves() {
  int it6 = 0, it20 = 0;
  const double t6 = time_cubes<6>(it6), t20 = time_cubes<20>(it20);
  std::printf("two cubes, random poses: median %.0f ns per solve with gradients (Polytope<6>), "
              "%.0f ns (Polytope<20> holding 6 faces); %.1f active-set changes on average\n", t6,
              t20, it6 / 64.0);
  CHECK(it6 == it20);
}

}  // namespace

int main() {
  test_polytope_validation();
  test_pose_validation();
  test_invalid_input();
  test_boxes_closed_form();
  test_invariances();
  test_finite_differences();
  test_degenerate();
  test_ill_conditioned_dual();
  test_sliver_chaser();
  test_no_heap();
  test_warm_start();
  test_pair_reuse();
  time_solves();
  return check::summary("test_scale_factor");
}
