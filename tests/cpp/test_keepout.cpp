// Keep-out constraints in the controller (keepout.hpp): closed loops past an obstacle that sits on
// the straight path (collision without keep-out, s >= 1 on a fine time grid with it), the rows'
// exactness and conservativeness, warm = cold, the capacity rule, the switches, invalid input, no
// heap, and single precision.
#include <mpc3/mpc3.hpp>

#include <cmath>
#include <cstdio>

#include "check.hpp"
#ifndef MPC3_MALLOC_TRAP  // the M7 build links a malloc trap instead (firmware/qemu)
#include "alloc_counter.hpp"
#endif

namespace {

template <typename S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Mat3 = Eigen::Matrix<S, 3, 3>;

template <typename S>
Mat3<S> rot_z(double deg) {
  const double a = deg * 3.14159265358979323846 / 180;
  Mat3<double> r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r.cast<S>();
}

// The docking limits of the paper (Sec. IV): |v| <= 0.02 m/s (softness 0.1), |u| <= 0.01
// (softness 0.01), horizon 10 s.
template <typename C>
typename C::Opts docking_options() {
  typename C::Opts o;
  o.horizon = 10;
  o.u_min.setConstant(-0.01), o.u_max.setConstant(0.01), o.u_softness.setConstant(0.01);
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  return o;
}

// A chaser cube (half 5 cm) and an obstacle cube (half 10 cm), both with their own attitudes.
template <typename S>
struct Scene {
  mpc3::Polytope<6, S> chaser = mpc3::Polytope<6, S>::box(Vec3<S>::Constant(S(0.05)));
  mpc3::Polytope<6, S> obstacle = mpc3::Polytope<6, S>::box(Vec3<S>::Constant(S(0.1)));
  mpc3::Pose<S> obstacle_pose;
  mpc3::KeepOutScene<6, 6, S> scene;
  Scene(const Vec3<S>& at, const Mat3<S>& obstacle_attitude, const Mat3<S>& chaser_attitude) {
    obstacle_pose = mpc3::Pose<S>(at, obstacle_attitude);
    scene.chaser = &chaser;
    scene.chaser_attitude = chaser_attitude;
    scene.obstacles = &obstacle;
    scene.obstacle_poses = &obstacle_pose;
    scene.count = 1;
  }
  double s_at(const Vec3<S>& r) const {
    const auto f = mpc3::scale_factor(chaser, mpc3::Pose<S>(r, scene.chaser_attitude), obstacle,
                                      obstacle_pose);
    return double(f.s);
  }
};

struct Run {
  double min_s = 1e300;  // over the applied trajectory, 20 points per step
  double final_error = 0;
  int max_rows = 0, dropped = 0, max_iterations = 0, failures = 0;
};

// Closed loop: the first control of each plan held for Ts = 0.5 s on the double integrator (zero-
// order hold, exact), s checked at 20 points of each interval.
template <typename C, typename S>
Run closed_loop(C& c, const Scene<S>& sc, const Vec3<S>& start, const Vec3<S>& goal, int steps,
                bool keepout = true) {
  Run out;
  Vec3<S> x = start, v = Vec3<S>::Zero();
  const S dt = S(0.5);
  for (int k = 0; k < steps; ++k) {
    const auto r = keepout ? c.step(x, v, goal, Vec3<S>::Zero(), sc.scene)
                           : c.step(x, v, goal, Vec3<S>::Zero());
    if (r.status != mpc3::Status::kOptimal) ++out.failures;
    if (r.keepout_rows > out.max_rows) out.max_rows = r.keepout_rows;
    if (r.iterations > out.max_iterations) out.max_iterations = r.iterations;
    out.dropped += r.keepout_dropped;
    const Vec3<S> u = r.control;
    for (int j = 0; j < 20; ++j) {
      const S t = dt * S(j) / 20;
      const double s = sc.s_at(x + v * t + S(0.5) * u * t * t);
      if (s < out.min_s) out.min_s = s;
    }
    x += v * dt + S(0.5) * u * dt * dt;
    v += u * dt;
  }
  out.final_error = double((x - goal).norm());
  return out;
}

using C4 = mpc3::Controller<3, 3, double, 4>;

mpc3::KeepOutOptions<double> enabled() {
  mpc3::KeepOutOptions<double> k;
  k.enabled = true;
  return k;
}

void print(const char* what, const Run& r) {
  std::printf("  %-44s min s %.4f  final error %.4f m  rows <= %d  dropped %d  iterations <= %d\n",
              what, r.min_s, r.final_error, r.max_rows, r.dropped, r.max_iterations);
}

// The straight path to the goal crosses the obstacle: without keep-out the chaser collides, with
// it s stays >= 1 (in fact near s_thr = 1.5 minus the softness allowance) and it reaches the goal,
// unless the goal lies in the obstacle's shadow: then the linearised row is a plane that holds the
// chaser in front (keepout.hpp), still safe.
void avoids_obstacle_on_straight_path() {
  struct Case {
    const char* name;
    Vec3<double> start, goal, obstacle;
    double obstacle_deg, chaser_deg;
    bool gets_past;  // false: the goal is in the obstacle's shadow and the chaser stops in front
  } cases[] = {
      {"planar, axis-aligned", {0, 0, 0}, {0.6, 0.6, 0}, {0.3, 0.32, 0}, 0, 0, true},
      {"3-D offset goal", {0, 0, 0}, {0.6, 0.5, 0.1}, {0.3, 0.3, 0.03}, 0, 0, true},
      {"rotated obstacle and chaser", {0, 0, 0}, {0.6, 0.6, 0.05}, {0.3, 0.33, 0.02}, 15, -10, true},
      {"detour to the side", {0, 0, 0}, {0.8, 0.5, 0}, {0.5, 0.22, 0}, 0, 0, true},
      {"rotated, goal in the shadow", {0, 0, 0}, {0.6, 0.6, 0.05}, {0.3, 0.33, 0.02}, 30, 0, false},
      {"goal straight behind a face", {0, 0, 0}, {1, 0, 0}, {0.5, 0.02, 0}, 0, 0, false},
  };
  for (const auto& cs : cases) {
    Scene<double> sc(cs.obstacle, rot_z<double>(cs.obstacle_deg), rot_z<double>(cs.chaser_deg));
    C4 plain, guarded;
    CHECK(plain.configure(docking_options<C4>()) == mpc3::Status::kOptimal);
    CHECK(guarded.configure(docking_options<C4>()) == mpc3::Status::kOptimal);
    CHECK(guarded.set_keepout(enabled()) == mpc3::Status::kOptimal);
    const Run a = closed_loop(plain, sc, cs.start, cs.goal, 800, false);
    const Run b = closed_loop(guarded, sc, cs.start, cs.goal, 800);
    std::printf("%s\n", cs.name);
    print("without keep-out", a);
    print("with keep-out", b);
    CHECK(a.failures == 0 && b.failures == 0);
    CHECK(a.min_s < 1);           // the straight path collides
    CHECK(b.min_s >= 1);          // keep-out holds on the fine grid
    CHECK(b.min_s >= 1.3);        // and keeps most of the s_thr = 1.5 margin
    CHECK(b.max_rows > 0);
    if (cs.gets_past) CHECK(b.final_error < 0.01);  // and still gets there
  }
}

// Two obstacles of different shapes, both on the straight path: each is kept out (the rows carry
// the index of the obstacle they belong to).
void two_obstacles() {
  using C8 = mpc3::Controller<3, 3, double, 8>;
  const auto chaser = mpc3::Polytope<6, double>::box(Vec3<double>::Constant(0.05));
  const mpc3::Polytope<6, double> obstacles[2] = {
      mpc3::Polytope<6, double>::box(Vec3<double>::Constant(0.1)),
      mpc3::Polytope<6, double>::box(Vec3<double>(0.08, 0.15, 0.08))};
  const mpc3::Pose<double> poses[2] = {
      mpc3::Pose<double>(Vec3<double>(0.3, 0.32, 0), Mat3<double>::Identity()),
      mpc3::Pose<double>(Vec3<double>(0.75, 0.85, 0.02), rot_z<double>(20))};
  mpc3::KeepOutScene<6, 6, double> scene;
  scene.chaser = &chaser, scene.obstacles = obstacles, scene.obstacle_poses = poses, scene.count = 2;
  const Vec3<double> goal(1.0, 1.1, 0);
  for (int guarded = 0; guarded < 2; ++guarded) {
    C8 c;
    c.configure(docking_options<C8>());
    auto k = enabled();
    k.enabled = guarded == 1;
    c.set_keepout(k);
    Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
    double min_s[2] = {1e300, 1e300};
    bool rows_name_obstacles = true, seen[2] = {false, false};
    int failures = 0;
    for (int step = 0; step < 1000; ++step) {
      const auto r = c.step(x, v, goal, Vec3<double>::Zero(), scene);
      failures += r.status != mpc3::Status::kOptimal;
      for (int i = 0; i < r.keepout_rows; ++i) {
        const int o = c.keepout_row(i).obstacle;
        rows_name_obstacles = rows_name_obstacles && (o == 0 || o == 1);
        if (o == 0 || o == 1) seen[o] = true;
      }
      for (int j = 0; j < 20; ++j) {
        const double t = 0.025 * j;
        const Vec3<double> p = x + v * t + 0.5 * r.control * t * t;
        for (int o = 0; o < 2; ++o)
          min_s[o] = std::fmin(min_s[o], double(mpc3::scale_factor(chaser, mpc3::Pose<double>(p, Mat3<double>::Identity()),
                                                                   obstacles[o], poses[o]).s));
      }
      x += 0.5 * v + 0.125 * r.control;
      v += 0.5 * r.control;
    }
    std::printf("two obstacles, keep-out %s: min s %.4f and %.4f, final error %.2e m\n",
                guarded ? "on" : "off", min_s[0], min_s[1], (x - goal).norm());
    CHECK(failures == 0);
    if (guarded) {
      CHECK(min_s[0] >= 1.3 && min_s[1] >= 1.3);
      CHECK(rows_name_obstacles && seen[0] && seen[1]);
      CHECK((x - goal).norm() < 0.01);
    } else {
      CHECK(min_s[0] < 1 && min_s[1] < 1);  // the straight path hits both
    }
  }
}

// Every row is exact where it was linearised from (g . d = s at that point, s is 1-homogeneous)
// and conservative: the final plan satisfies its rows up to the slack, and then s >= s_thr -
// softness * slack at those nodes (s(d) >= g . d for any d).
void rows_are_conservative() {
  Scene<double> sc({0.3, 0.32, 0}, rot_z<double>(20), Mat3<double>::Identity());
  C4 c;
  c.configure(docking_options<C4>());
  const auto ko = enabled();
  c.set_keepout(ko);
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
  const Vec3<double> goal(0.6, 0.6, 0);
  int rows_checked = 0;
  double worst_row = 0, worst_s = 0;
  for (int k = 0; k < 300; ++k) {
    const auto r = c.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    CHECK(r.status == mpc3::Status::kOptimal);
    const auto& p = c.plan();
    const double allowance = ko.softness * p.slack;
    for (int i = 0; i < r.keepout_rows; ++i) {
      const auto& row = c.keepout_row(i);
      const double t = p.half_horizon * (mpc3::cheb::node(row.node, C4::kCoeffs) + 1);
      const Vec3<double> d = p.position(t) - sc.obstacle_pose.position;
      const Vec3<double> g(row.g[0], row.g[1], row.g[2]);
      const double held = g.dot(d) - (ko.threshold - allowance);  // >= 0: the row holds
      const double s = sc.s_at(p.position(t));
      worst_row = std::fmin(worst_row, held);
      worst_s = std::fmin(worst_s, s - g.dot(d));  // >= 0: conservative
      ++rows_checked;
    }
    x += v * 0.5 + 0.125 * r.control;
    v += 0.5 * r.control;
  }
  std::printf("rows checked %d: worst row residual %.3g, worst s - g.d %.3g\n", rows_checked,
              worst_row, worst_s);
  CHECK(rows_checked > 20);
  CHECK(worst_row >= -1e-9);
  CHECK(worst_s >= -1e-9);
}

// With one pass, each row's s is the scale factor at its node of the plan solved without
// keep-out rows: the controller's own evaluation of the nodes' positions (node_positions) agrees
// with Plan::position on a controller without keep-out, which solves the same QP. And the rows
// are exactly the nodes with s < s_thr there (capacity 4 holds them all): the nodes whose LP the
// controller skips, because an earlier LP's gradient bounds s above s_thr, are the ones that
// need no row.
void rows_are_found_at_the_plans_nodes() {
  Scene<double> sc({0.3, 0.32, 0}, rot_z<double>(20), rot_z<double>(-10));
  C4 c;
  mpc3::Controller<3, 3> plain;
  c.configure(docking_options<C4>());
  plain.configure(docking_options<mpc3::Controller<3, 3>>());
  auto ko = enabled();
  ko.passes = 1;
  c.set_keepout(ko);
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
  const Vec3<double> goal(0.6, 0.6, 0);
  int rows_checked = 0, nodes_checked = 0, nodes_wrong = 0;
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    const auto r = c.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    CHECK(plain.step(x, v, goal).status == mpc3::Status::kOptimal);
    const auto& p = plain.plan();
    bool has_row[C4::kCoeffs] = {};
    for (int i = 0; i < r.keepout_rows; ++i) {
      const auto& row = c.keepout_row(i);
      const double t = p.half_horizon * (mpc3::cheb::node(row.node, C4::kCoeffs) + 1);
      worst = std::fmax(worst, std::fabs(row.s - sc.s_at(p.position(t))));
      has_row[row.node] = true;
      ++rows_checked;
    }
    for (int j = 0; j < C4::kCoeffs; ++j) {
      const double s = sc.s_at(p.position(p.half_horizon * (mpc3::cheb::node(j, C4::kCoeffs) + 1)));
      if (std::fabs(s - ko.threshold) < 1e-9) continue;  // on the threshold: either way
      nodes_wrong += has_row[j] != (s < ko.threshold);
      ++nodes_checked;
    }
    x += v * 0.5 + 0.125 * r.control;
    v += 0.5 * r.control;
  }
  std::printf("rows checked %d: worst |s of the row - s at the plan's node| %.3g; nodes checked "
              "%d, %d with a row they should not have or without one they need\n", rows_checked,
              worst, nodes_checked, nodes_wrong);
  CHECK(rows_checked > 20);
  CHECK(worst <= 1e-9);
  CHECK(nodes_checked > 1000 && nodes_wrong == 0);
}

