// Closed loop of a 3-axis double integrator driven by the MPC^3 controller (the README example).
#include <mpc3/mpc3.hpp>

#include <cstdio>

int main() {
  mpc3::Options<3> options;  // defaults: exact cost, physical units, limits also at t0
  options.horizon = 10.0;    // s
  options.u_max.setConstant(0.01), options.u_min.setConstant(-0.01);  // m/s^2
  options.v_max.setConstant(0.02), options.v_min.setConstant(-0.02);  // m/s
  options.u_softness.setConstant(0.01), options.v_softness.setConstant(0.1);

  static mpc3::Controller<3, 3> controller;  // n = 3, q = 3; static: no stack, no heap
  if (controller.configure(options) != mpc3::Status::kOptimal) return 1;

  Eigen::Vector3d x(0.5, -0.3, 0.2), v = Eigen::Vector3d::Zero(), target = Eigen::Vector3d::Zero();
  const double ts = 0.5;  // control period, s
  for (int k = 0; k < 240; ++k) {
    const auto r = controller.step(x, v, target);
    if (r.status != mpc3::Status::kOptimal) {
      std::printf("step %d: %s\n", k, mpc3::status_name(r.status));
      return 1;
    }
    x += ts * v + 0.5 * ts * ts * r.control;
    v += ts * r.control;
  }
  std::printf("after 120 s: |x| = %.2e m, |v| = %.2e m/s\n", x.norm(), v.norm());
  return x.norm() < 1e-3 ? 0 : 1;
}
