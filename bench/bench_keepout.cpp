// Native time of the keep-out parts (bench/README.md):
//  1. one scale-factor solve with gradients for two cubes (mpc3::scale_factor), side by side with
//     libccd's GJK and MPR intersection tests (a yes/no answer only, no factor, no gradient) on
//     the same pose pairs;
//  2. warm ones, as the controller makes them: attitudes fixed, the chaser stepping along a path,
//     the basis kept (bench_warm_scale_factor), beside GJK at the same points;
//  3. a Controller<3,3> step with keep-out rows active (the obstacle on the straight path of
//     test_keepout), against the same controller without keep-out replaying the same states.
// Each figure is the median over many calls of per-call times from steady_clock, minimum over
// repetitions; this machine is shared, so read ratios rather than absolute numbers.
#include <ccd/ccd.h>
#include <mpc3/mpc3.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Box = mpc3::Polytope<6, double>;

double ns(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::nano>(b - a).count();
}
double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

// libccd support function of a cube of half-extent h at (r, R).
struct CcdCube {
  Vec3 r;
  Mat3 R;
  double h;
};
void cube_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const CcdCube& c = *static_cast<const CcdCube*>(obj);
  const Vec3 d = c.R.transpose() * Vec3(dir->v[0], dir->v[1], dir->v[2]);
  const Vec3 y(d(0) >= 0 ? c.h : -c.h, d(1) >= 0 ? c.h : -c.h, d(2) >= 0 ? c.h : -c.h);
  const Vec3 x = c.r + c.R * y;
  ccdVec3Set(out, x(0), x(1), x(2));
}
void cube_center(const void* obj, ccd_vec3_t* out) {
  const CcdCube& c = *static_cast<const CcdCube*>(obj);
  ccdVec3Set(out, c.r(0), c.r(1), c.r(2));
}

Mat3 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  const double w = n(rng), x = n(rng), y = n(rng), z = n(rng);
  const double s = std::sqrt(w * w + x * x + y * y + z * z);
  return mpc3::Pose<double>::from_quaternion(Vec3::Zero(), w / s, x / s, y / s, z / s).rotation;
}

// A pose within 1.5 of the origin in each coordinate, with a uniform random attitude.
mpc3::Pose<double> random_pose(std::mt19937_64& rng, std::uniform_real_distribution<double>& u) {
  return mpc3::Pose<double>(Vec3(u(rng), u(rng), u(rng)) * 1.5, random_rotation(rng));
}

// libccd on two cubes (cube_support, cube_center), with an iteration cap.
ccd_t cube_ccd() {
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = ccd.support2 = cube_support;
  ccd.center1 = ccd.center2 = cube_center;
  ccd.max_iterations = 500;  // libccd's default is unbounded
  return ccd;
}

void bench_scale_factor(int pairs, int reps) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const Box chaser = Box::box(Vec3::Constant(0.5)), target = Box::box(Vec3::Constant(0.5));
  std::vector<mpc3::Pose<double>> pc(pairs), pt(pairs);
  int overlapping = 0;
  for (int i = 0; i < pairs; ++i) {
    pc[i] = random_pose(rng, u);
    pt[i] = random_pose(rng, u);
    overlapping += mpc3::scale_factor(chaser, pc[i], target, pt[i]).s < 1;
  }
  ccd_t ccd = cube_ccd();
  std::vector<double> t_mpc3(pairs, 1e300), t_gjk(pairs, 1e300), t_mpr(pairs, 1e300);
  double sink = 0;
  int disagree = 0;
  for (int rep = 0; rep < reps; ++rep)
    for (int i = 0; i < pairs; ++i) {
      const CcdCube a{pc[i].position, pc[i].rotation, 0.5}, b{pt[i].position, pt[i].rotation, 0.5};
      auto t0 = Clock::now();
      const auto r = mpc3::scale_factor(chaser, pc[i], target, pt[i]);
      auto t1 = Clock::now();
      const int gjk = ccdGJKIntersect(&a, &b, &ccd);
      auto t2 = Clock::now();
      const int mpr = ccdMPRIntersect(&a, &b, &ccd);
      auto t3 = Clock::now();
      sink += r.s + r.ds_dr_chaser(0);
      if (rep == 0 && std::fabs(r.s - 1) > 1e-6 && ((r.s < 1) != (gjk != 0) || (r.s < 1) != (mpr != 0)))
        ++disagree;
      t_mpc3[i] = std::min(t_mpc3[i], ns(t0, t1));
      t_gjk[i] = std::min(t_gjk[i], ns(t1, t2));
      t_mpr[i] = std::min(t_mpr[i], ns(t2, t3));
    }
  const double m = median(t_mpc3), g = median(t_gjk), p = median(t_mpr);
  std::printf("scale factor, two unit cubes, %d random pose pairs (%d overlapping), per-pair minimum "
              "over %d repetitions, ns:\n", pairs, overlapping, reps);
  std::printf("  %-44s median %7.0f  p90 %7.0f  worst %7.0f\n", "mpc3::scale_factor (s*, p*, z, ds/dr, ds/dphi)",
              m, quantile(t_mpc3, 0.9), quantile(t_mpc3, 1.0));
  std::printf("  %-44s median %7.0f  p90 %7.0f  worst %7.0f   mpc3/GJK %.2fx\n", "libccd ccdGJKIntersect (yes/no)", g,
              quantile(t_gjk, 0.9), quantile(t_gjk, 1.0), m / g);
  std::printf("  %-44s median %7.0f  p90 %7.0f  worst %7.0f   mpc3/MPR %.2fx\n", "libccd ccdMPRIntersect (yes/no)", p,
              quantile(t_mpr, 0.9), quantile(t_mpr, 1.0), m / p);
  std::printf("  answers disagreeing (|s - 1| > 1e-6): %d   (checksum %.3f)\n", disagree, sink);
}

