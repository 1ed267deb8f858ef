"""The study's figures in the paper's layout (PNG, matplotlib's Agg backend).

* ``trajectory.png`` (paper Fig. 5): the path in 3-D and from above, coloured by guidance mode, with
  the bodies, the acquisition point and the camera cone at each mode switch (green: the port is in
  the cone, red: it is not).
* ``states.png`` (paper Fig. 6): velocity of the controlled point and force, commanded and
  delivered, with the limits.
* ``s_campaign.png`` (paper Fig. 7): s(t) of every run with s = 1 and s_thr, and the distribution
  of each run's minimum s while keep-out is on (the final docking, keep-out off, ends at capture).
"""

from __future__ import annotations

import itertools
import math
import os
from typing import List

import numpy as np

from .geometry import BORESIGHT, Geometry, matrix
from .scenario import Scenario
from .simulation import MODES, RunResult

MODE_COLOURS = {"approach": "tab:blue", "acquisition": "tab:orange", "docking": "tab:green",
                "docked": "k"}
AGENT_STYLES = ("-", "--")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _box_faces(centre: np.ndarray, R: np.ndarray, half: np.ndarray) -> List[np.ndarray]:
    corners = np.array(list(itertools.product(*[(-h, h) for h in half])))
    world = centre + corners @ R.T
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            idx = [i for i, c in enumerate(corners) if np.sign(c[axis]) == sign]
            quad = world[idx][[0, 1, 3, 2]]  # corner order around the face
            faces.append(quad)
    return faces


