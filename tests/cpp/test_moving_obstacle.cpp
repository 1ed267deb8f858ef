// Keep-out against a moving obstacle (KeepOutScene::obstacle_paths): the obstacle's predicted
// positions at the plan's nodes. Each row is exact where it was linearised and conservative
// against the obstacle where it will be at that node's time; a path that stays at the pose gives
// the static step to the bit; a chaser crossing the path of a moving obstacle keeps clear on a
// fine grid of the true motion and reaches its goal, while one that assumes the obstacle stays
// put makes rows that do not hold where it will be and is swept along ahead of it; a path
// point within the activation radius switches keep-out on; a non-finite path is rejected.
#include <mpc3/mpc3.hpp>

#include <cmath>
#include <cstdio>

#include "check.hpp"

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using C8 = mpc3::Controller<3, 3, double, 8>;
constexpr int kNodes = 4;  // n = 3

C8::Opts docking_options() {
  C8::Opts o;
  o.horizon = 10;
  o.control_period = 0.5;
  o.u_min.setConstant(-0.01), o.u_max.setConstant(0.01), o.u_softness.setConstant(0.01);
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  return o;
}

mpc3::KeepOutOptions<double> enabled() {
  mpc3::KeepOutOptions<double> k;
  k.enabled = true;
  return k;
}

double node_time(int k, double horizon) {
  return horizon / 2 * (std::cos((k + 0.5) * 3.14159265358979323846 / kNodes) + 1);
}

// An obstacle cube (half 10 cm) moving at constant velocity, and a chaser cube (half 5 cm).
struct Crossing {
  mpc3::Polytope<6, double> chaser = mpc3::Polytope<6, double>::box(Vec3::Constant(0.05));
  mpc3::Polytope<6, double> obstacle = mpc3::Polytope<6, double>::box(Vec3::Constant(0.1));
  Vec3 start, velocity;
  mpc3::Pose<double> pose;
  double path[3 * kNodes];
  mpc3::KeepOutScene<6, 6, double> scene;

  Crossing(const Vec3& s, const Vec3& v) : start(s), velocity(v) {
    scene.chaser = &chaser, scene.obstacles = &obstacle, scene.obstacle_poses = &pose;
    scene.count = 1;
  }
  Vec3 at(double t) const { return start + t * velocity; }
  // The scene at time t: the pose now and (with_path) the positions at the nodes' times.
  void update(double t, double horizon, bool with_path) {
    pose = mpc3::Pose<double>(at(t), Mat3::Identity());
    for (int k = 0; k < kNodes; ++k)
      Eigen::Map<Vec3>(path + 3 * k) = at(t + node_time(k, horizon));
    scene.obstacle_paths = with_path ? path : nullptr;
  }
  double s(const Vec3& chaser_at, double t) const {
    return mpc3::scale_factor(chaser, mpc3::Pose<double>(chaser_at, Mat3::Identity()), obstacle,
                              mpc3::Pose<double>(at(t), Mat3::Identity()))
        .s;
  }
};

struct Outcome {
  double min_s = 1e300, worst_row = 0, worst_conservative = 0, final_error = 0;
  int rows = 0, sample_rows = 0, failures = 0;
};

// The chaser flies from the origin to (0.8, 0, 0) while the obstacle crosses its path along y.
Outcome fly(bool with_path) {
  C8 c;
  const auto o = docking_options();
  CHECK(c.configure(o) == mpc3::Status::kOptimal);
  const auto ko = enabled();
  CHECK(c.set_keepout(ko) == mpc3::Status::kOptimal);
  Crossing sc(Vec3(0.4, -0.45, 0.02), Vec3(0, 0.012, 0));
  const Vec3 goal(0.8, 0, 0);
  Vec3 x = Vec3::Zero(), v = Vec3::Zero();
  Outcome out;
  const double ts = 0.5;
  for (int step = 0; step < 300; ++step) {
    const double t = ts * step;
    sc.update(t, o.horizon, with_path);
    const auto r = c.step(x, v, goal, Vec3::Zero(), sc.scene);
    if (r.status != mpc3::Status::kOptimal) {
      ++out.failures;
      continue;
    }
    const auto& p = c.plan();
    for (int i = 0; i < r.keepout_rows; ++i) {  // against the obstacle where it will be
      const auto& row = c.keepout_row(i);
      // a node's row is at the plan's position there; the sample point's (node kCoeffs: the
      // control period's sample mean under ConstraintPoints::kFlown) at where the hold of the
      // applied control flies to by t + Ts
      const bool sample = row.node == C8::kCoeffs;
      const double tk = sample ? ts : node_time(row.node, o.horizon);
      const Vec3 at = sample ? Vec3(x + v * ts + 0.5 * r.control * ts * ts) : p.position(tk);
      const Vec3 d = at - sc.at(t + tk);
      const Vec3 g(row.g[0], row.g[1], row.g[2]);
      out.worst_row = std::fmin(out.worst_row, g.dot(d) - (ko.threshold - ko.softness * p.slack));
      out.worst_conservative = std::fmin(out.worst_conservative, sc.s(at, t + tk) - g.dot(d));
      out.sample_rows += sample;
      ++out.rows;
    }
    for (int j = 0; j < 20; ++j) {  // the true motion of both between the steps
      const double tj = ts * j / 20;
      out.min_s = std::fmin(out.min_s, sc.s(x + v * tj + 0.5 * r.control * tj * tj, t + tj));
    }
    x += v * ts + 0.5 * r.control * ts * ts;
    v += r.control * ts;
  }
  out.final_error = (x - goal).norm();
  return out;
}