// Warm LPs: each random pair of bench_scale_factor, the chaser stepping 2 mm at a time along a
// random direction with both attitudes fixed (a plan's nodes from step to step, a path past an
// obstacle), the basis kept from point to point. Per LP: the public one-shot scale_factor with a
// basis (it builds the LP's matrix and factors the basis on every call), the controller's
// detail::ScaleFactorPair (the matrix built once per pair of attitudes, the basis's factors kept),
// and libccd's GJK at the same points.
void bench_warm_scale_factor(int pairs, int reps) {
  constexpr int kPath = 16;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1, 1);
  const Box chaser = Box::box(Vec3::Constant(0.5)), target = Box::box(Vec3::Constant(0.5));
  std::vector<mpc3::Pose<double>> pc(pairs), pt(pairs);
  std::vector<Vec3> dir(pairs);
  for (int i = 0; i < pairs; ++i) {
    pc[i] = random_pose(rng, u);
    pt[i] = random_pose(rng, u);
    dir[i] = Vec3(u(rng), u(rng), u(rng)).normalized() * 0.002;
  }
  ccd_t ccd = cube_ccd();
  std::vector<double> t_one(pairs, 1e300), t_pair(pairs, 1e300), t_gjk(pairs, 1e300);
  double sink = 0;
  int warm = 0, total = 0, differ = 0;
  for (int rep = 0; rep < reps; ++rep)
    for (int i = 0; i < pairs; ++i) {
      mpc3::ScaleFactorBasis b_one, b_pair;
      double s_one[kPath], s_pair[kPath];
      auto t0 = Clock::now();
      for (int j = 0; j < kPath; ++j) {
        const mpc3::Pose<double> at(pc[i].position + j * dir[i], pc[i].rotation);
        s_one[j] = mpc3::scale_factor(chaser, at, target, pt[i], 100, false, &b_one).s;
      }
      auto t1 = Clock::now();
      mpc3::detail::ScaleFactorPair<6, 6, double> pair(chaser, pc[i].rotation, target, pt[i].rotation);
      for (int j = 0; j < kPath; ++j) {
        const auto r = pair.solve(pc[i].position + j * dir[i], pt[i].position, 100, false, &b_pair);
        s_pair[j] = r.s;
        if (rep == 0 && j > 0) warm += r.iterations == 0, ++total;
      }
      auto t2 = Clock::now();
      for (int j = 0; j < kPath; ++j) {
        const CcdCube a{pc[i].position + j * dir[i], pc[i].rotation, 0.5};
        const CcdCube b{pt[i].position, pt[i].rotation, 0.5};
        sink += ccdGJKIntersect(&a, &b, &ccd);
      }
      auto t3 = Clock::now();
      for (int j = 0; j < kPath; ++j) sink += s_one[j], differ += s_one[j] != s_pair[j];
      t_one[i] = std::min(t_one[i], ns(t0, t1) / kPath);
      t_pair[i] = std::min(t_pair[i], ns(t1, t2) / kPath);
      t_gjk[i] = std::min(t_gjk[i], ns(t2, t3) / kPath);
    }
  const double one = median(t_one), pr = median(t_pair), g = median(t_gjk);
  std::printf("\nwarm scale factor, the same two cubes, %d paths of %d points 2 mm apart, attitudes fixed "
              "(%d of %d LPs answered by the previous basis), per LP: mean over a path, median over "
              "paths, minimum over %d repetitions, ns:\n", pairs, kPath, warm, total, reps);
  std::printf("  %-44s median %7.0f  p90 %7.0f   mpc3/GJK %.2fx\n", "mpc3::scale_factor with a basis (one-shot)",
              one, quantile(t_one, 0.9), one / g);
  std::printf("  %-44s median %7.0f  p90 %7.0f   mpc3/GJK %.2fx\n", "ScaleFactorPair (the controller's LPs)",
              pr, quantile(t_pair, 0.9), pr / g);
  std::printf("  %-44s median %7.0f  p90 %7.0f\n", "libccd ccdGJKIntersect (yes/no)", g, quantile(t_gjk, 0.9));
  std::printf("  s differing between the two, bit for bit: %d   (checksum %.3f)\n", differ, sink);
}