def _cone(apex: np.ndarray, axis: np.ndarray, half_angle: float, length: float, m: int = 24):
    """Lines of a cone (apex, unit axis) for plotting: the rim and a few generators."""
    u = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    r = length * math.tan(half_angle)
    phi = np.linspace(0, 2 * math.pi, m)
    rim = apex + length * axis + r * (np.outer(np.cos(phi), u) + np.outer(np.sin(phi), w))
    return rim, [np.vstack([apex, rim[k]]) for k in range(0, m - 1, m // 4)]


def trajectory(result: RunResult, scenario: Scenario, path: str) -> str:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = _plt()
    geo = Geometry(scenario)
    tr = result.trace
    fig = plt.figure(figsize=(13, 6))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    ax3.add_collection3d(Poly3DCollection(_box_faces(geo.target_position, geo.target_matrix,
                                                     np.array(scenario.target.half_extents)),
                                          facecolor="grey", edgecolor="k", alpha=0.35))
    h = np.array(scenario.target.half_extents)
    corner = geo.target_position - h
    ax2.add_patch(plt.Rectangle(corner[:2], 2 * h[0], 2 * h[1], color="grey", alpha=0.5, label="target"))
    circle = plt.Circle(geo.target_position[:2], scenario.guidance.routing_radius, fill=False, ls=":",
                        color="grey",
                        label=f"routing sphere {scenario.guidance.routing_radius:g} m (without keep-out)")
    ax2.add_patch(circle)
    for i, agent in enumerate(tr["agents"]):
        com, mode = agent["com"], agent["mode"]
        style = AGENT_STYLES[i % 2]
        for m_idx, name in enumerate(MODES):
            mask = mode == m_idx
            if not mask.any():
                continue
            # Break the line where the mode changes, so that each segment has one colour.
            seg = np.where(mask, 0.0, np.nan)[:, None] + com
            label = name if i == 0 else None
            ax3.plot(seg[:, 0], seg[:, 1], seg[:, 2], style, color=MODE_COLOURS[name], lw=1.6, label=label)
            ax2.plot(seg[:, 0], seg[:, 1], style, color=MODE_COLOURS[name], lw=1.6, label=label)
        port = geo.ports[scenario.agents[i].port]
        a_point = port.com_at(scenario.guidance.standoff)
        ax3.scatter(*a_point, marker="x", color="tab:red", s=40, label="acquisition point A" if i == 0 else None)
        ax2.plot(*a_point[:2], "x", color="tab:red", ms=8)
        ax2.annotate(f"chaser{i} start", com[0, :2], textcoords="offset points", xytext=(5, 5), fontsize=8)
        # The chaser body at the start, at every mode switch and at the end; cones at the switches.
        log = result.summary["agents"][i]["mode_log"]
        times = [tr["t"][0]] + [e["t"] for e in log] + [tr["t"][len(com) - 1]]
        for k, t in enumerate(times):
            j = min(int(np.searchsorted(tr["t"], t)), len(com) - 1)
            R = matrix(agent["q"][j])
            ax3.add_collection3d(Poly3DCollection(_box_faces(com[j], R, geo.chaser_half),
                                                  facecolor="tab:cyan", edgecolor="tab:blue", alpha=0.25))
            if 0 < k < len(times) - 1:
                apex = geo.chaser_port(com[j], R)
                seen = geo.in_fov(com[j], R, port.position)
                rim, lines = _cone(apex, R @ BORESIGHT, geo.fov_half_angle, 0.12)
                colour = "tab:green" if seen else "tab:red"
                ax3.plot(rim[:, 0], rim[:, 1], rim[:, 2], color=colour, lw=0.8)
                for ln in lines:
                    ax3.plot(ln[:, 0], ln[:, 1], ln[:, 2], color=colour, lw=0.8)
                ax2.plot(*(np.vstack([apex, apex + 0.12 * (R @ BORESIGHT)])[:, :2].T), color=colour, lw=1)
    ax3.plot([], [], color="tab:green", lw=0.8, label="camera cone, port seen")
    ax3.plot([], [], color="tab:red", lw=0.8, label="camera cone, port not seen")
    ax3.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="trajectory of the centre of mass")
    lo = np.minimum(np.min([a["com"].min(axis=0) for a in tr["agents"]], axis=0), -0.2)
    hi = np.maximum(np.max([a["com"].max(axis=0) for a in tr["agents"]], axis=0), 0.4)
    span = float(np.max(hi - lo)) / 2
    mid = (hi + lo) / 2
    ax3.set(xlim=(mid[0] - span, mid[0] + span), ylim=(mid[1] - span, mid[1] + span),
            zlim=(mid[2] - span, mid[2] + span))
    ax3.legend(fontsize=7, loc="upper left")
    ax2.set(xlabel="x [m]", ylabel="y [m]", title="seen from +z", aspect="equal")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=4)
    s = result.summary
    fig.suptitle(f"{scenario.name}: run {s['index']} (seed {s['seed']}), {s['outcome']} at "
                 f"t = {s['t_end']:.1f} s, keep-out {'on' if s['keepout'] else 'off'}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def states(result: RunResult, scenario: Scenario, path: str) -> str:
    plt = _plt()
    tr = result.trace
    count = len(tr["agents"])
    fig, axes = plt.subplots(2 * count, 1, figsize=(10, 3.4 * 2 * count), sharex=True)
    v_max, f_max = scenario.limits.velocity, 1e3 * scenario.limits.force
    for i, agent in enumerate(tr["agents"]):
        n = len(agent["velocity"])
        t = tr["t"][:n]
        ax_v, ax_f = axes[2 * i], axes[2 * i + 1]
        for axis, colour, name in zip(range(3), ("tab:blue", "tab:orange", "tab:green"), "xyz"):
            ax_v.plot(t, agent["velocity"][:, axis], color=colour, lw=1, label=f"v_{name}")
            ax_f.step(agent["t_cmd"], 1e3 * agent["force_cmd"][:, axis], where="post", color=colour, lw=1,
                      label=f"F_{name} commanded")
            ax_f.plot(t, 1e3 * agent["force"][:, axis], color=colour, lw=0.6, alpha=0.6, ls="--",
                      label=f"F_{name} delivered")
        for ax, lim in ((ax_v, v_max), (ax_f, f_max)):
            ax.axhline(lim, color="k", ls=":", lw=1, label="limit")
            ax.axhline(-lim, color="k", ls=":", lw=1)
            _shade_modes(ax, t, agent["mode"])
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right", ncol=4)
        # The background colours name the modes: one legend entry each, on the velocity panel.
        from matplotlib.patches import Patch

        handles, labels = ax_v.get_legend_handles_labels()
        for m_idx in sorted(set(int(m) for m in agent["mode"])):
            handles.append(Patch(color=MODE_COLOURS[MODES[m_idx]], alpha=0.15))
            labels.append(MODES[m_idx])
        ax_v.legend(handles, labels, fontsize=7, loc="upper right", ncol=4)
        ax_v.set_ylabel(f"chaser{i} velocity [m/s]")
        ax_f.set_ylabel(f"chaser{i} force [mN]")
        ax_v.set_ylim(-1.6 * v_max, 1.6 * v_max)
        ax_f.set_ylim(-1.6 * f_max, 1.6 * f_max)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{scenario.name}: velocity of the controlled (sensor) point and force (world axes); "
                 "background: guidance mode")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _shade_modes(ax, t: np.ndarray, mode: np.ndarray) -> None:
    change = np.flatnonzero(np.diff(mode)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(mode) - 1]])
    for a, b in zip(starts, ends):
        ax.axvspan(t[a], t[b], color=MODE_COLOURS[MODES[int(mode[a])]], alpha=0.07, lw=0)


