// Keep-out constraints for the controller (paper Sec. IV "Keep-Out-Constraint"; DESIGN.md
// section 4): options, the scene of one step, and the search for the nodes that need a row.
//
// The chaser (a polytope with the attitude it holds over the horizon) must keep its scaling factor
// s >= s_thr against each obstacle. With both attitudes fixed, s is the gauge of the Minkowski
// difference evaluated at the relative position d = r_c - r_o: convex and positively
// 1-homogeneous, so for the gradient g = ds/dr_c at any d_k,  s(d) >= g . d  for every d, with
// equality at d_k. The row  g . (r(tau_k) - r_o) >= s_thr  is therefore exact where it was
// linearised and conservative everywhere: a plan that satisfies it has s >= s_thr at that node
// (up to the slack: the row is soft, so the QP stays feasible when the chaser cannot get out in
// time).
//
// One step (Controller::step with a scene): solve without keep-out rows; evaluate s at the
// positions of the plan at the Chebyshev nodes; for nodes with s < s_thr add the rows; re-solve.
// Repeated up to `passes` times: the corrected plan can move other nodes into the region. (After
// a step with rows, the first solve and the first re-solve each start from the working set they
// ended with on that step: Controller::step.)
//
// Where the rows are. At the nodes; with a sample-mean control under ConstraintPoints::kFlown
// (the defaults once control_period > 0) not at the nodes within the first period (t0, t0 + Ts)
// but at the sample point instead: x0 + v0 Ts + Ts (v(t0 + Ts) - v0) / 2, where the hold of the
// applied control flies to (exact, linear in alpha). A node 0.38 s ahead of a 0.5 s period
// is a point the hold never flies through, and a row there pinned the plan to it: gliding along
// a face at s_thr the applied control took turns from step to step (test_keepout's
// sample_point_rows_are_where_the_hold_flies). An obstacle on a path is placed at the sample
// point by interpolating linearly in time from its pose to the path's first node after t0 + Ts.
//
// Where to linearise. Any point gives a conservative row; the gradient only depends on which
// facet cone of the Minkowski difference the point lies in. At the violating node itself (the
// paper's reading; from_previous_plan = false) a node deep inside takes the facet it crossed to,
// and the chaser tends to stall on a face. With from_previous_plan (default) the row of node k
// is linearised where the previous step's plan had node k, when s was larger there: that is the
// facet the chaser is moving along, so it slides around corners. Neither escapes a goal straight
// behind a face (the projection of the goal onto the row's half-space is in front of the face):
// the chaser then stops there with s near s_thr, safe but short of the goal. Route around with
// guidance (waypoints), as the paper's multi-mode guidance does. An
// obstacle is considered only while the chaser's current position is within activation_radius
// of it (the paper switches keep-out on inside 0.4 m). The rows have a static capacity (a
// Controller template parameter); when more nodes want a row than fit, those with the smallest s
// get one and the others are counted in StepResult::keepout_dropped.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "polytope.hpp"
#include "scale_factor.hpp"

namespace mpc3 {

template <typename Scalar = double>
struct KeepOutOptions {
  bool enabled = false;
  Scalar threshold = Scalar(1.5);  // s_thr (paper: 1.5, a margin for pose errors)
  Scalar activation_radius = std::numeric_limits<Scalar>::infinity();  // |r_c - r_o| [m]
  Scalar softness = Scalar(0.1);   // s may fall below s_thr by softness * slack; 0: hard
  int passes = 2;                  // evaluate-and-re-solve rounds per step, >= 1
  bool from_previous_plan = true;  // linearise at the previous plan's node if it has larger s
  int lp_iterations = 100;         // iteration cap of each scale-factor LP