void crossing_obstacle() {
  const Outcome moving = fly(true), frozen = fly(false);
  for (const auto* r : {&moving, &frozen})
    std::printf("crossing obstacle, %s: min s %.4f, rows %d (%d at the sample point), worst row "
                "residual %.2e, worst s - g.d %.2e, final error %.1e m, failures %d\n",
                r == &moving ? "path at the nodes  " : "assumed at its pose", r->min_s, r->rows,
                r->sample_rows, r->worst_row, r->worst_conservative, r->final_error, r->failures);
  CHECK(moving.failures == 0 && frozen.failures == 0);
  CHECK(moving.rows > 10 && moving.sample_rows > 0);
  CHECK(moving.worst_row >= -1e-9);           // the final plan meets its rows
  CHECK(moving.worst_conservative >= -1e-9);  // and s >= g . d where the obstacle will be
  CHECK(moving.min_s >= 1.2);                 // clear of the moving obstacle all the way
  CHECK(moving.final_error < 0.01);           // and at the goal
  // Assumed at its pose, the rows do not hold where the obstacle will be: each step re-plans
  // around where it is now, and the chaser is swept along ahead of it.
  CHECK(frozen.worst_row < -0.1);
  CHECK(frozen.final_error > 0.5);
}

// A path that repeats the pose's position is the static obstacle: bit-identical steps.
void static_path_is_the_static_step() {
  C8 a, b;
  a.configure(docking_options()), b.configure(docking_options());
  a.set_keepout(enabled()), b.set_keepout(enabled());
  Crossing sa(Vec3(0.3, 0.32, 0), Vec3::Zero()), sb(Vec3(0.3, 0.32, 0), Vec3::Zero());
  sa.update(0, 10, true), sb.update(0, 10, false);
  Vec3 x = Vec3::Zero(), v = Vec3::Zero();
  const Vec3 goal(0.6, 0.6, 0);
  bool same = true;
  int rows = 0;
  for (int k = 0; k < 300; ++k) {
    const auto ra = a.step(x, v, goal, Vec3::Zero(), sa.scene);
    const auto rb = b.step(x, v, goal, Vec3::Zero(), sb.scene);
    same = same && ra.status == rb.status && ra.keepout_rows == rb.keepout_rows &&
           a.plan().alpha == b.plan().alpha;
    rows += ra.keepout_rows;
    x += v * 0.5 + 0.125 * ra.control;
    v += 0.5 * ra.control;
  }
  CHECK(same && rows > 0);
}

// The activation radius counts the path: an obstacle that is far now but will come close.
void activation_counts_the_path() {
  C8 c;
  c.configure(docking_options());
  auto k = enabled();
  k.activation_radius = 0.4;
  c.set_keepout(k);
  Crossing sc(Vec3(2.0, 0, 0), Vec3::Zero());
  sc.update(0, 10, false);
  for (int i = 0; i < kNodes; ++i) Eigen::Map<Vec3>(sc.path + 3 * i) = Vec3(0.25, 0, 0);
  const Vec3 x = Vec3::Zero(), v(0.02, 0, 0), goal(0.5, 0, 0);
  CHECK(c.step(x, v, goal, Vec3::Zero(), sc.scene).keepout_rows == 0);  // far, no path
  sc.scene.obstacle_paths = sc.path;
  CHECK(c.step(x, v, goal, Vec3::Zero(), sc.scene).keepout_rows > 0);   // its path comes near
}

// A non-finite path point is invalid data and changes nothing.
void invalid_path() {
  C8 a, b;
  a.configure(docking_options()), b.configure(docking_options());
  a.set_keepout(enabled()), b.set_keepout(enabled());
  Crossing sc(Vec3(0.3, 0.1, 0), Vec3(0, 0.01, 0));
  sc.update(0, 10, true);
  const Vec3 x = Vec3::Zero(), v(0.01, 0, 0), goal(0.6, 0, 0);
  a.step(x, v, goal, Vec3::Zero(), sc.scene);
  b.step(x, v, goal, Vec3::Zero(), sc.scene);
  const double keep = sc.path[7];
  sc.path[7] = std::nan("");
  CHECK(a.step(x, v, goal, Vec3::Zero(), sc.scene).status == mpc3::Status::kInvalidData);
  sc.path[7] = keep;
  const auto ra = a.step(x, v, goal, Vec3::Zero(), sc.scene);
  const auto rb = b.step(x, v, goal, Vec3::Zero(), sc.scene);
  CHECK(ra.status == mpc3::Status::kOptimal && ra.control == rb.control &&
        a.plan().alpha == b.plan().alpha);
}

}  // namespace

int main() {
  crossing_obstacle();
  static_path_is_the_static_step();
  activation_counts_the_path();
  invalid_path();
  return check::summary("test_moving_obstacle");
}
