// libFuzzer target: the C API (src/mpc3.h) as a caller that gets everything wrong. From the bytes:
// a sequence of calls on a few handles (controllers of the compiled sizes and unsupported ones,
// a discrete baseline, a dense QP), each argument a valid array, NULL, or an array of arbitrary
// bytes (any double, NaN, infinity), enum fields and counts out of range, handles of the wrong
// kind (cast), sizes not compiled. Properties:
//  * no crash, leak or undefined behaviour (ASan, UBSan: the build's sanitizers);
//  * every status is one of mpc3_status;
//  * a call that returns MPC3_INVALID_DATA, MPC3_NULL_ARGUMENT or MPC3_UNSUPPORTED_SIZE changed
//    nothing: a twin controller that sees only the calls that succeeded steps bitwise the same;
//  * MPC3_OPTIMAL steps write finite controls;
//  * a step through the step block (mpc3_controller_io) is bitwise the pointer API's step and plan.
#include <cstring>

#include "fuzz_support.hpp"
#include "mpc3.h"

namespace {

bool known(int s) { return s >= MPC3_OPTIMAL && s <= MPC3_UNSUPPORTED_SIZE; }
bool unchanged(int s) {
  return s == MPC3_INVALID_DATA || s == MPC3_NULL_ARGUMENT || s == MPC3_UNSUPPORTED_SIZE;
}

// A pointer argument: NULL, a sane array, or raw bytes (every double).
struct Arg {
  double v[64];
  const double* get(fuzz::Input& in, int n, double scale) {
    const int kind = in.range(0, 9);
    if (kind == 0) return nullptr;
    if (kind == 1) {
      in.raw(v, sizeof(double) * std::size_t(n));
    } else {
      for (int i = 0; i < n; ++i) v[i] = in.chance(8) ? in.real(-12, 300, true) : scale * (2 * in.unit() - 1);
    }
    return v;
  }
};

void options(fuzz::Input& in, mpc3_options& o, Arg* arrays, int q) {
  mpc3_options_default(&o);
  if (in.chance(200)) return;
  o.horizon = in.chance(24) ? in.real(-3, 3, true) : 1 + 10 * in.unit();
  const double** fields[9] = {&o.control_weight, &o.position_weight, &o.velocity_weight, &o.u_min,
                              &o.u_max, &o.v_min, &o.v_max, &o.u_softness, &o.v_softness};
  for (int f = 0; f < 9; ++f) {
    if (in.chance(128)) continue;  // NULL: the default
    double* a = arrays[f].v;
    for (int i = 0; i < q; ++i) a[i] = in.chance(16) ? in.real(-6, 6, true) : (f == 3 || f == 5 ? -1 : 1) * (0.05 + in.unit());
    *fields[f] = a;
  }
  o.slack_weight = in.chance(16) ? in.real(-3, 6, true) : 1e4;
  o.quadrature = in.chance(8) ? in.range(-2, 3) : in.range(0, 1);
  o.units = in.chance(8) ? in.range(-2, 3) : in.range(0, 1);
  o.constraint_points = in.chance(8) ? in.range(-2, 3) : in.range(0, 2);
  o.applied_control = in.chance(8) ? in.range(-2, 3) : in.range(0, 1);
  o.fallback = in.chance(8) ? in.range(-2, 3) : in.range(0, 1);
  o.warm_start = in.range(0, 1);
  o.max_iterations = in.chance(16) ? in.range(-2, 5) : 1000;
  o.control_period = in.chance(128) ? 0 : o.horizon * in.unit();
  o.slack_linear_weight = in.chance(32) ? in.real(-3, 6, true) : 0;  // the exact penalty, or bad
}

struct Pair {  // a controller and its twin (which sees only the calls that succeeded)
  mpc3_controller* c = nullptr;
  mpc3_controller* twin = nullptr;
  int n = 0, q = 0;
  bool has_block = false;  // mpc3_controller_io was called on c
};

void step_both(fuzz::Input& in, Pair& p) {
  static Arg x, v, xt, vt;
  double u[8], ut[8];
  const double* px = x.get(in, p.q, 5);
  const double* pv = v.get(in, p.q, 0.5);
  const double* pxt = xt.get(in, p.q, 5);
  const double* pvt = in.chance(128) ? nullptr : vt.get(in, p.q, 0.5);
  double* pu = in.chance(8) ? nullptr : u;
  int it = 0;
  const int s = mpc3_controller_step(p.c, px, pv, pxt, pvt, pu, in.chance(64) ? nullptr : &it);
  FUZZ_CHECK(known(s), "step: status %d", s);
  if (unchanged(s)) return;
  const int st = mpc3_controller_step(p.twin, px, pv, pxt, pvt, ut, &it);
  FUZZ_CHECK(s == st, "step %d, twin %d", s, st);
  FUZZ_CHECK(std::memcmp(u, ut, sizeof(double) * std::size_t(p.q)) == 0, "twin's control differs");
  if (s == MPC3_OPTIMAL)
    for (int a = 0; a < p.q; ++a) FUZZ_CHECK(std::isfinite(u[a]), "optimal with a non-finite control");
}

// The same step through c's step block (mpc3_controller_io, step_io): the twin's pointer step
// and plan must agree bitwise (status, control, iterations, alpha, slack).
void step_block(fuzz::Input& in, Pair& p) {
  static Arg args[4];
  static const double zeros[8] = {};
  if (!p.has_block) FUZZ_CHECK(mpc3_controller_step_io(p.c) == MPC3_NULL_ARGUMENT, "step_io without a block");
  double* io = mpc3_controller_io(p.c);
  FUZZ_CHECK(io != nullptr, "no step block");
  p.has_block = true;
  const double* inputs[4];
  for (int i = 0; i < 4; ++i) {
    inputs[i] = args[i].get(in, p.q, i % 2 ? 0.5 : 5);
    if (!inputs[i]) inputs[i] = zeros;  // the block has no NULL: zeros, as NULL means for vt
    std::memcpy(io + i * p.q, inputs[i], sizeof(double) * std::size_t(p.q));
  }
  const int s = mpc3_controller_step_io(p.c);
  FUZZ_CHECK(known(s), "step_io: status %d", s);
  if (unchanged(s)) return;
  double u[8], alpha[64], slack = 0;
  int it = -1;
  const int st = mpc3_controller_step(p.twin, inputs[0], inputs[1], inputs[2], inputs[3], u, &it);
  const int coefficients = p.q * (p.n + 1);
  const double* out = io + 4 * p.q;
  FUZZ_CHECK(s == st, "step_io %d, twin %d", s, st);
  FUZZ_CHECK(std::memcmp(out, u, sizeof(double) * std::size_t(p.q)) == 0, "step_io's control differs");
  FUZZ_CHECK(out[p.q + coefficients + 1] == it, "step_io's iterations differ");
  if (s == MPC3_OPTIMAL) {
    FUZZ_CHECK(mpc3_controller_plan(p.twin, alpha, &slack) == MPC3_OPTIMAL, "twin's plan");
    FUZZ_CHECK(std::memcmp(out + p.q, alpha, sizeof(double) * std::size_t(coefficients)) == 0, "step_io's plan differs");
    FUZZ_CHECK(std::memcmp(out + p.q + coefficients, &slack, sizeof slack) == 0, "step_io's slack differs");
  } else {
    for (int i = 0; i <= coefficients; ++i) FUZZ_CHECK(std::isnan(out[p.q + i]), "a failed step_io left a plan");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  static Arg arrays[9];
  mpc3_options o;
  const int sizes[4][2] = {{3, 3}, {3, 1}, {4, 2}, {0, 3}};  // the last two are not compiled
  Pair p;
  const int* sz = sizes[in.range(0, 3)];
  p.n = sz[0], p.q = sz[1];
  options(in, o, arrays, p.q);
  int s = mpc3_controller_create(sz[0], sz[1], in.chance(8) ? nullptr : &o, &p.c);
  FUZZ_CHECK(known(s), "create: %d", s);
  if (s != MPC3_OPTIMAL) {
    FUZZ_CHECK(unchanged(s) || s == MPC3_NUMERICAL_FAILURE, "create failed with %d", s);
    return 0;
  }
  FUZZ_CHECK(mpc3_controller_create(sz[0], sz[1], &o, &p.twin) == MPC3_OPTIMAL, "twin");
  mpc3_qp* qp = nullptr;
  mpc3_qp_create(in.range(1, 4), in.range(0, 4), &qp);
  for (int op = 0; op < 12 && !in.empty(); ++op) {
    switch (in.range(0, 7)) {
      case 0:
        if (in.chance(64)) {
          step_block(in, p);
        } else {
          step_both(in, p);
        }
        break;
      case 1: {  // reconfigure both, or neither
        mpc3_options o2;
        options(in, o2, arrays, p.q);
        s = mpc3_controller_configure(p.c, in.chance(16) ? nullptr : &o2);
        FUZZ_CHECK(known(s), "configure: %d", s);
        if (s == MPC3_OPTIMAL) FUZZ_CHECK(mpc3_controller_configure(p.twin, &o2) == MPC3_OPTIMAL, "twin configure");
        break;
      }
      case 2: {  // queries never change anything
        static double out[256];
        static Arg x;
        const double t = in.real(-3, 3, true);
        FUZZ_CHECK(known(mpc3_controller_plan(p.c, in.chance(32) ? nullptr : out, out + 128)), "plan");
        FUZZ_CHECK(known(mpc3_controller_evaluate(p.c, t, out, out + 8, in.chance(32) ? nullptr : out + 16)), "evaluate");
        FUZZ_CHECK(known(mpc3_controller_plan_cost(p.c, in.chance(32) ? nullptr : out)), "cost");
        mpc3_step_info info;
        FUZZ_CHECK(known(mpc3_controller_step_info(p.c, in.chance(32) ? nullptr : &info)), "info");
        const double* px = x.get(in, p.q, 5);
        static double H[64 * 64], A[64 * 64];
        FUZZ_CHECK(known(mpc3_controller_qp(p.c, px, px, px, nullptr, H, out, A, nullptr, nullptr, nullptr)), "qp");
        FUZZ_CHECK(mpc3_controller_num_variables(p.c) > 0, "variables");
        break;
      }
      case 3: {  // a handle of the wrong kind is refused
        mpc3_qp* wrong = reinterpret_cast<mpc3_qp*>(p.c);
        FUZZ_CHECK(mpc3_qp_max_iterations(wrong) == 0, "foreign handle accepted");
        mpc3_qp_reset(wrong);
        mpc3_qp_destroy(wrong);
        mpc3_discrete_reset(reinterpret_cast<mpc3_discrete*>(p.c));
        if (qp) FUZZ_CHECK(mpc3_controller_num_rows(reinterpret_cast<mpc3_controller*>(qp)) == 0, "foreign");
        break;
      }
      case 4:  // reset both
        mpc3_controller_reset(p.c);
        mpc3_controller_reset(p.twin);
        break;
      case 5:
        if (qp) {  // the dense QP with raw data
          static Arg H, A, f, lo, hi;
          double x[4], lam[4];
          int it = 0;
          s = mpc3_qp_setup(qp, H.get(in, 16, 2), A.get(in, 16, 2));
          FUZZ_CHECK(known(s), "qp setup %d", s);
          s = mpc3_qp_solve(qp, f.get(in, 4, 2), lo.get(in, 4, 2), hi.get(in, 4, 2), x, in.chance(64) ? nullptr : lam, &it);
          FUZZ_CHECK(known(s), "qp solve %d", s);
          FUZZ_CHECK(mpc3_qp_set_max_iterations(qp, in.range(-2, 100)) <= MPC3_INVALID_DATA, "iterations");
        }
        break;
      case 6: {  // the scale factor with raw polytopes and poses
        static Arg Ac, bc, At, bt, qc, qt;
        mpc3_scale_factor_result r;
        s = mpc3_scale_factor(Ac.get(in, 18, 1), bc.get(in, 6, 1), in.range(-1, 7), qc.get(in, 7, 1),
                              At.get(in, 18, 1), bt.get(in, 6, 1), in.range(-1, 7), qt.get(in, 7, 1),
                              in.chance(16) ? nullptr : &r);
        FUZZ_CHECK(known(s), "scale factor %d", s);
        break;
      }
      default: {  // keep-out with raw polytopes (q = 3 only), then a keep-out step
        mpc3_keepout_options ko;
        mpc3_keepout_options_default(&ko);
        ko.enabled = in.range(0, 1);
        ko.threshold = in.chance(16) ? in.real(-3, 3, true) : 1.5;
        ko.passes = in.range(0, 3);
        mpc3_polytope box;
        const double h[3] = {0.1, 0.2, 0.1 + in.unit()};
        mpc3_polytope_box(h, &box);
        mpc3_polytope bad = box;
        if (in.chance(64)) bad.offsets[0] = -1;
        const int n = in.range(-1, 5);
        mpc3_polytope obs[5] = {bad, box, box, box, box};
        s = mpc3_controller_set_keepout(p.c, &ko, &box, obs, n);
        FUZZ_CHECK(known(s), "set_keepout %d", s);
        if (s == MPC3_OPTIMAL) FUZZ_CHECK(mpc3_controller_set_keepout(p.twin, &ko, &box, obs, n) == MPC3_OPTIMAL, "twin");
        static Arg x, poses;
        double u[8];
        mpc3_step_info info;
        const double* px = x.get(in, p.q, 1);
        const double* pp = poses.get(in, 7 * 4, 1);
        s = mpc3_controller_step_keepout(p.c, px, px, px, nullptr, nullptr, pp, nullptr, u, &info);
        FUZZ_CHECK(known(s), "keep-out step %d", s);
        if (!unchanged(s)) mpc3_controller_step_keepout(p.twin, px, px, px, nullptr, nullptr, pp, nullptr, u, &info);
        break;
      }
    }
  }
  mpc3_qp_destroy(qp);
  mpc3_controller_destroy(p.c);
  mpc3_controller_destroy(p.twin);
  return 0;
}
