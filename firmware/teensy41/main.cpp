// The Teensy 4.1 firmware: mpc3::Controller<3,3,float> in the docking configuration closing the
// loop around a simulated 3-axis double-integrator plant on the board itself, with keep-out
// against a 20 cm cube that sits on the straight path of the first leg (include/mpc3/keepout.hpp:
// 5 cm chaser cube, s_thr 1.5, active within 0.4 m; checked on the host: without keep-out the
// path reaches s = 0.67, with it s >= 1.47 and every target is reached).
//
// Every step: the controller's step() is timed with the DWT cycle counter (cycles at whatever
// ARM clock runs: this image leaves the boot ROM's clock as it is), the plant advances Ts = 0.5 s
// (simulated time: the loop does not wait, it runs as fast as the console allows), and one line
// goes out on LPUART6 (pin 1, 115200 baud):
//   step <k> status <s> iter <i> cycles <c> x <x0> <x1> <x2> u <u0> <u1> <u2> ko <rows>
//   (x in m, u in mm/s^2, rows: keep-out rows in the step's final solve)
// Every 200 steps (100 s of simulated time) the target moves, the LED (pin 13) toggles every
// 8 steps, and a summary line gives the worst and mean cycles, the count of non-optimal steps and
// the stack high-water mark. A failed configure() prints once and blinks the LED fast forever.
#include <cstdint>

#include <mpc3/controller.hpp>
#include <mpc3/keepout.hpp>

#include "app.hpp"
#include "cycles.hpp"
#include "led.hpp"
#include "lpuart6.hpp"
#include "print.hpp"
#include "stack.hpp"

namespace {

using Scalar = float;
constexpr int kAxes = 3;
constexpr int kKeepOutRows = 4;  // one per node: a single obstacle
using Mpc = mpc3::Controller<3, kAxes, Scalar, kKeepOutRows>;
using Axes = Mpc::Axes;
using Box = mpc3::Polytope<6, Scalar>;

constexpr Scalar kTs = 0.5f;          // sample time [s]
constexpr int kStepsPerTarget = 200;  // a new target every 100 s
constexpr int kLedEvery = 8;

Mpc mpc;  // static: its matrices live in .bss (DTCM), not on the stack
const Box chaser = Box::box(Axes::Constant(0.05f));
const Box obstacle = Box::box(Axes::Constant(0.1f));
const mpc3::Pose<Scalar> obstacle_pose(Axes(0.5f, -0.25f, 0.1f), Eigen::Matrix<Scalar, 3, 3>::Identity());

mpc3::KeepOutOptions<Scalar> keepout() {
  mpc3::KeepOutOptions<Scalar> k;
  k.enabled = true;
  k.threshold = 1.5f;
  k.activation_radius = 0.4f;
  return k;
}

// The docking configuration of bench/m7: horizon 10 s, soft |u| <= 0.01 m/s^2 (softness 0.01),
// soft |v| <= 0.02 m/s (softness 0.1).
mpc3::Options<kAxes, Scalar> docking() {
  mpc3::Options<kAxes, Scalar> o;
  o.horizon = 10;
  o.u_min.setConstant(-0.01f), o.u_max.setConstant(0.01f), o.u_softness.setConstant(0.01f);
  o.v_min.setConstant(-0.02f), o.v_max.setConstant(0.02f), o.v_softness.setConstant(0.1f);
  return o;
}

// A small deterministic velocity disturbance, uniform in [-1e-4, 1e-4] m/s a step.
std::uint32_t rng_state = 12345;
Scalar disturbance() {
  rng_state = rng_state * 1664525u + 1013904223u;
  return Scalar((double(rng_state >> 8) / double(1u << 24) * 2 - 1) * 1e-4);
}

// The targets the loop cycles through [m].
Axes target_of(std::uint32_t episode) {
  static const Scalar targets[4][kAxes] = {
      {0.0f, 0.0f, 0.0f}, {0.5f, -0.5f, 0.5f}, {-0.3f, 0.2f, 0.0f}, {1.0f, 0.0f, -0.4f}};
  const Scalar* t = targets[episode % 4];
  return Axes(t[0], t[1], t[2]);
}

void print_axes(const Axes& a, double scale, int decimals) {
  for (int i = 0; i < kAxes; ++i) {
    t41::print(" ");
    t41::print_fixed(double(a(i)) * scale, decimals);
  }
}

[[noreturn]] void halt_blinking() {
  for (;;) {
    t41::led_toggle();
    for (volatile std::uint32_t i = 0; i < 500000; ++i) {
    }
  }
}

}  // namespace

