// Instruction-count benchmark on the emulated Cortex-M7 (QEMU mps2-an500, -icount shift=0).
// One image per configuration, chosen at compile time:
//   MPC3_BENCH_KIND 0: baseline (the same loop and bookkeeping, a PD law instead of a controller)
//                   1: mpc3::Controller<MPC3_BENCH_N, MPC3_BENCH_Q, MPC3_BENCH_SCALAR>
//                      (MPC3_BENCH_IDENTICAL=1: Controller<..., 0, true>, identical axes)
//                   2: mpc3::DiscreteMpc<MPC3_BENCH_P, MPC3_BENCH_Q, MPC3_BENCH_SCALAR>
//                   3: mpc3::Controller<MPC3_BENCH_N, 3, MPC3_BENCH_SCALAR, N + 1> with keep-out
//                      against a 20 cm cube on the first leg's straight path (the Teensy image's
//                      scene: 5 cm chaser cube, s_thr 1.5, active within 0.4 m)
//                   4: OSQP's generated C (bench/setup_peers.py) of the sparse discrete MPC with
//                      MPC3_BENCH_P samples, workspace MPC3_BENCH_OSQP_NAME (double, q = 3)
//                   5: TinyMPC's generated C++ with MPC3_BENCH_P + 1 knot points (double, q = 3),
//                      linked with heap_runtime.cpp (counted heap) instead of the malloc trap
// The closed loop (bench/task.py's task): a Q-axis double integrator, docking-like soft limits
// |u| <= 0.01 (softness 0.01), |v| <= 0.02 (softness 0.1), Ts 0.5 s, a target change half way, a
// small deterministic velocity disturbance. Horizon: MPC3_BENCH_HORIZON_P control periods
// (default 20: 10 s) for the Controller, P periods (P samples of Ts) for the discrete MPCs. Pass 1 steps warm (the default), pass 2 replays the loop with
// reset() before every step() (cold). step() alone is timed.
//
// The clock: SysTick on the processor clock, which QEMU's mps2-an500 runs at 25 MHz; under
// -icount shift=0 one guest instruction is 1 ns of virtual time, so one tick should be 40
// instructions. The image measures the ratio itself on a loop of known length (2 instructions per
// iteration) and converts ticks with it. Resolution: one tick. Instruction counts are not cycles.
//
// Output: one JSON line on the semihosting console, starting with "BENCH ".
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#ifndef MPC3_BENCH_KIND
#define MPC3_BENCH_KIND 1
#endif
#ifndef MPC3_BENCH_SCALAR
#define MPC3_BENCH_SCALAR double
#endif
#ifndef MPC3_BENCH_Q
#define MPC3_BENCH_Q 3
#endif
#ifndef MPC3_BENCH_STEPS
#define MPC3_BENCH_STEPS 400
#endif
#define MPC3_STR2(x) #x
#define MPC3_STR(x) MPC3_STR2(x)

#ifndef MPC3_BENCH_HORIZON_P
#define MPC3_BENCH_HORIZON_P 20
#endif
#ifndef MPC3_BENCH_IDENTICAL
#define MPC3_BENCH_IDENTICAL 0
#endif

#if MPC3_BENCH_KIND == 1 || MPC3_BENCH_KIND == 3
#include <mpc3/controller.hpp>
#elif MPC3_BENCH_KIND == 2
#include <mpc3/discrete_mpc.hpp>
#else
#include <mpc3/options.hpp>
#include <mpc3/status.hpp>
#endif
#if MPC3_BENCH_KIND == 4
#include "osqp.h"
#define MPC3_BENCH_CAT2(a, b) a##b
#define MPC3_BENCH_CAT(a, b) MPC3_BENCH_CAT2(a, b)
extern "C" OSQPSolver MPC3_BENCH_CAT(MPC3_BENCH_OSQP_NAME, _solver);
#elif MPC3_BENCH_KIND == 5
#include <tinympc/tiny_api.hpp>
#include <tinympc/tiny_data.hpp>

