// Single precision on the M7 (FPv5 has a single-precision FPU; double runs there too, but float is
// what a small part would use): the dense QP, the controller and the discrete baseline in float
// against the same problems in double. Tolerances are float's: the solver's feasibility tolerance
// is 2e-5 (1 + |bound|), and M M' squares the conditioning (DESIGN.md section 3).
#include <mpc3/controller.hpp>
#include <mpc3/dense_qp.hpp>
#include <mpc3/discrete_mpc.hpp>

#include <limits>

#include "check.hpp"
#include "random.hpp"

namespace {

constexpr int kV = 12, kR = 30;

mpc3::DenseQp<kV, kR, double> qpd;
mpc3::DenseQp<kV, kR, float> qpf;

// Well-conditioned random QPs (H = B B' + I, |f| ~ 3, box-like two-sided rows): float solves them
// to the double solution within 1e-4 (relative), and its KKT residual, measured in double, is small.
void dense_qp_float_vs_double() {
  check::Random rng(21);
  int n_optimal = 0, n_infeasible = 0;
  double worst_x = 0, worst_kkt = 0;
  for (int t = 0; t < 400; ++t) {
    const int n = rng.integer(1, kV), m = rng.integer(0, kR);
    double B[kV * kV], H[kV * kV], A[kR * kV], f[kV], lo[kR], hi[kR];
    float Hf[kV * kV], Af[kR * kV], ff[kV], lof[kR], hif[kR];
    for (int i = 0; i < n * n; ++i) B[i] = rng.normal() / std::sqrt(double(n));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        double s = i == j ? 1 : 0;
        for (int k = 0; k < n; ++k) s += B[i * n + k] * B[j * n + k];
        H[i * n + j] = s;
      }
    // symmetric in float too (the setup check compares H with its transpose)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) Hf[i * n + j] = float(i <= j ? H[i * n + j] : H[j * n + i]);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) H[i * n + j] = double(Hf[i * n + j]);
    for (int j = 0; j < n; ++j) ff[j] = float(rng.normal() * 3), f[j] = double(ff[j]);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) Af[i * n + j] = float(rng.normal()), A[i * n + j] = double(Af[i * n + j]);
      lof[i] = float(-rng.uniform() * 2), hif[i] = float(rng.uniform() * 2);
      const double k = rng.uniform();
      if (k < 0.25) lof[i] = -std::numeric_limits<float>::infinity();
      else if (k < 0.45) hif[i] = std::numeric_limits<float>::infinity();
      lo[i] = double(lof[i]), hi[i] = double(hif[i]);
    }
    CHECK(qpd.setup(n, m, H, A) == mpc3::Status::kOptimal);
    CHECK(qpf.setup(n, m, Hf, Af) == mpc3::Status::kOptimal);
    double xd[kV], lamd[kR];
    float xf[kV], lamf[kR];
    const mpc3::Status sd = qpd.solve(f, lo, hi, xd, lamd);
    const mpc3::Status sf = qpf.solve(ff, lof, hif, xf, lamf);
    if (sd != mpc3::Status::kOptimal) {
      ++n_infeasible;
      CHECK(sd == mpc3::Status::kInfeasible);
      CHECK(sf != mpc3::Status::kOptimal);
      continue;
    }
    ++n_optimal;
    if (!CHECK(sf == mpc3::Status::kOptimal)) {
      std::printf("    problem %d: float status %d\n", t, int(sf));
      continue;
    }
    double scale = 1, dx = 0;
    for (int j = 0; j < n; ++j) scale = std::fmax(scale, std::fabs(xd[j]));
    for (int j = 0; j < n; ++j) dx = std::fmax(dx, std::fabs(double(xf[j]) - xd[j]));
    worst_x = std::fmax(worst_x, dx / scale);
    if (!CHECK(dx <= 1e-4 * scale)) std::printf("    problem %d: |x_f - x_d| = %.3e\n", t, dx);
    // stationarity and primal feasibility of the float solution, evaluated in double
    double r = 0;
    for (int i = 0; i < n; ++i) {
      double g = f[i];
      for (int j = 0; j < n; ++j) g += H[i * n + j] * double(xf[j]);
      for (int k = 0; k < m; ++k) g += A[k * n + i] * double(lamf[k]);
      r = std::fmax(r, std::fabs(g) / (1 + std::fabs(f[i])));
    }
    for (int k = 0; k < m; ++k) {
      double ax = 0;
      for (int j = 0; j < n; ++j) ax += A[k * n + j] * double(xf[j]);
      r = std::fmax(r, (ax - hi[k]) / (1 + std::fabs(hi[k])));
      r = std::fmax(r, (lo[k] - ax) / (1 + std::fabs(lo[k])));
    }
    worst_kkt = std::fmax(worst_kkt, r);
    CHECK(r < 1e-4);
  }
  std::printf("float dense QP: %d optimal (worst |x_f - x_d| %.2e relative, KKT %.2e), %d infeasible\n",
              n_optimal, worst_x, worst_kkt, n_infeasible);
  CHECK(n_optimal > 300);
}