void t41::run() {
  t41::uart_init();
  t41::led_init();
  t41::cycles_init();
  t41::print("\nmpc3 Teensy 4.1: Controller<3,3,float> with keep-out, docking configuration, "
             "simulated plant\n");

  const std::uint32_t c0 = t41::cycles();
  mpc3::Status configured = mpc.configure(docking());
  if (configured == mpc3::Status::kOptimal) configured = mpc.set_keepout(keepout());
  const std::uint32_t configure_cycles = t41::cycles() - c0;
  if (configured != mpc3::Status::kOptimal) {
    t41::print("configure failed: status ");
    t41::print_int(static_cast<std::int32_t>(configured));
    t41::print("\n");
    halt_blinking();
  }
  t41::print("configure cycles ");
  t41::print_uint(configure_cycles);
  t41::print("\n");

  mpc3::KeepOutScene<6, 6, Scalar> scene;
  scene.chaser = &chaser;
  scene.obstacles = &obstacle;
  scene.obstacle_poses = &obstacle_pose;
  scene.count = 1;
  Axes x(1.0f, -0.6f, 0.3f), v(0.0f, 0.01f, 0.0f);
  std::uint32_t worst = 0, not_optimal = 0;
  std::uint64_t sum = 0;
  for (std::uint32_t k = 0;; ++k) {
    const std::uint32_t episode = k / kStepsPerTarget;
    const Axes target = target_of(episode);

    const std::uint32_t t0 = t41::cycles();
    const Mpc::Result r = mpc.step(x, v, target, Axes::Zero(), scene);
    const std::uint32_t dt = t41::cycles() - t0;

    // The plant: exact discretisation of a double integrator under constant control.
    x += kTs * v + Scalar(0.5) * kTs * kTs * r.control;
    v += kTs * r.control;
    for (int a = 0; a < kAxes; ++a) v(a) += disturbance();

    worst = dt > worst ? dt : worst;
    sum += dt;
    if (r.status != mpc3::Status::kOptimal) ++not_optimal;

    t41::print("step ");
    t41::print_uint(k);
    t41::print(" status ");
    t41::print_int(static_cast<std::int32_t>(r.status));
    t41::print(" iter ");
    t41::print_int(r.iterations);
    t41::print(" cycles ");
    t41::print_uint(dt);
    t41::print(" x");
    print_axes(x, 1.0, 4);
    t41::print(" u");
    print_axes(r.control, 1000.0, 3);
    t41::print(" ko ");
    t41::print_int(r.keepout_rows);
    t41::print("\n");

    if (k % kLedEvery == 0) t41::led_toggle();
    if ((k + 1) % kStepsPerTarget == 0) {
      t41::print("summary steps ");
      t41::print_uint(k + 1);
      t41::print(" worst cycles ");
      t41::print_uint(worst);
      t41::print(" mean cycles ");
      t41::print_uint(static_cast<std::uint32_t>(sum / (k + 1)));
      t41::print(" not optimal ");
      t41::print_uint(not_optimal);
      t41::print(" stack ");
      t41::print_uint(t41::stack_high_water());
      t41::print(" of ");
      t41::print_uint(t41::stack_capacity());
      t41::print(" bytes; next target");
      print_axes(target_of(episode + 1), 1.0, 3);
      t41::print("\n");
    }
  }
}
