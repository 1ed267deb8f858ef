"""``python -m mpc3_c.demo``: the paper's Fig. 3 comparison and a 3-axis point-to-point manoeuvre.

1. A 1-DoF double integrator from x0 = 1 m to 0 with T_s = 0.5 s and p = 5 samples (horizon
   dt = 2.5 s): MPC^3 (n = 3) and the conventional discrete MPC side by side, same weights; MPC^3
   holds the plan's mean over T_s (control_period), and the paper's u(t0) is shown beside it.
2. Three axes to the origin with the paper's TPODS limits: |v| <= 0.02 m/s (softness 0.1) and
   |F| <= 10 mN per axis (softness 0.01), for a 1 kg chaser (u = F/m).
3. Keep-out: the same limits, a 20 cm cube on the straight path to the goal, a 5 cm chaser cube,
   s_thr = 1.5: the path and the scaling factor s(t) with and without keep-out.

Both loops run the real plant (exact zero-order-hold double integrator) between control steps.
PNG plots go to out/ (or the directory given with --out); a summary is printed.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Dict, List

import numpy as np

from . import Controller, DiscreteMpc, Polytope, scale_factor

TS = 0.5  # control period [s]


def plant(x: np.ndarray, v: np.ndarray, u: np.ndarray, ts: float = TS):
    """Exact zero-order-hold double integrator over one control period."""
    return x + ts * v + 0.5 * ts * ts * u, v + ts * u


def closed_loop(mpc, x0, v0, target, steps: int) -> Dict[str, np.ndarray]:
    x, v = np.array(x0, float), np.array(v0, float)
    rec: Dict[str, List] = {"t": [], "x": [], "v": [], "u": [], "iterations": [], "seconds": []}
    for k in range(steps):
        t0 = time.perf_counter()
        r = mpc.step(x, v, target)
        rec["seconds"].append(time.perf_counter() - t0)
        if not r.ok:
            raise RuntimeError(f"step {k}: {r.status.name}")
        rec["t"].append(k * TS)
        rec["x"].append(x.copy())
        rec["v"].append(v.copy())
        rec["u"].append(r.control.copy())
        rec["iterations"].append(r.iterations)
        x, v = plant(x, v, r.control)
    return {k: np.array(val) for k, val in rec.items()}


def loop_cost(rec, wu=1.0, wx=1.0) -> float:
    """Closed-loop cost sum Ts (wu u^2 + wx x^2): the same measure for both controllers."""
    return float(TS * np.sum(wu * rec["u"] ** 2 + wx * rec["x"] ** 2))


def fig3(out: str, plt) -> Dict[str, float]:
    dt, p, n = 5 * TS, 5, 3
    # The control is held for TS: the sample mean of the plan over TS is what the hold delivers
    # (the paper applies u(t0); both are run, the discrete MPC's first sample is its mean too).
    mpc3 = Controller(n, 1, horizon=dt, control_period=TS)
    paper_u0 = Controller(n, 1, horizon=dt, control_period=TS, applied_control="start")
    disc = DiscreteMpc(p, 1, horizon=dt)
    steps = 40
    a = closed_loop(mpc3, [1.0], [0.0], [0.0], steps)
    a0 = closed_loop(paper_u0, [1.0], [0.0], [0.0], steps)
    b = closed_loop(disc, [1.0], [0.0], [0.0], steps)

    # the first open-loop plans, from the initial state
    mpc3.reset()
    first = mpc3.step([1.0], [0.0], [0.0])
    tt = np.linspace(0, dt, 200)
    plan_x, plan_v, plan_u = mpc3.evaluate(tt)
    disc_first = disc.step([1.0], [0.0], [0.0])
    du = disc_first.controls[0]
    dx, dv = [1.0], [0.0]
    for uk in du:
        nx, nv = plant(np.array([dx[-1]]), np.array([dv[-1]]), np.array([uk]))
        dx.append(float(nx[0]))
        dv.append(float(nv[0]))
    td = np.arange(p + 1) * TS

    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex="col")
    ax[0, 0].set_title(f"first plan (horizon {dt:g} s)")
    ax[0, 0].plot(tt, plan_x[:, 0], label=f"MPC$^3$ plan (n = {n})")
    ax[0, 0].plot(td, dx, "o--", label=f"discrete MPC plan (p = {p})")
    ax[1, 0].plot(tt, plan_v[:, 0])
    ax[1, 0].plot(td, dv, "o--")
    ax[2, 0].plot(tt, plan_u[:, 0])
    ax[2, 0].step(td[:-1], du, "--", where="post")
    ax[0, 1].set_title("closed loop, T$_s$ = 0.5 s")
    ax[0, 1].plot(a["t"], a["x"][:, 0], label="MPC$^3$, mean over T$_s$")
    ax[0, 1].plot(b["t"], b["x"][:, 0], "--", label="discrete MPC")
    ax[0, 1].plot(a0["t"], a0["x"][:, 0], ":", label="MPC$^3$, u(t$_0$) (paper)")
    ax[1, 1].plot(a["t"], a["v"][:, 0])
    ax[1, 1].plot(b["t"], b["v"][:, 0], "--")
    ax[1, 1].plot(a0["t"], a0["v"][:, 0], ":")
    ax[2, 1].step(a["t"], a["u"][:, 0], where="post")
    ax[2, 1].step(b["t"], b["u"][:, 0], "--", where="post")
    ax[2, 1].step(a0["t"], a0["u"][:, 0], ":", where="post")
    for col in (0, 1):
        ax[0, col].set_ylabel("x [m]")
        ax[1, col].set_ylabel("v [m/s]")
        ax[2, col].set_ylabel("u [m/s$^2$]")
        ax[2, col].set_xlabel("t [s]")
        ax[0, col].legend()
        for r in range(3):
            ax[r, col].grid(alpha=0.3)
    fig.suptitle("1-DoF double integrator, x0 = 1 m to 0 (paper Fig. 3), Wu = Wx = 1")
    fig.tight_layout()
    path = os.path.join(out, "fig3_mpc3_vs_discrete.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {
        "path": path,
        "cost_mpc3": loop_cost(a),
        "cost_mpc3_u0": loop_cost(a0),
        "cost_discrete": loop_cost(b),
        "u0_mpc3": float(first.control[0]),
        "u0_mpc3_start": float(a0["u"][0, 0]),
        "u0_discrete": float(disc_first.control[0]),
        "x_end_mpc3": float(a["x"][-1, 0]),
        "x_end_discrete": float(b["x"][-1, 0]),
        "step_us_mpc3": 1e6 * float(np.median(a["seconds"])),
        "step_us_discrete": 1e6 * float(np.median(b["seconds"])),
    }


def point_to_point(out: str, plt) -> Dict[str, float]:
    mass = 1.0  # kg: u = F / m
    f_max, v_max = 0.010, 0.02
    ctl = Controller(
        3, 3, horizon=10.0, control_period=TS,
        u_min=-f_max / mass, u_max=f_max / mass, u_softness=0.01,
        v_min=-v_max, v_max=v_max, v_softness=0.1,
    )
    steps = 400
    rec = closed_loop(ctl, [1.0, -0.6, 0.4], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], steps)
    force = mass * rec["u"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    names = ("x", "y", "z")
    for a in range(3):
        ax[0].plot(rec["t"], rec["x"][:, a], label=names[a])
        ax[1].plot(rec["t"], rec["v"][:, a], label=names[a])
        ax[2].step(rec["t"], 1e3 * force[:, a], where="post", label=names[a])
    for lim, axis in ((v_max, ax[1]), (1e3 * f_max, ax[2])):
        axis.axhline(lim, color="k", ls=":", lw=1, label="limit")
        axis.axhline(-lim, color="k", ls=":", lw=1)
    ax[0].set_ylabel("position [m]")
    ax[1].set_ylabel("velocity [m/s]")
    ax[2].set_ylabel("force [mN]")
    ax[2].set_xlabel("t [s]")
    for axis in ax:
        axis.grid(alpha=0.3)
        axis.legend(loc="right")
    fig.suptitle("3-axis point-to-point, MPC$^3$ n = 3, horizon 10 s, |v| <= 0.02 m/s, |F| <= 10 mN")
    fig.tight_layout()
    path = os.path.join(out, "point_to_point_3axis.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    settled = np.nonzero(np.linalg.norm(rec["x"], axis=1) < 0.01)[0]
    return {
        "path": path,
        "max_speed": float(np.abs(rec["v"]).max()),
        "max_force_mN": 1e3 * float(np.abs(force).max()),
        "final_error": float(np.linalg.norm(rec["x"][-1])),
        "settle_time": float(rec["t"][settled[0]]) if settled.size else float("nan"),
        "mean_iterations": float(np.mean(rec["iterations"])),
        "max_iterations": int(np.max(rec["iterations"])),
        "step_us": 1e6 * float(np.median(rec["seconds"])),
    }


def keepout(out: str, plt) -> Dict[str, float]:
    limits = dict(horizon=10.0, control_period=TS, u_min=-0.01, u_max=0.01, u_softness=0.01, v_min=-0.02, v_max=0.02,
                  v_softness=0.1)
    chaser, obstacle = Polytope.box(0.05), Polytope.box(0.1)
    at, identity, goal = np.array([0.3, 0.32, 0.0]), np.array([1.0, 0, 0, 0]), np.array([0.6, 0.6, 0.0])
    runs = {}
    for name, guarded in (("without keep-out", False), ("with keep-out", True)):
        ctl = Controller(3, 3, **limits)
        if guarded:
            ctl.set_keepout(chaser, [obstacle], threshold=1.5)
        x, v = np.zeros(3), np.zeros(3)
        path, s_t, t_fine = [], [], []
        for k in range(400):
            r = ctl.step(x, v, goal, obstacle_poses=[(at, identity)]) if guarded else ctl.step(x, v, goal)
            if not r.ok:
                raise RuntimeError(f"keep-out demo, step {k}: {r.status.name}")
            for t in np.linspace(0, TS, 5, endpoint=False):  # the applied trajectory between steps
                p = x + v * t + 0.5 * r.control * t * t
                path.append(p)
                t_fine.append(k * TS + t)
                s_t.append(scale_factor(chaser, (p, identity), obstacle, (at, identity)).s)
            x, v = plant(x, v, r.control)
        runs[name] = (np.array(path), np.array(t_fine), np.array(s_t), float(np.linalg.norm(x - goal)))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for name, (path, t, s_t, _) in runs.items():
        ax[0].plot(path[:, 0], path[:, 1], label=name)
        ax[1].plot(t, s_t, label=name)
    ax[0].add_patch(plt.Rectangle((at[0] - 0.1, at[1] - 0.1), 0.2, 0.2, color="grey", alpha=0.5,
                                  label="obstacle (20 cm cube)"))
    ax[0].plot(*goal[:2], "k*", label="goal")
    ax[0].set(xlabel="x [m]", ylabel="y [m]", title="path of the chaser centre (5 cm cube)", aspect="equal")
    ax[1].axhline(1.0, color="r", lw=1, label="contact (s = 1)")
    ax[1].axhline(1.5, color="k", lw=1, ls=":", label="s_thr = 1.5")
    ax[1].set(xlabel="t [s]", ylabel="scaling factor s", title="s on a 0.1 s grid (first 80 s)",
              xlim=(0, 80), ylim=(0, 4))
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(out, "keepout.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"path": path, "min_s_plain": float(runs["without keep-out"][2].min()),
            "min_s_keepout": float(runs["with keep-out"][2].min()),
            "error_keepout": runs["with keep-out"][3]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out", help="directory for the PNG plots (default: out)")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(args.out, exist_ok=True)
    a = fig3(args.out, plt)
    b = point_to_point(args.out, plt)
    c = keepout(args.out, plt)
    print("mpc3 demo")
    print(f"1. paper Fig. 3: 1-DoF, Ts = 0.5 s, p = 5 (dt = 2.5 s), n = 3, x0 = 1 m -> 0  [{a['path']}]")
    print(f"   first control held for Ts: MPC^3 (mean over Ts) {a['u0_mpc3']:+.4f}, discrete "
          f"{a['u0_discrete']:+.4f}, MPC^3 u(t0) as in the paper {a['u0_mpc3_start']:+.4f} m/s^2")
    print(f"   closed-loop cost sum Ts (u^2 + x^2) over 20 s: MPC^3 {a['cost_mpc3']:.4f}, "
          f"discrete {a['cost_discrete']:.4f}, MPC^3 u(t0) {a['cost_mpc3_u0']:.4f}")
    print(f"   x after 20 s: MPC^3 {a['x_end_mpc3']:+.2e} m, discrete {a['x_end_discrete']:+.2e} m")
    print(f"   median step through Python: MPC^3 {a['step_us_mpc3']:.1f} us, discrete "
          f"{a['step_us_discrete']:.1f} us (cffi call included; native numbers: bench/README.md)")
    print(f"2. 3-axis point-to-point, |v| <= 0.02 m/s soft 0.1, |F| <= 10 mN soft 0.01, 1 kg  [{b['path']}]")
    print(f"   max |v| {b['max_speed']:.4f} m/s, max |F| {b['max_force_mN']:.2f} mN, "
          f"within 1 cm after {b['settle_time']:.1f} s, final error {b['final_error']:.1e} m")
    print(f"   active-set iterations per step: mean {b['mean_iterations']:.2f}, max {b['max_iterations']}; "
          f"median step through Python {b['step_us']:.1f} us")
    print(f"3. keep-out, 20 cm cube on the straight path, s_thr = 1.5  [{c['path']}]")
    print(f"   min s without keep-out {c['min_s_plain']:.3f} (s < 1: collision), with keep-out "
          f"{c['min_s_keepout']:.3f}; final error with keep-out {c['error_keepout']:.1e} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