template <int K>
using Ctl = mpc3::Controller<3, 3, double, K>;

template <typename C>
void docking(C& c) {
  typename C::Opts o;
  o.horizon = 10;
  o.u_min.setConstant(-0.01), o.u_max.setConstant(0.01), o.u_softness.setConstant(0.01);
  o.v_min.setConstant(-0.02), o.v_max.setConstant(0.02), o.v_softness.setConstant(0.1);
  c.configure(o);
}

void bench_controller(int reps) {
  const Box chaser = Box::box(Vec3::Constant(0.05)), obstacle = Box::box(Vec3::Constant(0.1));
  const mpc3::Pose<double> pose(Vec3(0.3, 0.32, 0), Mat3::Identity());
  mpc3::KeepOutScene<6, 6> scene;
  scene.chaser = &chaser, scene.obstacles = &obstacle, scene.obstacle_poses = &pose, scene.count = 1;
  auto far_test = scene;  // with the circumradii: far nodes need no LP
  const double obstacle_radius = obstacle.circumradius();
  far_test.chaser_radius = chaser.circumradius(), far_test.obstacle_radii = &obstacle_radius;
  const Vec3 goal(0.6, 0.6, 0);
  const int steps = 400;
  std::vector<double> t_ko(steps, 1e300), t_plain(steps, 1e300), t_far(steps, 1e300);
  std::vector<int> rows(steps), it_ko(steps), it_plain(steps);
  for (int rep = 0; rep < reps; ++rep) {
    Ctl<8> guarded, fast;
    Ctl<0> plain;
    docking(guarded), docking(plain), docking(fast);
    mpc3::KeepOutOptions<double> k;
    k.enabled = true;
    guarded.set_keepout(k);
    fast.set_keepout(k);
    Vec3 x = Vec3::Zero(), v = Vec3::Zero();
    for (int i = 0; i < steps; ++i) {
      auto t0 = Clock::now();
      const auto r = guarded.step(x, v, goal, Vec3::Zero(), scene);
      auto t1 = Clock::now();
      const auto p = plain.step(x, v, goal);  // same state, no keep-out: the base cost
      auto t2 = Clock::now();
      fast.step(x, v, goal, Vec3::Zero(), far_test);  // the same steps, far nodes without LPs
      auto t3 = Clock::now();
      t_ko[i] = std::min(t_ko[i], ns(t0, t1));
      t_plain[i] = std::min(t_plain[i], ns(t1, t2));
      t_far[i] = std::min(t_far[i], ns(t2, t3));
      rows[i] = r.keepout_rows, it_ko[i] = r.iterations, it_plain[i] = p.iterations;
      x += 0.5 * v + 0.125 * r.control;
      v += 0.5 * r.control;
    }
  }
  std::vector<double> active, active_plain, inactive, inactive_far, active_far;
  int max_rows = 0, max_it = 0;
  for (int i = 0; i < steps; ++i) {
    if (rows[i] > 0)
      active.push_back(t_ko[i]), active_plain.push_back(t_plain[i]), active_far.push_back(t_far[i]);
    else
      inactive.push_back(t_ko[i]), inactive_far.push_back(t_far[i]);
    max_rows = std::max(max_rows, rows[i]), max_it = std::max(max_it, it_ko[i]);
  }
  std::printf("\nController<3,3> step, docking limits, cube obstacle on the straight path (test_keepout),"
              " %d closed-loop steps, per-step minimum over %d repetitions, ns:\n", steps, reps);
  if (!active.empty()) {
    std::printf("  %-44s median %7.0f  p90 %7.0f  worst %7.0f  (%zu steps, rows <= %d, iterations <= %d)\n",
                "with keep-out rows active", median(active), quantile(active, 0.9),
                quantile(active, 1.0), active.size(), max_rows, max_it);
    std::printf("  %-44s median %7.0f  p90 %7.0f  worst %7.0f   keep-out/plain %.1fx\n",
                "same states without keep-out", median(active_plain), quantile(active_plain, 0.9),
                quantile(active_plain, 1.0), median(active) / median(active_plain));
  }
  if (!inactive.empty())
    std::printf("  %-44s median %7.0f  (%zu steps: s >= s_thr at every node, one solve + LPs)\n",
                "keep-out on, no row needed", median(inactive), inactive.size());
  if (!active_far.empty() && !inactive_far.empty())
    std::printf("  %-44s median %7.0f  (rows active) and %7.0f (no row needed)\n",
                "the same with circumradii (far nodes: no LP)", median(active_far), median(inactive_far));
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  std::printf("bench_keepout: keep-out scale factor and controller step (native, %s)\n", __VERSION__);
  bench_scale_factor(quick ? 200 : 2000, quick ? 3 : 10);
  bench_warm_scale_factor(quick ? 200 : 2000, quick ? 3 : 10);
  bench_controller(quick ? 2 : 7);
  return 0;
}