// With a control period and the sample-mean control (ConstraintPoints::kFlown, the defaults)
// the rows are at the nodes beyond the first period and at the sample point: where the hold of
// the applied control flies to by t0 + Ts. Gliding along the obstacle's face at s_thr (the loop
// of bench_keepout, with Ts = 0.5 s), a row at the node 0.38 s ahead had pinned the plan there,
// a point the hold never flies through: the applied control took turns from step to step, the
// turns growing for a dozen steps until the working set changed (here: u_y's total variation
// over the steps with rows 0.153, 101 active-set changes, min s 1.483; now 0.092, 75 and 1.488).
// Each sample-point row holds, exactly and conservatively, at the position the hold reaches.
void sample_point_rows_are_where_the_hold_flies() {
  using C8 = mpc3::Controller<3, 3, double, 8>;
  const Scene<double> sc(Vec3<double>(0.3, 0.32, 0), Mat3<double>::Identity(), Mat3<double>::Identity());
  C8 c;
  auto o = docking_options<C8>();
  const double ts = 0.5;
  o.control_period = ts;
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const auto ko = enabled();
  CHECK(c.set_keepout(ko) == mpc3::Status::kOptimal);
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero(), last = Vec3<double>::Zero();
  const Vec3<double> goal(0.6, 0.6, 0);
  int sample_rows = 0, early_rows = 0, changes = 0, failures = 0;
  double worst_row = 0, worst_conservative = 0, variation = 0, min_s = 1e300;
  for (int k = 0; k < 400; ++k) {
    const auto r = c.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    if (r.status != mpc3::Status::kOptimal) ++failures;
    const Vec3<double> x1 = x + v * ts + 0.5 * r.control * ts * ts;  // the hold's position at t0 + Ts
    for (int i = 0; i < r.keepout_rows; ++i) {
      const auto& row = c.keepout_row(i);
      if (row.node < C8::kCoeffs) {
        early_rows += c.plan().half_horizon * (mpc3::cheb::node(row.node, C8::kCoeffs) + 1) < ts;
        continue;
      }
      const Vec3<double> g(row.g[0], row.g[1], row.g[2]), d = x1 - sc.obstacle_pose.position;
      worst_row = std::fmin(worst_row, g.dot(d) - (ko.threshold - ko.softness * c.plan().slack));
      worst_conservative = std::fmin(worst_conservative, sc.s_at(x1) - g.dot(d));
      ++sample_rows;
    }
    if (r.keepout_rows > 0) variation += std::fabs(r.control(1) - last(1)), changes += r.iterations;
    last = r.control;
    for (int j = 0; j < 20; ++j) {
      const double tj = ts * j / 20;
      min_s = std::fmin(min_s, sc.s_at(x + v * tj + 0.5 * r.control * tj * tj));
    }
    x = x1;
    v += ts * r.control;
  }
  std::printf("sample point: %d rows there (worst residual %.2e, worst s - g.d %.2e), %d at nodes "
              "within the first period; with rows the applied u_y varied by %.4f in total, %d "
              "active-set changes; min s %.4f, final error %.1e m\n", sample_rows, worst_row,
              worst_conservative, early_rows, variation, changes, min_s, (x - goal).norm());
  CHECK(failures == 0);
  CHECK(sample_rows > 20 && early_rows == 0);
  CHECK(worst_row >= -1e-9 && worst_conservative >= -1e-9);
  CHECK(variation < 0.12 && changes < 90);
  CHECK(min_s >= 1.45 && (x - goal).norm() < 1e-3);
}