def s_campaign(results: List[RunResult], scenario: Scenario, path: str) -> str:
    plt = _plt()
    pairs = list(results[0].s_min)
    fig, axes = plt.subplots(len(pairs), 2, figsize=(13, 4.2 * len(pairs)), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 1]})
    s_thr = scenario.keepout.threshold
    for row, pair in enumerate(pairs):
        ax, hist = axes[row]
        for r in results:
            ax.plot(r.s_time, r.s_min[pair], color="tab:blue", lw=0.5, alpha=0.25)
        overall = min(r.summary["min_s"][pair] for r in results)
        ax.axhline(1.0, color="tab:red", lw=1.2, label="s = 1 (contact)")
        ax.axhline(s_thr, color="k", lw=1, ls="--", label=f"s_thr = {s_thr:g}")
        ax.set(xlabel="t [s]", ylabel=f"s, {pair}", ylim=(0, 4),
               title=f"smallest s of each control period on the fine grid, {len(results)} runs; "
                     f"minimum {overall:.3f}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
        # Under keep-out: chaser-target before DOCKING (keep-out is off for the final approach).
        guarded = np.array([r.summary["min_s_keepout_phase"][pair] for r in results])
        edges = np.linspace(min(0.9, guarded.min()), max(s_thr + 0.1, guarded.max()), 61)
        hist.hist(guarded, bins=edges, color="tab:blue", alpha=0.8)
        hist.axvline(1.0, color="tab:red", lw=1.2)
        hist.axvline(s_thr, color="k", lw=1, ls="--")
        hist.set(xlabel="minimum s of a run under keep-out", ylabel="runs",
                 title=f"min {guarded.min():.3f}, median {np.median(guarded):.3f}")
        hist.grid(alpha=0.3)
    fig.suptitle(f"{scenario.name}: scaling factor s (paper Fig. 7); keep-out is off in the final "
                 "docking, where s falls to the capture's, and a docking run ends at capture")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def all_plots(results: List[RunResult], scenario: Scenario, out: str) -> List[str]:
    os.makedirs(out, exist_ok=True)
    paths = [s_campaign(results, scenario, os.path.join(out, "s_campaign.png"))]
    first = results[0]
    if first.trace is not None:
        paths.insert(0, trajectory(first, scenario, os.path.join(out, "trajectory.png")))
        paths.insert(1, states(first, scenario, os.path.join(out, "states.png")))
    return paths