mpc3::Options<3, float> docking_float() {
  mpc3::Options<3, float> o;
  o.horizon = 10;
  o.u_min.setConstant(-0.01f), o.u_max.setConstant(0.01f), o.u_softness.setConstant(0.01f);
  o.v_min.setConstant(-0.02f), o.v_max.setConstant(0.02f), o.v_softness.setConstant(0.1f);
  return o;
}

template <int Q>
mpc3::Options<Q, double> to_double(const mpc3::Options<Q, float>& of) {
  mpc3::Options<Q, double> o;
  o.horizon = of.horizon;
  o.control_weight = of.control_weight.template cast<double>();
  o.position_weight = of.position_weight.template cast<double>();
  o.velocity_weight = of.velocity_weight.template cast<double>();
  o.u_min = of.u_min.template cast<double>(), o.u_max = of.u_max.template cast<double>();
  o.v_min = of.v_min.template cast<double>(), o.v_max = of.v_max.template cast<double>();
  o.u_softness = of.u_softness.template cast<double>();
  o.v_softness = of.v_softness.template cast<double>();
  o.slack_weight = of.slack_weight;
  o.quadrature = of.quadrature, o.units = of.units, o.constraint_points = of.constraint_points;
  return o;
}

mpc3::Controller<3, 3, float> cf;
mpc3::Controller<3, 3, double> cd;

// The docking loop closed on the float controller's own controls: every step optimal, the applied
// control within the (soft) limit up to float's tolerance, close to the double controller at the
// same state, and the loop converges.
void docking_loop_float() {
  CHECK(cf.configure(docking_float()) == mpc3::Status::kOptimal);
  CHECK(cd.configure(to_double(docking_float())) == mpc3::Status::kOptimal);
  Eigen::Vector3f x(1.0f, -0.6f, 0.3f), v(0, 0.01f, 0), target(0, 0, 0);
  check::Random rng(31);
  double worst_diff = 0, worst_u = 0;
  int iterations = 0;
  for (int k = 0; k < 400; ++k) {
    const auto rf = cf.step(x, v, target);
    const auto rd = cd.step(x.cast<double>(), v.cast<double>(), target.cast<double>());
    CHECK(rf.status == mpc3::Status::kOptimal && rd.status == mpc3::Status::kOptimal);
    iterations += rf.iterations;
    worst_diff = std::fmax(worst_diff, (rf.control.cast<double>() - rd.control).cwiseAbs().maxCoeff() / 0.01);
    worst_u = std::fmax(worst_u, double(rf.control.cwiseAbs().maxCoeff()) / 0.01 - 1);
    const float ts = 0.5f;
    x += ts * v + 0.5f * ts * ts * rf.control;
    v += ts * rf.control;
    for (int a = 0; a < 3; ++a) v(a) += float(1e-4 * rng.normal());
    if (k == 200) target << 0.5f, 0.5f, -0.5f;
  }
  std::printf("float docking loop, 400 steps: %d iterations, worst |u_f - u_d| %.2e of the limit, "
              "worst |u| %+.2e over the limit\n", iterations, worst_diff, worst_u);
  CHECK(worst_diff < 1e-3);
  CHECK(worst_u < 1e-2);  // soft limit (softness 0.01): tiny excursions only
  CHECK((x - target).norm() < 0.05f);
}

// The largest tested size in float: unconstrained (the float QP reduces to its factorised solve)
// and with soft velocity limits; float against double at random states.
mpc3::Controller<8, 6, float> cf86;
mpc3::Controller<8, 6, double> cd86;

