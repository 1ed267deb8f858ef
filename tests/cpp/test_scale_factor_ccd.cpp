// libccd (GJK and MPR intersection, libccd 2.x double precision) as an independent oracle for
// the minimum scaling factor: s* < 1 exactly when the bodies intersect (away from touching), and
// the bodies scaled by s*(1 - 1e-6) about their own origins are separated while scaled by
// s*(1 + 1e-6) they intersect. libccd is linked into this test only, never into the core.
//
// libccd needs support functions, i.e. vertices: they are enumerated once per polytope from
// triples of faces (feasible intersection points, duplicates merged).
#include <ccd/ccd.h>

#include <cstdio>

#include "check.hpp"
#include "mpc3/scale_factor.hpp"
#include "random.hpp"

namespace {

constexpr int F = 20;
constexpr int kMaxVertices = 128;
using Body = mpc3::Polytope<F>;
using Pose = mpc3::Pose<double>;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

struct Hull {
  Vec3 v[kMaxVertices];
  int n = 0;
};

// Vertices of {A y <= b}: every triple of faces with independent normals whose intersection point
// satisfies all faces.
Hull vertices(const Body& p) {
  Hull h;
  const int nf = p.num_faces();
  const auto& A = p.normals();
  const auto& b = p.offsets();
  for (int i = 0; i < nf; ++i)
    for (int j = i + 1; j < nf; ++j)
      for (int k = j + 1; k < nf; ++k) {
        Mat3 M;
        M.row(0) = A.row(i), M.row(1) = A.row(j), M.row(2) = A.row(k);
        if (std::fabs(M.determinant()) < 1e-10) continue;
        const Vec3 y = M.inverse() * Vec3(b(i), b(j), b(k));
        if ((A.topRows(nf) * y - b.head(nf)).maxCoeff() > 1e-10) continue;
        bool dup = false;
        for (int q = 0; q < h.n && !dup; ++q) dup = (h.v[q] - y).norm() < 1e-10;
        if (!dup && h.n < kMaxVertices) h.v[h.n++] = y;
      }
  return h;
}

struct Object {
  const Hull* hull;
  Vec3 r;
  Mat3 R;
  double scale;  // about the body origin r
};

void support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const Object& o = *static_cast<const Object*>(obj);
  const Vec3 d = o.R.transpose() * Vec3(dir->v[0], dir->v[1], dir->v[2]);
  int best = 0;
  for (int q = 1; q < o.hull->n; ++q)
    if (d.dot(o.hull->v[q]) > d.dot(o.hull->v[best])) best = q;
  const Vec3 x = o.r + o.scale * (o.R * o.hull->v[best]);
  ccdVec3Set(out, x(0), x(1), x(2));
}
void center(const void* obj, ccd_vec3_t* c) {
  const Object& o = *static_cast<const Object*>(obj);
  ccdVec3Set(c, o.r(0), o.r(1), o.r(2));
}

struct Oracle {
  ccd_t ccd;
  Oracle() {
    CCD_INIT(&ccd);
    ccd.support1 = support;
    ccd.support2 = support;
    ccd.center1 = center;
    ccd.center2 = center;
    ccd.max_iterations = 500;   // libccd's default is unbounded (its issue #7 hangs)
    ccd.mpr_tolerance = 1e-12;  // MPR calls a pair separated once the portal is this close to
                                // the boundary: the 1e-4 default cannot resolve 1e-6 margins
    ccd.dist_tolerance = 1e-12;
  }
  bool gjk(const Object& a, const Object& b) const { return ccdGJKIntersect(&a, &b, &ccd) != 0; }
  bool mpr(const Object& a, const Object& b) const { return ccdMPRIntersect(&a, &b, &ccd) != 0; }
};

Vec3 unit(check::Random& rng) {
  Vec3 v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}
Mat3 random_rotation(check::Random& rng) {
  const double w = rng.normal(), x = rng.normal(), y = rng.normal(), z = rng.normal();
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  return Pose::from_quaternion(Vec3::Zero(), w / n, x / n, y / n, z / n).rotation;
}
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
Body random_body(check::Random& rng, int kind) {
  switch (kind) {
    case 0: {
      const double h = rng.uniform(0.2, 1.0);
      return Body::box(Vec3(h, h, h));
    }
    case 1: return Body::box(Vec3(rng.uniform(0.1, 1), rng.uniform(0.1, 1), rng.uniform(0.1, 1)));
    default: return random_hull(rng, rng.integer(8, 20));
  }
}