#include "heap_runtime.hpp"
#endif

extern "C" std::uint32_t __stack_limit__[];

namespace {

using Scalar = MPC3_BENCH_SCALAR;
constexpr int Q = MPC3_BENCH_Q;
constexpr int kSteps = MPC3_BENCH_STEPS;
using Axes = Eigen::Matrix<Scalar, Q, 1>;

#if MPC3_BENCH_KIND == 1
using Mpc = mpc3::Controller<MPC3_BENCH_N, Q, Scalar, 0, MPC3_BENCH_IDENTICAL != 0>;
#elif MPC3_BENCH_KIND == 2
using Mpc = mpc3::DiscreteMpc<MPC3_BENCH_P, Q, Scalar>;
#elif MPC3_BENCH_KIND == 3
static_assert(Q == 3, "the keep-out scene is three-dimensional");
struct Mpc {
  using Controller = mpc3::Controller<MPC3_BENCH_N, Q, Scalar, MPC3_BENCH_N + 1>;
  using Box = mpc3::Polytope<6, Scalar>;
  Controller c;
  Box chaser = Box::box(Axes::Constant(Scalar(0.05)));
  Box obstacle = Box::box(Axes::Constant(Scalar(0.1)));
  mpc3::Pose<Scalar> pose{Axes(Scalar(0.5), Scalar(-0.25), Scalar(0.1)),
                          Eigen::Matrix<Scalar, 3, 3>::Identity()};
  mpc3::KeepOutScene<6, 6, Scalar> scene;
  mpc3::Status configure(const mpc3::Options<Q, Scalar>& o) {
    mpc3::KeepOutOptions<Scalar> k;
    k.enabled = true;
    k.activation_radius = Scalar(0.4);
    scene.chaser = &chaser, scene.obstacles = &obstacle, scene.obstacle_poses = &pose, scene.count = 1;
    const mpc3::Status s = c.configure(o);
    return s == mpc3::Status::kOptimal ? c.set_keepout(k) : s;
  }
  typename Controller::Result step(const Axes& x, const Axes& v, const Axes& t) {
    return c.step(x, v, t, Axes::Zero(), scene);
  }
  void reset() { c.reset(); }
};
#elif MPC3_BENCH_KIND == 4
static_assert(Q == 3, "the OSQP images are generated for q = 3");
// The sparse discrete MPC of bench/task.py (SparseQp): per axis [x_1, v_1, .., x_P, v_P, u_0, ..,
// u_{P-1}], then the slack; rows: the dynamics (2 P per axis), then u and v limits, each side a
// row. Per step: the targets into the linear term, the state into the first dynamics rows.
struct Mpc {
  static constexpr int P = MPC3_BENCH_P, kN = 3 * P * Q + 1, kM = 6 * P * Q;
  struct Result {
    mpc3::Status status = mpc3::Status::kOptimal;
    Axes control;
    int iterations = 0;
  };
  OSQPSolver* s = &MPC3_BENCH_CAT(MPC3_BENCH_OSQP_NAME, _solver);
  OSQPFloat qv[kN] = {}, l[kM] = {}, u[kM] = {}, x0[kN] = {}, y0[kM] = {};
  mpc3::Status configure(const mpc3::Options<Q, Scalar>&) {
    for (int a = 0, r = 2 * P * Q; a < Q; ++a)
      for (int i = 0; i < P; ++i)
        for (double lim : {0.01, 0.02}) {
          l[r] = -OSQP_INFTY, u[r] = lim, ++r;
          l[r] = -lim, u[r] = OSQP_INFTY, ++r;
        }
    return mpc3::Status::kOptimal;
  }
  Result step(const Axes& x, const Axes& v, const Axes& t) {
    for (int a = 0; a < Q; ++a) {
      for (int i = 0; i < P; ++i) qv[a * 3 * P + 2 * i] = -2 * 0.5 * t(a);
      const int r = a * 2 * P;
      l[r] = u[r] = x(a) + 0.5 * v(a);
      l[r + 1] = u[r + 1] = v(a);
    }
    osqp_update_data_vec(s, qv, l, u);
    osqp_solve(s);
    Result r;
    for (int a = 0; a < Q; ++a) r.control(a) = s->solution->x[a * 3 * P + 2 * P];
    r.iterations = int(s->info->iter);
    r.status = s->info->status_val == OSQP_SOLVED ? mpc3::Status::kOptimal : mpc3::Status::kIterationLimit;
    return r;
  }
  void reset() { osqp_warm_start(s, x0, y0); }
};
#elif MPC3_BENCH_KIND == 5
static_assert(Q == 3, "the TinyMPC images are generated for q = 3");
struct Mpc {
  struct Result {
    mpc3::Status status = mpc3::Status::kOptimal;
    Axes control;
    int iterations = 0;
  };
  TinySolver* s = &tiny_solver;
  tinyVector x0;
  tinyMatrix xref;
  mpc3::Status configure(const mpc3::Options<Q, Scalar>&) {
    x0 = tinyVector::Zero(2 * Q);
    xref = tinyMatrix::Zero(2 * Q, s->work->N);
    return mpc3::Status::kOptimal;
  }
  Result step(const Axes& x, const Axes& v, const Axes& t) {
    for (int a = 0; a < Q; ++a) x0(2 * a) = x(a), x0(2 * a + 1) = v(a);
    for (int k = 0; k < xref.cols(); ++k)
      for (int a = 0; a < Q; ++a) xref(2 * a, k) = t(a);
    tiny_set_x0(s, x0);
    tiny_set_x_ref(s, xref);
    tiny_solve(s);
    Result r;
    for (int a = 0; a < Q; ++a) r.control(a) = s->solution->u(a, 0);
    r.iterations = s->solution->iter;
    r.status = s->solution->solved == 1 ? mpc3::Status::kOptimal : mpc3::Status::kIterationLimit;
    return r;
  }
  void reset() {
    TinyWorkspace* w = s->work;
    for (tinyMatrix* m : {&w->x, &w->u, &w->v, &w->vnew, &w->z, &w->znew, &w->g, &w->y}) m->setZero();
  }
};
#else
// The baseline: no controller, a PD law with the same interface.
struct Mpc {
  struct Result {
    mpc3::Status status = mpc3::Status::kOptimal;
    Axes control;
    int iterations = 0;
  };
  mpc3::Status configure(const mpc3::Options<Q, Scalar>&) { return mpc3::Status::kOptimal; }
  Result step(const Axes& x, const Axes& v, const Axes& t) {
    Result r;
    r.control = (Scalar(-0.01) * (x - t) - Scalar(0.2) * v).cwiseMax(Scalar(-0.01)).cwiseMin(Scalar(0.01));
    return r;
  }
  void reset() {}
};
#endif

Mpc mpc;  // static: in .bss (plus .data), counted by the size difference to the baseline
std::uint32_t warm_ticks[kSteps], cold_ticks[kSteps];
int warm_iterations[kSteps];
[[maybe_unused]] int max_keepout_rows = 0;  // over both passes (kind 3)

// ---- SysTick (24-bit down-counter on the processor clock) ---------------------------------------
volatile std::uint32_t& reg(std::uintptr_t a) { return *reinterpret_cast<volatile std::uint32_t*>(a); }
constexpr std::uintptr_t kCsr = 0xE000E010, kRvr = 0xE000E014, kCvr = 0xE000E018;
void systick_start() {
  reg(kCsr) = 0;
  reg(kRvr) = 0x00FFFFFF;
  reg(kCvr) = 0;
  reg(kCsr) = 0x5;  // ENABLE | CLKSOURCE (processor clock), no interrupt
}
inline std::uint32_t now() {
  std::uint32_t v = reg(kCvr);
  asm volatile("" ::: "memory");
  return v;
}
inline std::uint32_t elapsed(std::uint32_t start, std::uint32_t end) { return (start - end) & 0x00FFFFFF; }

[[gnu::noinline]] void known_loop(std::uint32_t n) {
  asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)::"cc");
}