// Warm-started keep-out steps give the plans of cold ones, and cheaply: a step's two QPs (without
// its keep-out rows, then with them) each start from the set the same QP ended with on the last
// step, so a step with rows needs a few active-set changes, not the 15 of starting each QP from
// the other's set (1,428 changes against 1,669 cold in the steps with rows of this loop before,
// 438 now). A step without a scene and a target jump in the loop take the other starts.
void warm_equals_cold() {
  Scene<double> sc({0.3, 0.32, 0}, Mat3<double>::Identity(), Mat3<double>::Identity());
  C4 warm, cold;
  auto o = docking_options<C4>();
  warm.configure(o);
  o.warm_start = false;
  cold.configure(o);
  warm.set_keepout(enabled());
  cold.set_keepout(enabled());
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
  Vec3<double> goal(0.6, 0.6, 0);
  double worst = 0;
  long it_warm = 0, it_cold = 0;
  int with_rows = 0;
  for (int k = 0; k < 300; ++k) {
    if (k == 200) goal = Vec3<double>(0, 0.05, 0);  // back past the obstacle: a jump
    const bool scene = k != 20;                       // one step without keep-out
    const Vec3<double> vt = Vec3<double>::Zero();
    const auto a = scene ? warm.step(x, v, goal, vt, sc.scene) : warm.step(x, v, goal);
    const auto b = scene ? cold.step(x, v, goal, vt, sc.scene) : cold.step(x, v, goal);
    CHECK(a.status == mpc3::Status::kOptimal && b.status == mpc3::Status::kOptimal);
    CHECK(a.keepout_rows == b.keepout_rows);
    worst = std::fmax(worst, (warm.plan().alpha - cold.plan().alpha).cwiseAbs().maxCoeff());
    if (a.keepout_rows > 0) it_warm += a.iterations, it_cold += b.iterations, ++with_rows;
    x += v * 0.5 + 0.125 * a.control;
    v += 0.5 * a.control;
  }
  std::printf("warm vs cold: max |alpha difference| %.3g; %d steps with keep-out rows, active-set "
              "changes %ld vs %ld\n", worst, with_rows, it_warm, it_cold);
  CHECK(worst < 1e-8);
  CHECK(with_rows > 40);
  CHECK(3 * it_warm < it_cold);
}