void large_controller_float(bool limits) {
  mpc3::Options<6, float> o;
  o.horizon = 6;
  for (int a = 0; a < 6; ++a) o.control_weight(a) = 0.5f + a, o.position_weight(a) = 1;
  if (limits) {
    o.u_min.setConstant(-0.2f), o.u_max.setConstant(0.2f), o.u_softness.setConstant(0.01f);
    o.v_min.setConstant(-0.3f), o.v_max.setConstant(0.3f), o.v_softness.setConstant(0.1f);
  }
  CHECK(cf86.configure(o) == mpc3::Status::kOptimal);
  CHECK(cd86.configure(to_double(o)) == mpc3::Status::kOptimal);
  check::Random rng(limits ? 41 : 42);
  double worst = 0;
  for (int t = 0; t < 50; ++t) {
    Eigen::Matrix<float, 6, 1> x, v, xt = Eigen::Matrix<float, 6, 1>::Zero();
    for (int a = 0; a < 6; ++a) x(a) = float(rng.normal()), v(a) = float(0.1 * rng.normal());
    const auto rf = cf86.step(x, v, xt);
    const auto rd = cd86.step(x.cast<double>(), v.cast<double>(), xt.cast<double>());
    CHECK(rd.status == mpc3::Status::kOptimal);
    if (!CHECK(rf.status == mpc3::Status::kOptimal)) continue;
    const double scale = std::fmax(limits ? 0.2 : 0.0, rd.control.cwiseAbs().maxCoeff());
    worst = std::fmax(worst, (rf.control.cast<double>() - rd.control).cwiseAbs().maxCoeff() / scale);
  }
  std::printf("float Controller<8,6>%s: worst control difference %.2e (relative)\n",
              limits ? " with soft limits" : ", unconstrained", worst);
  CHECK(worst < (limits ? 1e-2 : 1e-4));
}

// The discrete baseline in float: limits hold at the samples up to float's tolerance, and it
// agrees with double.
mpc3::DiscreteMpc<10, 3, float> mf;
mpc3::DiscreteMpc<10, 3, double> md;

void discrete_float() {
  mpc3::Options<3, float> o;
  o.horizon = 5;
  o.u_min.setConstant(-0.1f), o.u_max.setConstant(0.1f), o.v_min.setConstant(-0.2f), o.v_max.setConstant(0.2f);
  CHECK(mf.configure(o) == mpc3::Status::kOptimal);
  CHECK(md.configure(to_double(o)) == mpc3::Status::kOptimal);
  Eigen::Vector3f x(3, -2, 1), v(0, 0, 0), t(0, 0, 0);
  double worst_violation = -1, worst_diff = 0;
  for (int k = 0; k < 300; ++k) {
    const auto rf = mf.step(x, v, t);
    const auto rd = md.step(x.cast<double>(), v.cast<double>(), t.cast<double>());
    CHECK(rf.status == mpc3::Status::kOptimal && rd.status == mpc3::Status::kOptimal);
    worst_diff = std::fmax(worst_diff, (rf.control.cast<double>() - rd.control).cwiseAbs().maxCoeff() / 0.1);
    for (int a = 0; a < 3; ++a) {
      double vel = v(a);
      for (int i = 0; i < 10; ++i) {
        worst_violation = std::fmax(worst_violation, std::fabs(double(mf.controls()(i, a))) / 0.1 - 1);
        vel += 0.5 * double(mf.controls()(i, a));
        worst_violation = std::fmax(worst_violation, std::fabs(vel) / 0.2 - 1);
      }
    }
    x += 0.5f * v + 0.125f * rf.control;
    v += 0.5f * rf.control;
  }
  std::printf("float DiscreteMpc<10,3>: worst limit violation %+.2e (relative), worst |u_f - u_d| "
              "%.2e of the limit, final |x| %.2e\n", worst_violation, worst_diff, double(x.norm()));
  CHECK(worst_violation < 1e-4);
  CHECK(worst_diff < 1e-3);
  CHECK(x.norm() < 1e-3f);
}

}  // namespace

int main() {
  dense_qp_float_vs_double();
  docking_loop_float();
  large_controller_float(false);
  large_controller_float(true);
  discrete_float();
  return check::summary("m7_test_float");
}