// ---- stack painting of the region below main's frame ----------------------------------------------
constexpr std::uint32_t kPaint = 0xC5AC5AC5u;  // the start-up's pattern: its exit line stays meaningful
std::uint32_t* paint_top;
[[gnu::noinline]] void paint_stack() {
  std::uint32_t sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  paint_top = reinterpret_cast<std::uint32_t*>(sp) - 32;  // leave this frame alone
  for (std::uint32_t* p = __stack_limit__; p < paint_top; ++p) *p = kPaint;
}
std::uint32_t stack_used() {  // bytes below paint_top ever written, plus the 128-byte margin
  const std::uint32_t* p = __stack_limit__;
  while (p < paint_top && *p == kPaint) ++p;
  return std::uint32_t(reinterpret_cast<const char*>(paint_top) - reinterpret_cast<const char*>(p)) + 128;
}

std::uint32_t rng_state = 12345;
Scalar disturbance() {  // uniform in [-1e-4, 1e-4], deterministic
  rng_state = rng_state * 1664525u + 1013904223u;
  return Scalar((double(rng_state >> 8) / double(1u << 24) * 2 - 1) * 1e-4);
}

// The control period, where the library's Options have it (the Controller then applies what a
// zero-order hold over it can deliver), as a user with this 0.5 s loop would.
template <typename O>
auto set_control_period(O& o, Scalar ts, int) -> decltype(o.control_period = ts, void()) {
  o.control_period = ts;
}
template <typename O>
void set_control_period(O&, Scalar, long) {}