// Identical axes (Controller<..., K, true>): the keep-out rows' basis is stored once, and the
// steps are the per-axis controller's to the bit, rows included.
void identical_axes_step_as_per_axis() {
  using C4Same = mpc3::Controller<3, 3, double, 4, true>;
  Scene<double> sc({0.3, 0.33, 0.02}, rot_z<double>(15), rot_z<double>(-10));
  C4 per_axis;
  C4Same same;
  CHECK(per_axis.configure(docking_options<C4>()) == mpc3::Status::kOptimal);
  CHECK(same.configure(docking_options<C4Same>()) == mpc3::Status::kOptimal);
  CHECK(per_axis.set_keepout(enabled()) == mpc3::Status::kOptimal);
  CHECK(same.set_keepout(enabled()) == mpc3::Status::kOptimal);
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
  const Vec3<double> goal(0.6, 0.6, 0.05);
  int differ = 0, rows = 0;
  for (int k = 0; k < 300; ++k) {
    const auto a = per_axis.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    const auto b = same.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    differ += !(a.status == b.status && a.iterations == b.iterations && a.keepout_rows == b.keepout_rows &&
                a.control == b.control && per_axis.plan().alpha == same.plan().alpha);
    rows += a.keepout_rows;
    x += v * 0.5 + 0.125 * a.control;
    v += 0.5 * a.control;
  }
  if (!CHECK(differ == 0)) std::printf("    identical axes: %d of 300 steps differ\n", differ);
  CHECK(rows > 0);  // keep-out rows were in the solves
}

