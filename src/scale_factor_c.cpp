// The keep-out part of the C API (mpc3.h): polytopes and the minimum common scaling factor
// (include/mpc3/scale_factor.hpp) at the static face capacity MPC3_MAX_FACES.
#include <cmath>

#include "capi_impl.hpp"

template mpc3::ScaleFactorResult<MPC3_MAX_FACES, MPC3_MAX_FACES, double> mpc3::scale_factor(
    const mpc3::capi::Poly&, const mpc3::Pose<double>&, const mpc3::capi::Poly&,
    const mpc3::Pose<double>&, int, bool, mpc3::ScaleFactorBasis*);

namespace {

using mpc3::capi::make_polytope;
using mpc3::capi::polytope_from_struct;
using mpc3::capi::pose_from_quaternion;
using Poly = mpc3::capi::Poly;
constexpr int kFaces = MPC3_MAX_FACES;
static_assert(MPC3_MIN_FACES == 4, "mpc3::Polytope needs at least 4 faces");
using PoseD = mpc3::Pose<double>;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

bool finite(const double* v, int n) { return mpc3::capi::finite_array(v, n); }

bool pose_from_rotation(const double* position, const double* rotation, PoseD& out) {
  if (!finite(position, 3) || !finite(rotation, 9)) return false;
  Mat3 R;
  R << rotation[0], rotation[1], rotation[2], rotation[3], rotation[4], rotation[5], rotation[6],
      rotation[7], rotation[8];
  out = PoseD(Vec3(position[0], position[1], position[2]), R);
  return out.valid();
}

void write_polytope(const Poly& p, mpc3_polytope* out) {
  out->num_faces = p.num_faces();
  for (int j = 0; j < kFaces; ++j) {
    for (int k = 0; k < 3; ++k) out->normals[3 * j + k] = p.normals()(j, k);
    out->offsets[j] = p.offsets()(j);
  }
}

mpc3_status solve(const Poly& chaser, const PoseD& pose_c, const Poly& target,
                  const PoseD& pose_t, mpc3_scale_factor_result* out) {
  const auto r = mpc3::scale_factor(chaser, pose_c, target, pose_t, MPC3_SCALE_MAX_ITERATIONS);
  // kInvalidData cannot come back here (everything was checked), but keep "nothing changed".
  if (r.status == mpc3::Status::kInvalidData) return MPC3_INVALID_DATA;
  out->status = static_cast<int>(r.status);
  out->s = r.s;
  for (int k = 0; k < 3; ++k) {
    out->p[k] = r.witness(k);
    out->dr_c[k] = r.ds_dr_chaser(k);
    out->dr_t[k] = r.ds_dr_target(k);
    out->dphi_c[k] = r.ds_dphi_chaser(k);
    out->dphi_t[k] = r.ds_dphi_target(k);
  }
  for (int j = 0; j < kFaces; ++j) {
    out->z_c[j] = r.z_chaser(j);
    out->z_t[j] = r.z_target(j);
  }
  out->iterations = r.iterations;
  out->flags = r.flags;
  return static_cast<mpc3_status>(r.status);
}

}  // namespace

extern "C" {

mpc3_status mpc3_polytope_from_halfspaces(const double* A, const double* b, int faces,
                                          mpc3_polytope* out) {
  if (!A || !b || !out) return MPC3_NULL_ARGUMENT;
  Poly p;
  if (!make_polytope(A, b, faces, p)) return MPC3_INVALID_DATA;
  write_polytope(p, out);
  return MPC3_OPTIMAL;
}

mpc3_status mpc3_polytope_box(const double* half_extents, mpc3_polytope* out) {
  if (!half_extents || !out) return MPC3_NULL_ARGUMENT;
  if (!finite(half_extents, 3)) return MPC3_INVALID_DATA;
  const Poly p = Poly::box(Vec3(half_extents[0], half_extents[1], half_extents[2]));
  if (!p.valid()) return MPC3_INVALID_DATA;
  write_polytope(p, out);
  return MPC3_OPTIMAL;
}

mpc3_status mpc3_scale_factor(const double* A_c, const double* b_c, int faces_c,
                              const double* pose_c, const double* A_t, const double* b_t,
                              int faces_t, const double* pose_t, mpc3_scale_factor_result* out) {
  if (!A_c || !b_c || !pose_c || !A_t || !b_t || !pose_t || !out) return MPC3_NULL_ARGUMENT;
  Poly chaser, target;
  PoseD pc, pt;
  if (!make_polytope(A_c, b_c, faces_c, chaser) || !make_polytope(A_t, b_t, faces_t, target) ||
      !pose_from_quaternion(pose_c, pc) || !pose_from_quaternion(pose_t, pt))
    return MPC3_INVALID_DATA;
  return solve(chaser, pc, target, pt, out);
}

mpc3_status mpc3_scale_factor_rotation(const double* A_c, const double* b_c, int faces_c,
                                       const double* position_c, const double* rotation_c,
                                       const double* A_t, const double* b_t, int faces_t,
                                       const double* position_t, const double* rotation_t,
                                       mpc3_scale_factor_result* out) {
  if (!A_c || !b_c || !position_c || !rotation_c || !A_t || !b_t || !position_t || !rotation_t ||
      !out)
    return MPC3_NULL_ARGUMENT;
  Poly chaser, target;
  PoseD pc, pt;
  if (!make_polytope(A_c, b_c, faces_c, chaser) || !make_polytope(A_t, b_t, faces_t, target) ||
      !pose_from_rotation(position_c, rotation_c, pc) ||
      !pose_from_rotation(position_t, rotation_t, pt))
    return MPC3_INVALID_DATA;
  return solve(chaser, pc, target, pt, out);
}

mpc3_status mpc3_scale_factor_polytopes(const mpc3_polytope* chaser, const double* pose_c,
                                        const mpc3_polytope* target, const double* pose_t,
                                        mpc3_scale_factor_result* out) {
  if (!chaser || !pose_c || !target || !pose_t || !out) return MPC3_NULL_ARGUMENT;
  Poly c, t;
  PoseD pc, pt;
  if (!polytope_from_struct(*chaser, c) || !polytope_from_struct(*target, t) ||
      !pose_from_quaternion(pose_c, pc) || !pose_from_quaternion(pose_t, pt))
    return MPC3_INVALID_DATA;
  return solve(c, pc, t, pt, out);
}

}  // extern "C"