mpc3::Options<Q, Scalar> docking() {
  mpc3::Options<Q, Scalar> o;
  set_control_period(o, Scalar(0.5), 0);
#if MPC3_BENCH_KIND == 2
  o.horizon = Scalar(MPC3_BENCH_P * 0.5);  // P samples of the control period
#else
  o.horizon = Scalar(MPC3_BENCH_HORIZON_P * 0.5);
#endif
  o.u_min.setConstant(Scalar(-0.01)), o.u_max.setConstant(Scalar(0.01)), o.u_softness.setConstant(Scalar(0.01));
  o.v_min.setConstant(Scalar(-0.02)), o.v_max.setConstant(Scalar(0.02)), o.v_softness.setConstant(Scalar(0.1));
  return o;
}

struct PassResult {
  int not_optimal = 0;
  long iterations = 0;
  double final_error = 0;
  double cost = 0, u_excess = 0, v_excess = 0;  // bench/task.py's closed-loop metrics
};

PassResult run_pass(bool cold, std::uint32_t* ticks) {
  PassResult pr;
  const Scalar x0[6] = {Scalar(1.0), Scalar(-0.6), Scalar(0.3), Scalar(0.8), Scalar(-0.4), Scalar(0.5)};
  Axes x, v = Axes::Zero(), target = Axes::Zero();
  for (int a = 0; a < Q; ++a) x(a) = x0[a % 6];
  if (Q > 1) v(1) = Scalar(0.01);
  rng_state = 12345;
  mpc.reset();
  for (int k = 0; k < kSteps; ++k) {
    if (cold) mpc.reset();
    const std::uint32_t t0 = now();
    const auto r = mpc.step(x, v, target);
    const std::uint32_t t1 = now();
    ticks[k] = elapsed(t0, t1);
    if (!cold) warm_iterations[k] = r.iterations;
#if MPC3_BENCH_KIND == 3
    max_keepout_rows = std::max(max_keepout_rows, r.keepout_rows);
#endif
    pr.iterations += r.iterations;
    if (r.status != mpc3::Status::kOptimal) ++pr.not_optimal;
    const Scalar ts = Scalar(0.5);
    for (int a = 0; a < Q; ++a) {
      pr.cost += 0.5 * (double(r.control(a)) * double(r.control(a)) + double(x(a) - target(a)) * double(x(a) - target(a)));
      pr.u_excess = std::max(pr.u_excess, std::fabs(double(r.control(a))) - 0.01);
    }
    x += ts * v + Scalar(0.5) * ts * ts * r.control;
    v += ts * r.control;
    for (int a = 0; a < Q; ++a) v(a) += disturbance();
    for (int a = 0; a < Q; ++a) pr.v_excess = std::max(pr.v_excess, std::fabs(double(v(a))) - 0.02);
    if (k == kSteps / 2)
      for (int a = 0; a < Q; ++a) target(a) = (a % 2 == 0) ? Scalar(0.5) : Scalar(-0.5);
  }
  pr.final_error = double((x - target).norm());
  return pr;
}

}  // namespace