// Capacity: with room for one row the most critical node (smallest s) gets it and the rest are
// counted; the shortlist keeps the smallest s in order.
void capacity_keeps_the_most_critical() {
  mpc3::KeepOutShortlist<double, 3> list;
  const double s[] = {0.9, 0.2, 1.4, 0.5, 0.1, 1.0};
  for (int i = 0; i < 6; ++i) {
    mpc3::KeepOutCandidate<double> c;
    c.s = s[i], c.node = i;
    list.offer(c);
  }
  CHECK(list.size == 3 && list.overflow == 3);
  CHECK(list.items[0].node == 4 && list.items[1].node == 1 && list.items[2].node == 3);

  using C1 = mpc3::Controller<3, 3, double, 1>;
  Scene<double> sc({0.3, 0.32, 0}, Mat3<double>::Identity(), Mat3<double>::Identity());
  C1 c;
  c.configure(docking_options<C1>());
  c.set_keepout(enabled());
  const Run r = closed_loop(c, sc, Vec3<double>(Vec3<double>::Zero()), Vec3<double>(0.6, 0.6, 0), 400);
  print("capacity 1", r);
  CHECK(r.failures == 0);
  CHECK(r.max_rows == 1);
  CHECK(r.dropped > 0);
}

// Switched off (enabled = false): the step is the plain step, to the bit. Beyond the activation
// radius no rows are made; inside the paper's 0.4 m the run stays clear.
void switches() {
  Scene<double> sc({0.3, 0.32, 0}, Mat3<double>::Identity(), Mat3<double>::Identity());
  C4 off, far, plain;
  off.configure(docking_options<C4>());
  far.configure(docking_options<C4>());
  plain.configure(docking_options<C4>());
  auto k = enabled();
  k.activation_radius = 0.1;
  far.set_keepout(k);
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
  const Vec3<double> goal(0.6, 0.6, 0);
  bool same = true, rows_only_inside = true;
  for (int i = 0; i < 200; ++i) {
    const auto a = off.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    const auto b = far.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    const auto c = plain.step(x, v, goal);
    same = same && a.status == c.status && a.control == c.control &&
           off.plan().alpha == plain.plan().alpha;
    const double distance = (x - sc.obstacle_pose.position).norm();
    rows_only_inside = rows_only_inside && (b.keepout_rows == 0 || distance <= 0.1);
    x += v * 0.5 + 0.125 * c.control;
    v += 0.5 * c.control;
  }
  CHECK(same);
  CHECK(rows_only_inside);
  k.activation_radius = 0.4;
  C4 near;
  near.configure(docking_options<C4>());
  near.set_keepout(k);
  const Run r = closed_loop(near, sc, Vec3<double>(Vec3<double>::Zero()), goal, 800);
  print("activation radius 0.4 m", r);
  CHECK(r.min_s >= 1);
  CHECK(r.final_error < 0.01);
}

