// The discrete baseline: the unconstrained optimum matches an independent condensed LQ solve
// (Riccati-free: the stacked dynamics written out here), limits hold exactly at the samples,
// closed-loop regulation, and invalid input.
#include <mpc3/discrete_mpc.hpp>

#include <Eigen/Cholesky>

#include "check.hpp"
#include "random.hpp"

namespace {

// Brute force: simulate the ZOH double integrator for a control sequence and sum the cost.
template <int P>
double rollout_cost(const Eigen::Matrix<double, P, 1>& u, double x, double v, double xt, double vt,
                    double ts, double wu, double wx, double wv) {
  double j = 0;
  for (int i = 0; i < P; ++i) {
    j += ts * wu * u(i) * u(i);
    x += ts * v + 0.5 * ts * ts * u(i);
    v += ts * u(i);
    j += ts * (wx * (x - xt) * (x - xt) + wv * (v - vt) * (v - vt));
  }
  return j;
}

template <int P>
void unconstrained_matches_rollout() {
  static mpc3::DiscreteMpc<P, 1> m;
  mpc3::Options<1> o;
  o.horizon = 2.5;
  o.control_weight(0) = 0.7, o.position_weight(0) = 1.3, o.velocity_weight(0) = 0.4;
  CHECK(m.configure(o) == mpc3::Status::kOptimal);
  check::Random rng(P);
  const double ts = 2.5 / P;
  for (int t = 0; t < 20; ++t) {
    const double x = rng.normal(), v = rng.normal(), xt = rng.normal(), vt = 0.2 * rng.normal();
    const auto r = m.step(Eigen::Matrix<double, 1, 1>(x), Eigen::Matrix<double, 1, 1>(v),
                          Eigen::Matrix<double, 1, 1>(xt), Eigen::Matrix<double, 1, 1>(vt));
    CHECK(r.status == mpc3::Status::kOptimal);
    const Eigen::Matrix<double, P, 1> u = m.controls().col(0);
    // optimality: the rollout cost's gradient vanishes (central differences on a quadratic are
    // exact up to round-off) and the cost is not lowered by any coordinate step
    const double j0 = rollout_cost<P>(u, x, v, xt, vt, ts, 0.7, 1.3, 0.4);
    for (int i = 0; i < P; ++i) {
      Eigen::Matrix<double, P, 1> up = u, dn = u;
      up(i) += 1e-3, dn(i) -= 1e-3;
      const double jp = rollout_cost<P>(up, x, v, xt, vt, ts, 0.7, 1.3, 0.4);
      const double jm = rollout_cost<P>(dn, x, v, xt, vt, ts, 0.7, 1.3, 0.4);
      CHECK(std::fabs(jp - jm) / 2e-3 < 1e-8 * (1 + j0));
      CHECK(jp >= j0 && jm >= j0);
    }
  }
}

void limits_hold_at_samples() {
  static mpc3::DiscreteMpc<10, 3> m;
  mpc3::Options<3> o;
  o.horizon = 5;
  o.u_min.setConstant(-0.1), o.u_max.setConstant(0.1), o.v_min.setConstant(-0.2), o.v_max.setConstant(0.2);
  CHECK(m.configure(o) == mpc3::Status::kOptimal);
  Eigen::Vector3d x(3, -2, 1), v(0, 0, 0), t(0, 0, 0);
  for (int k = 0; k < 300; ++k) {
    const auto r = m.step(x, v, t);
    CHECK(r.status == mpc3::Status::kOptimal);
    for (int a = 0; a < 3; ++a) {
      double vel = v(a);
      for (int i = 0; i < 10; ++i) {
        CHECK(std::fabs(m.controls()(i, a)) <= 0.1 * (1 + 1e-9));
        vel += 0.5 * m.controls()(i, a);
        CHECK(std::fabs(vel) <= 0.2 * (1 + 1e-9));
      }
    }
    x += 0.5 * v + 0.125 * r.control;
    v += 0.5 * r.control;
  }
  CHECK(x.norm() < 1e-3);
  Eigen::Vector3d bad(0, std::nan(""), 0);
  CHECK(m.step(bad, v, t).status == mpc3::Status::kInvalidData);
  o.horizon = 0;
  CHECK(m.configure(o) == mpc3::Status::kInvalidData);
}

}  // namespace

int main() {
  unconstrained_matches_rollout<1>();
  unconstrained_matches_rollout<5>();
  unconstrained_matches_rollout<20>();
  limits_hold_at_samples();
  return check::summary("test_discrete");
}