int main() {
  systick_start();
  // Ticks to instructions: a loop of 2 instructions per iteration (plus call overhead).
  constexpr std::uint32_t kLoop = 1000000;
  std::uint32_t t0 = now();
  known_loop(kLoop);
  std::uint32_t t1 = now();
  const std::uint32_t loop_ticks = elapsed(t0, t1);
  const double ratio = 2.0 * kLoop / double(loop_ticks);
  // Overhead of an empty timed region (ticks), the smallest of a few.
  std::uint32_t overhead = 0xFFFFFF;
  for (int i = 0; i < 8; ++i) {
    t0 = now();
    t1 = now();
    overhead = std::min(overhead, elapsed(t0, t1));
  }

#if MPC3_BENCH_KIND == 5
  const unsigned long heap_calls_static = m7_heap::calls;  // TinyMPC's data: static constructors
#endif
  paint_stack();
  const bool configured = mpc.configure(docking()) == mpc3::Status::kOptimal;
#if MPC3_BENCH_KIND == 5
  const std::size_t heap_setup = m7_heap::high_water();
  const unsigned long heap_calls_setup = m7_heap::calls;
#endif
  const std::uint32_t stack_configure = stack_used();
  paint_stack();
  const PassResult warm = run_pass(false, warm_ticks);
#if MPC3_BENCH_KIND == 5
  const unsigned long heap_calls_warm = m7_heap::calls - heap_calls_setup;
#endif
#if MPC3_BENCH_KIND >= 4
  const PassResult cold = warm;  // the peers' images skip the cold pass (half the emulation time)
  for (int k = 0; k < kSteps; ++k) cold_ticks[k] = 0;
#else
  const PassResult cold = run_pass(true, cold_ticks);
#endif
  const std::uint32_t stack_step = stack_used();

  // Warm statistics over steps 1.. (step 0 follows configure/reset: it is cold).
  double sum = 0;
  std::uint32_t worst = 0, cold_worst = 0;
  int worst_at = 0;
  double cold_sum = 0;
  for (int k = 1; k < kSteps; ++k) {
    sum += warm_ticks[k];
    if (warm_ticks[k] > worst) worst = warm_ticks[k], worst_at = k;
  }
  for (int k = 0; k < kSteps; ++k) cold_sum += cold_ticks[k], cold_worst = std::max(cold_worst, cold_ticks[k]);
  const std::uint32_t first = warm_ticks[0];
  std::sort(warm_ticks + 1, warm_ticks + kSteps);
  const double median = kSteps % 2 == 0 ? warm_ticks[kSteps / 2]
                                        : 0.5 * (warm_ticks[kSteps / 2] + warm_ticks[kSteps / 2 + 1]);
  long warm_iters = 0;
  int max_iters = 0;
  for (int k = 1; k < kSteps; ++k) warm_iters += warm_iterations[k], max_iters = std::max(max_iters, warm_iterations[k]);
  const double n_warm = kSteps - 1;
  auto ins = [&](double ticks) { return ticks * ratio; };

#if MPC3_BENCH_KIND == 1
  std::printf("BENCH {\"kind\":\"%s\",\"n\":%d,\"q\":%d,\"horizon_p\":%d,",
              MPC3_BENCH_IDENTICAL ? "controller_identical" : "controller", MPC3_BENCH_N, Q, MPC3_BENCH_HORIZON_P);
#elif MPC3_BENCH_KIND == 3
  std::printf("BENCH {\"kind\":\"keepout\",\"n\":%d,\"q\":%d,\"max_keepout_rows\":%d,", MPC3_BENCH_N, Q,
              max_keepout_rows);
#elif MPC3_BENCH_KIND == 2
  std::printf("BENCH {\"kind\":\"discrete\",\"p\":%d,\"q\":%d,", MPC3_BENCH_P, Q);
#elif MPC3_BENCH_KIND == 4
  std::printf("BENCH {\"kind\":\"osqp\",\"p\":%d,\"q\":%d,", MPC3_BENCH_P, Q);
#elif MPC3_BENCH_KIND == 5
  std::printf("BENCH {\"kind\":\"tinympc\",\"p\":%d,\"q\":%d,\"heap_setup_bytes\":%u,\"heap_peak_bytes\":%u,"
              "\"heap_calls_static\":%lu,\"heap_calls_setup\":%lu,\"heap_calls_per_warm_step\":%.1f,",
              MPC3_BENCH_P, Q, unsigned(heap_setup), unsigned(m7_heap::high_water()), heap_calls_static,
              heap_calls_setup, double(heap_calls_warm) / kSteps);
#else
  std::printf("BENCH {\"kind\":\"baseline\",\"q\":%d,", Q);
#endif
  std::printf("\"scalar\":\"%s\",\"configured\":%s,\"steps\":%d,\"sizeof\":%u,", MPC3_STR(MPC3_BENCH_SCALAR),
              configured ? "true" : "false", kSteps, unsigned(sizeof(Mpc)));
  std::printf("\"instructions_per_tick\":%.4f,\"timer_overhead_ticks\":%u,", ratio, unsigned(overhead));
  std::printf("\"warm_mean_instructions\":%.0f,\"warm_median_instructions\":%.0f,\"warm_worst_instructions\":%.0f,"
              "\"warm_worst_step\":%d,\"first_step_instructions\":%.0f,",
              ins(sum / n_warm), ins(median), ins(worst), worst_at, ins(first));
  std::printf("\"cold_mean_instructions\":%.0f,\"cold_worst_instructions\":%.0f,",
              ins(cold_sum / kSteps), ins(cold_worst));
  std::printf("\"warm_mean_iterations\":%.3f,\"warm_max_iterations\":%d,\"cold_mean_iterations\":%.3f,",
              double(warm_iters) / n_warm, max_iters, double(cold.iterations) / kSteps);
  std::printf("\"not_optimal_warm\":%d,\"not_optimal_cold\":%d,\"final_error_warm\":%.3e,",
              warm.not_optimal, cold.not_optimal, warm.final_error);
  std::printf("\"stack_configure_bytes\":%u,\"stack_step_bytes\":%u,\"closed_loop_cost\":%.9g,"
              "\"u_excess\":%.3e,\"v_excess\":%.3e}\n", unsigned(stack_configure), unsigned(stack_step),
              warm.cost, warm.u_excess, warm.v_excess);
#if MPC3_BENCH_KIND >= 4
  return configured ? 0 : 1;  // a peer's failed solves are reported (not_optimal_*), not fatal
#else
  return configured && warm.not_optimal == 0 ? 0 : 1;
#endif
}