// Invalid options, scenes or states return kInvalidData and change nothing: the next good step
// equals that of a twin that never saw them.
void invalid_input_changes_nothing() {
  Scene<double> sc({0.3, 0.32, 0}, Mat3<double>::Identity(), Mat3<double>::Identity());
  C4 a, b;
  a.configure(docking_options<C4>());
  b.configure(docking_options<C4>());
  a.set_keepout(enabled());
  b.set_keepout(enabled());
  const Vec3<double> goal(0.6, 0.6, 0);
  Vec3<double> x(0.1, 0.1, 0), v(0.01, 0.01, 0);
  a.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
  b.step(x, v, goal, Vec3<double>::Zero(), sc.scene);

  auto bad = enabled();
  bad.threshold = std::nan("");
  CHECK(a.set_keepout(bad) == mpc3::Status::kInvalidData);
  bad = enabled(), bad.passes = 0;
  CHECK(a.set_keepout(bad) == mpc3::Status::kInvalidData);
  bad = enabled(), bad.softness = -1;
  CHECK(a.set_keepout(bad) == mpc3::Status::kInvalidData);
  CHECK(a.keepout().enabled && a.keepout().threshold == 1.5);
  mpc3::Controller<3, 3> no_rows;
  CHECK(no_rows.set_keepout(enabled()) == mpc3::Status::kInvalidData);
  // Without rows (K = 0) disabled options are accepted but have nothing to act on: keepout()
  // stays the defaults, disabled (the options are not stored there).
  auto disabled = enabled();
  disabled.enabled = false, disabled.threshold = 2;
  CHECK(no_rows.set_keepout(disabled) == mpc3::Status::kOptimal);
  CHECK(!no_rows.keepout().enabled && no_rows.keepout().threshold == mpc3::KeepOutOptions<double>().threshold);

  const auto invalid = [&](const mpc3::KeepOutScene<6, 6, double>& s, const Vec3<double>& xx) {
    return a.step(xx, v, goal, Vec3<double>::Zero(), s).status == mpc3::Status::kInvalidData;
  };
  mpc3::Polytope<6, double> empty;
  mpc3::Pose<double> nan_pose(Vec3<double>::Constant(std::nan("")), Mat3<double>::Identity());
  auto s1 = sc.scene;
  s1.chaser = &empty;
  CHECK(invalid(s1, x));
  auto s2 = sc.scene;
  s2.obstacle_poses = &nan_pose;
  CHECK(invalid(s2, x));
  auto s3 = sc.scene;
  s3.count = -1;
  CHECK(invalid(s3, x));
  auto s4 = sc.scene;
  s4.chaser_attitude(0, 0) = 2;  // not a rotation
  CHECK(invalid(s4, x));
  auto s5 = sc.scene;
  s5.obstacles = nullptr;
  CHECK(invalid(s5, x));
  CHECK(invalid(sc.scene, Vec3<double>(std::nan(""), 0, 0)));

  x += v * 0.5;
  const auto ra = a.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
  const auto rb = b.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
  CHECK(ra.status == mpc3::Status::kOptimal);
  CHECK(ra.control == rb.control && ra.iterations == rb.iterations &&
        a.plan().alpha == b.plan().alpha);
}

