// Convex polytopes {y : A y <= b} in a body frame, and rigid-body poses, for the keep-out
// constraint (DESIGN.md section 4).
//
// A polytope is stored with unit face normals: each row (a_j, b_j) is divided by |a_j| on
// construction. The set is unchanged, b_j becomes the distance of face j from the body origin, and
// the solver's tolerances are lengths. The multipliers reported by scale_factor() refer to these
// normalised rows. F is a capacity: a Polytope<20> can hold a 6-face box (num_faces() = 6), so one
// type serves every body of a scene.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products, Quaternion
#include <cmath>
#include <limits>

#include "scaling.hpp"  // all_finite

namespace mpc3 {

template <typename S>
struct GeometryTolerances;
template <>
struct GeometryTolerances<double> {
  static constexpr double quaternion_norm = 1e-6;  // | |q| - 1 | allowed before a pose is rejected
  static constexpr double rotation = 1e-6;         // max |R'R - I| of a rotation matrix
  static constexpr double bounded = 1e-9;          // least max_j a_j.d over unit d (see bounded())
};
template <>
struct GeometryTolerances<float> {
  static constexpr float quaternion_norm = 1e-4f;
  static constexpr float rotation = 1e-4f;
  static constexpr float bounded = 1e-5f;
};

// Why a polytope was rejected (kNone: valid).
enum class PolytopeDefect : int {
  kNone = 0,
  kFaceCount = 1,         // fewer than 4 or more than F faces
  kNonFinite = 2,         // a NaN or infinity in A or b
  kZeroNormal = 3,        // a row of A is zero
  kNonPositiveOffset = 4, // b_j <= 0: the body origin (the scaling centre) is not strictly inside
  kUnbounded = 5,         // the normals do not positively span R^3
};

template <int F, typename Scalar = double>
class Polytope {
  static_assert(F >= 4, "a bounded polytope in R^3 has at least 4 faces");

 public:
  static constexpr int kMaxFaces = F;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Normals = Eigen::Matrix<Scalar, F, 3, Eigen::RowMajor>;
  using Offsets = Eigen::Matrix<Scalar, F, 1>;

  Polytope() = default;  // no faces: invalid until built by a factory

  // The box |y_i| <= h_i (needs F >= 6). Faces in the order +x, -x, +y, -y, +z, -z.
  static Polytope box(const Vec3& half_extents) {
    static_assert(F >= 6, "a box has 6 faces");
    Scalar a[18] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    Scalar b[6];
    for (int i = 0; i < 3; ++i) b[2 * i] = b[2 * i + 1] = half_extents(i);
    return from_halfspaces(a, b, 6);
  }