struct Tally {
  int total = 0, decided = 0, agree_gjk = 0, agree_mpr = 0;
  int sep_gjk = 0, sep_mpr = 0, hit_gjk = 0, hit_mpr = 0;
};

}  // namespace

int main() {
  check::Random rng(31);
  Oracle oracle;
  Tally t;
  constexpr int kPairs = 3000;
  int kinds[3] = {0, 0, 0}, overlapping = 0, near_touching = 0;
  for (int i = 0; i < kPairs; ++i) {
    const int kc = rng.integer(0, 2), kt = rng.integer(0, 2);
    ++kinds[kc], ++kinds[kt];
    const Body c = random_body(rng, kc), b = random_body(rng, kt);
    const Hull hc = vertices(c), ht = vertices(b);
    const Pose pc(Vec3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)),
                  random_rotation(rng));
    Pose pt(pc.position + unit(rng), random_rotation(rng));
    // s* spread over [0.3, 2.5] (10 %: within 1e-4 of touching), placed by homogeneity
    const auto r1 = mpc3::scale_factor(c, pc, b, pt);
    double target = rng.uniform(0.3, 2.5);
    if (i % 10 == 0) target = 1 + (rng.uniform() < 0.5 ? -1 : 1) * rng.uniform(2e-6, 1e-4);
    pt.position = pc.position + (pt.position - pc.position) * (target / r1.s);
    const auto r = mpc3::scale_factor(c, pc, b, pt);
    if (!CHECK(r.status == mpc3::Status::kOptimal)) continue;
    ++t.total;
    const double s = r.s;
    overlapping += s < 1 ? 1 : 0;
    near_touching += std::fabs(s - 1) < 1e-4 ? 1 : 0;
    Object oc{&hc, pc.position, pc.rotation, 1.0}, ot{&ht, pt.position, pt.rotation, 1.0};
    if (std::fabs(s - 1) > 1e-6) {
      ++t.decided;
      const bool gj = oracle.gjk(oc, ot), mp = oracle.mpr(oc, ot);
      t.agree_gjk += gj == (s < 1) ? 1 : 0;
      t.agree_mpr += mp == (s < 1) ? 1 : 0;
      if (gj != (s < 1) || mp != (s < 1))
        std::printf("disagreement: pair %d s* = %.12g gjk %d mpr %d\n", i, s, gj, mp);
    }
    oc.scale = ot.scale = s * (1 - 1e-6);
    const bool sg = !oracle.gjk(oc, ot), sm = !oracle.mpr(oc, ot);
    oc.scale = ot.scale = s * (1 + 1e-6);
    const bool ig = oracle.gjk(oc, ot), im = oracle.mpr(oc, ot);
    t.sep_gjk += sg, t.sep_mpr += sm, t.hit_gjk += ig, t.hit_mpr += im;
    if (!(sg && sm && ig && im))
      std::printf("scaled: pair %d s* = %.12g separated at s(1-1e-6): gjk %d mpr %d; "
                  "intersecting at s(1+1e-6): gjk %d mpr %d\n", i, s, sg, sm, ig, im);
  }
  std::printf("%d pose pairs (bodies: %d cubes, %d boxes, %d hulls of 8-20 faces), %d "
              "overlapping, %d within 1e-4 of touching\n", t.total, kinds[0], kinds[1], kinds[2],
              overlapping, near_touching);
  std::printf("unscaled, |s* - 1| > 1e-6 (%d pairs): GJK agrees %d, MPR agrees %d\n", t.decided,
              t.agree_gjk, t.agree_mpr);
  std::printf("scaled by s*(1 - 1e-6): separated GJK %d, MPR %d; by s*(1 + 1e-6): intersecting "
              "GJK %d, MPR %d (of %d)\n", t.sep_gjk, t.sep_mpr, t.hit_gjk, t.hit_mpr, t.total);
  CHECK(t.total == kPairs);
  CHECK(t.decided >= 2000);
  CHECK(t.agree_gjk == t.decided);
  CHECK(t.agree_mpr == t.decided);
  CHECK(t.sep_gjk == t.total && t.hit_gjk == t.total);
  CHECK(t.sep_mpr == t.total && t.hit_mpr == t.total);
  return check::summary("test_scale_factor_ccd");
}