// circumradius(): exact for a box and an octahedron, 0 for an invalid polytope; and the far test
// it enables (KeepOutScene::obstacle_radii) changes no step, only skips LPs.
void circumradius_and_far_test() {
  const auto box = mpc3::Polytope<8, double>::box(Vec3<double>(0.1, 0.2, 0.3));
  CHECK_NEAR(box.circumradius(), std::sqrt(0.01 + 0.04 + 0.09), 1e-15);
  double a[24], b[8];
  for (int i = 0; i < 8; ++i) {
    a[3 * i] = i & 1 ? -1 : 1, a[3 * i + 1] = i & 2 ? -1 : 1, a[3 * i + 2] = i & 4 ? -1 : 1;
    b[i] = 2;  // |x| + |y| + |z| <= 2
  }
  using P8 = mpc3::Polytope<8, double>;
  CHECK_NEAR(P8::from_halfspaces(a, b, 8).circumradius(), 2.0, 1e-14);
  CHECK(P8().circumradius() == 0);

  Scene<double> sc({0.3, 0.32, 0}, rot_z<double>(10), Mat3<double>::Identity());
  auto fast = sc.scene;
  const double radius = sc.obstacle.circumradius();
  fast.chaser_radius = sc.chaser.circumradius();
  fast.obstacle_radii = &radius;
  C4 a1, a2;
  a1.configure(docking_options<C4>()), a2.configure(docking_options<C4>());
  a1.set_keepout(enabled()), a2.set_keepout(enabled());
  Vec3<double> x = Vec3<double>::Zero(), v = Vec3<double>::Zero();
  const Vec3<double> goal(0.6, 0.6, 0);
  bool same = true;
  int rows = 0;
  for (int k = 0; k < 400; ++k) {
    const auto r1 = a1.step(x, v, goal, Vec3<double>::Zero(), sc.scene);
    const auto r2 = a2.step(x, v, goal, Vec3<double>::Zero(), fast);
    same = same && r1.status == r2.status && r1.keepout_rows == r2.keepout_rows &&
           a1.plan().alpha == a2.plan().alpha;
    rows += r1.keepout_rows;
    x += v * 0.5 + 0.125 * r1.control;
    v += 0.5 * r1.control;
  }
  CHECK(same && rows > 0);
  const double zero = 0;
  fast.obstacle_radii = &zero;  // radii must be positive
  CHECK(a2.step(x, v, goal, Vec3<double>::Zero(), fast).status == mpc3::Status::kInvalidData);
}