  // n half-spaces a_j . y <= b_j, a row-major n x 3 (a[3j..3j+2] = a_j). Check valid().
  static Polytope from_halfspaces(const Scalar* a, const Scalar* b, int n) {
    Polytope p;
    p.defect_ = p.build(a, b, n);
    return p;
  }
  template <typename DA, typename DB>
  static Polytope from_halfspaces(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& b) {
    Polytope p;
    const int n = static_cast<int>(A.rows());
    if (A.cols() != 3 || b.size() != n || n < 4 || n > F) {
      p.defect_ = PolytopeDefect::kFaceCount;
      return p;
    }
    Scalar a[3 * F], c[F];
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < 3; ++k) a[3 * j + k] = A(j, k);
      c[j] = b(j);
    }
    p.defect_ = p.build(a, c, n);
    return p;
  }

  bool valid() const { return defect_ == PolytopeDefect::kNone; }
  PolytopeDefect defect() const { return defect_; }
  int num_faces() const { return n_; }
  // Rows beyond num_faces() are zero.
  const Normals& normals() const { return a_; }
  const Offsets& offsets() const { return b_; }

  // The largest distance of a point of the body from its origin (the radius of the smallest ball
  // about the origin that holds it): the farthest vertex, by enumerating the vertices (every
  // triple of faces with independent normals whose intersection satisfies all faces). O(F^3):
  // call it once per body, not per step. 0 for an invalid polytope.
  Scalar circumradius() const {
    using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
    Scalar r2 = 0;
    const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
    for (int i = 0; i < n_; ++i)
      for (int j = i + 1; j < n_; ++j)
        for (int k = j + 1; k < n_; ++k) {
          Mat3 m;
          m.row(0) = a_.row(i), m.row(1) = a_.row(j), m.row(2) = a_.row(k);
          const Scalar det = m.determinant();
          if (!(std::fabs(det) > tol)) continue;
          const Vec3 y = m.inverse() * Vec3(b_(i), b_(j), b_(k));
          bool inside = true;
          for (int f = 0; f < n_ && inside; ++f)
            inside = a_.row(f).dot(y) <= b_(f) * (1 + Scalar(1e3) * tol) + tol;
          if (inside) r2 = std::fmax(r2, y.squaredNorm());
        }
    return std::sqrt(r2);
  }

 private:
  PolytopeDefect build(const Scalar* a, const Scalar* b, int n) {
    n_ = 0;
    a_.setZero();
    b_.setZero();
    if (n < 4 || n > F) return PolytopeDefect::kFaceCount;
    for (int j = 0; j < n; ++j) {
      // NOLINTNEXTLINE(bugprone-implicit-widening-of-multiplication-result): j < F, no overflow
      const Vec3 aj(a[3 * j], a[3 * j + 1], a[3 * j + 2]);
      if (!(aj.allFinite() && std::isfinite(b[j]))) return PolytopeDefect::kNonFinite;
      const Scalar len = aj.norm();
      if (!(len > 0) || !std::isfinite(len)) return PolytopeDefect::kZeroNormal;
      if (!(b[j] > 0)) return PolytopeDefect::kNonPositiveOffset;
      a_.row(j) = (aj / len).transpose();
      b_(j) = b[j] / len;
      if (!(b_(j) > 0) || !std::isfinite(b_(j))) return PolytopeDefect::kNonPositiveOffset;
    }
    n_ = n;
    if (!bounded()) {
      n_ = 0;
      a_.setZero();
      b_.setZero();
      return PolytopeDefect::kUnbounded;
    }
    return PolytopeDefect::kNone;
  }

  // {A y <= b} with b > 0 is bounded iff its recession cone {d : A d <= 0} is {0}, i.e. the
  // normals positively span R^3. If the cone is not {0} it either contains a line (then all
  // normals lie in a plane, whose normal is the cross product of any two non-parallel normals) or
  // is pointed, and then its extreme rays lie on two independent planes a_j.d = 0, so they are
  // +-(a_j x a_k). Checking these candidates is exact; the tolerance rejects polytopes so thin in
  // some direction that their extent would be ~ b / tolerance.
  bool bounded() const {
    const Scalar tol = GeometryTolerances<Scalar>::bounded;
    bool any_pair = false;
    for (int j = 0; j < n_; ++j)
      for (int k = j + 1; k < n_; ++k) {
        Vec3 d = a_.row(j).transpose().cross(a_.row(k).transpose());
        const Scalar len = d.norm();
        if (!(len > Scalar(1e3) * tol)) continue;  // (nearly) parallel normals: no candidate
        any_pair = true;
        d /= len;
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          Scalar most = -1;
          for (int i = 0; i < n_; ++i) {
            const Scalar v = Scalar(sgn) * a_.row(i).dot(d.transpose());
            most = v > most ? v : most;
          }
          if (most <= tol) return false;  // every face recedes along sgn * d
        }
      }
    return any_pair;  // all normals parallel: unbounded in the plane orthogonal to them
  }

  Normals a_ = Normals::Zero();
  Offsets b_ = Offsets::Zero();
  int n_ = 0;
  PolytopeDefect defect_ = PolytopeDefect::kFaceCount;
};

// The pose of a body: a body-frame point y is at position + rotation * y in the world frame.
template <typename Scalar = double>
struct Pose {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;

  Vec3 position = Vec3::Zero();
  Mat3 rotation = Mat3::Identity();

  Pose() = default;
  Pose(const Vec3& r, const Mat3& R) : position(r), rotation(R) {}

  // From a Hamilton unit quaternion (w, x, y, z), body to world. A quaternion whose norm differs
  // from 1 by more than GeometryTolerances::quaternion_norm (or is not finite) is rejected: the
  // rotation is set to NaN, so valid() is false and scale_factor() returns kInvalidData. Within
  // the tolerance it is normalised, so the rotation is orthonormal to rounding.
  static Pose from_quaternion(const Vec3& r, Scalar w, Scalar x, Scalar y, Scalar z) {
    Pose p;
    p.position = r;
    const Scalar n = std::sqrt(w * w + x * x + y * y + z * z);
    if (!(std::isfinite(n) && std::fabs(n - 1) <= GeometryTolerances<Scalar>::quaternion_norm)) {
      p.rotation.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
      return p;
    }
    p.rotation = Eigen::Quaternion<Scalar>(w / n, x / n, y / n, z / n).toRotationMatrix();
    return p;
  }

  // Finite, and the rotation is proper and orthonormal to GeometryTolerances::rotation.
  // R'R - I by its six distinct entries and det R as the columns' triple product, and the
  // finiteness without Eigen's per-entry branches: a keep-out step checks every pose it is given,
  // and with the full products the check was 5 % of bench_keepout's loop (x86 instructions).
  bool valid() const {
    if (!(all_finite(position) && all_finite(rotation))) return false;
    const auto c0 = rotation.col(0), c1 = rotation.col(1), c2 = rotation.col(2);
    const Scalar e[6] = {c0.squaredNorm() - 1, c1.squaredNorm() - 1, c2.squaredNorm() - 1,
                         c0.dot(c1),           c0.dot(c2),           c1.dot(c2)};
    for (const Scalar x : e)
      if (!(std::fabs(x) <= GeometryTolerances<Scalar>::rotation)) return false;
    return c0.dot(c1.cross(c2)) > 0;
  }
};

}  // namespace mpc3