  bool valid() const {
    return std::isfinite(threshold) && threshold > 0 && !std::isnan(activation_radius) &&
           activation_radius >= 0 && std::isfinite(softness) && softness >= 0 && passes >= 1 &&
           lp_iterations >= 1;
  }
};

// The geometry of one step: the chaser's polytope and attitude (world from body, held over the
// horizon; its position comes from the plan) and `count` obstacles with their poses.
//
// Moving obstacles (another vehicle): obstacle_paths, if set, holds each obstacle's predicted
// position at the plan's N+1 nodes, count x (N+1) x 3 scalars (obstacle-major, then node k at
// t0 + h (tau_k + 1), then x, y, z), e.g. from that vehicle's own plan. Node k's row is then
// linearised against the obstacle where it will be at that node's time, and it is exact and
// conservative there as for a fixed obstacle (the attitude stays that of the pose). The pose's
// position is where the obstacle is now; an obstacle is considered while the chaser is within
// activation_radius of it now or of any of its node positions. Null: every obstacle stays at its
// pose over the horizon.
template <int Fc, int Fo, typename Scalar = double>
struct KeepOutScene {
  const Polytope<Fc, Scalar>* chaser = nullptr;
  Eigen::Matrix<Scalar, 3, 3> chaser_attitude = Eigen::Matrix<Scalar, 3, 3>::Identity();
  const Polytope<Fo, Scalar>* obstacles = nullptr;
  const Pose<Scalar>* obstacle_poses = nullptr;
  int count = 0;
  const Scalar* obstacle_paths = nullptr;  // count x (N+1) x 3, or null (see above)
  // Optional (both or neither): Polytope::circumradius() of the chaser and of each obstacle. Then
  // a node farther than s_thr (r_c + r_o) from an obstacle is known to have s >= s_thr and
  // needs no LP (s >= |d| / (r_c + r_o): the scaled bodies lie in balls of s r_c and s r_o).
  Scalar chaser_radius = 0;
  const Scalar* obstacle_radii = nullptr;

  // `nodes` = N+1 of the controller (the length of each obstacle path).
  bool valid(int nodes) const {
    if (!chaser || !chaser->valid() || count < 0 || (count > 0 && (!obstacles || !obstacle_poses)))
      return false;
    if (obstacle_paths)
      for (int i = 0; i < 3 * nodes * count; ++i)
        if (!std::isfinite(obstacle_paths[i])) return false;
    if (obstacle_radii) {
      if (!(std::isfinite(chaser_radius) && chaser_radius > 0)) return false;
      for (int i = 0; i < count; ++i)
        if (!(std::isfinite(obstacle_radii[i]) && obstacle_radii[i] > 0)) return false;
    }
    if (!Pose<Scalar>(Eigen::Matrix<Scalar, 3, 1>::Zero(), chaser_attitude).valid()) return false;
    for (int i = 0; i < count; ++i)
      if (!obstacles[i].valid() || !obstacle_poses[i].valid()) return false;
    return true;
  }
};

// A point of the plan that wants a keep-out row: s there and g = ds/dr_c there. node < N + 1: a
// node; node = N + 1: the sample point (where the hold reaches at t0 + Ts; see above).
template <typename Scalar>
struct KeepOutCandidate {
  Scalar s = 0;
  Scalar g[3] = {0, 0, 0};
  int obstacle = 0, node = 0;
};

// Keeps the `capacity` (<= Capacity) candidates of smallest s (ties: first found), sorted by s;
// counts the others in `overflow`.
template <typename Scalar, int Capacity>
struct KeepOutShortlist {
  static constexpr int kStore = Capacity > 0 ? Capacity : 1;
  KeepOutCandidate<Scalar> items[kStore];
  int size = 0, capacity = Capacity, overflow = 0;

  void offer(const KeepOutCandidate<Scalar>& c) {
    const int cap = capacity < Capacity ? capacity : Capacity;
    if (cap <= 0) {
      ++overflow;
      return;
    }
    if (size >= cap) {
      ++overflow;
      if (!(c.s < items[cap - 1].s)) return;
      size = cap - 1;  // the largest s makes room
    }
    int i = size++;
    for (; i > 0 && i < kStore && c.s < items[i - 1].s; --i) items[i] = items[i - 1];
    items[i] = c;
  }
};

}  // namespace mpc3