void no_heap() {
#ifndef MPC3_MALLOC_TRAP
  Scene<double> sc({0.3, 0.32, 0}, Mat3<double>::Identity(), Mat3<double>::Identity());
  C4 c;
  c.configure(docking_options<C4>());
  c.set_keepout(enabled());
  alloc_counter::count() = 0;
  alloc_counter::on() = true;
  const Run r = closed_loop(c, sc, Vec3<double>(Vec3<double>::Zero()), Vec3<double>(0.6, 0.6, 0), 200);
  alloc_counter::on() = false;
  CHECK(r.max_rows > 0);
  CHECK(alloc_counter::count() == 0);
#endif
}

// Single precision (the M7's fast FPU path) keeps the obstacle out too.
void single_precision() {
  using CF = mpc3::Controller<3, 3, float, 4>;
  Scene<float> sc(Vec3<float>(0.3f, 0.32f, 0), Mat3<float>::Identity(), Mat3<float>::Identity());
  CF c;
  CHECK(c.configure(docking_options<CF>()) == mpc3::Status::kOptimal);
  mpc3::KeepOutOptions<float> k;
  k.enabled = true;
  CHECK(c.set_keepout(k) == mpc3::Status::kOptimal);
  const Run r = closed_loop(c, sc, Vec3<float>(Vec3<float>::Zero()), Vec3<float>(0.6f, 0.6f, 0), 800);
  print("float", r);
  CHECK(r.failures == 0);
  CHECK(r.min_s >= 1.3);
  CHECK(r.final_error < 0.01);
}

}  // namespace

int main() {
  avoids_obstacle_on_straight_path();
  two_obstacles();
  rows_are_conservative();
  rows_are_found_at_the_plans_nodes();
  sample_point_rows_are_where_the_hold_flies();
  warm_equals_cold();
  identical_axes_step_as_per_axis();
  capacity_keeps_the_most_critical();
  switches();
  invalid_input_changes_nothing();
  circumradius_and_far_test();
  no_heap();
  single_precision();
  return check::summary("test_keepout");
}
