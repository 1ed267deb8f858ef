"""What a run and a campaign are judged by.

* s on the fine grid: every RK4 substep (>= 20 per control period) of the true poses. The chaser is
  scaled about its sensor point, as the keep-out does (s depends on the scaling centres, except at
  s = 1, contact, which is what ``collision`` means). A pair farther apart than ``S_EXACT`` times
  the sum of the bodies' circumradii has s >= that ratio >= S_EXACT, and the ratio is stored
  instead of solving the LP: every s below S_EXACT is exact.
* Limit excess: per world axis, how far the controlled point's velocity and the force (commanded
  by the MPC, and delivered by the thrusters) went over the paper's limits.
* Delta v = integral of |F_delivered| / m dt; solver iterations and step wall time per step.
"""

from __future__ import annotations

import math
from typing import Dict, List, Sequence

import numpy as np

from .. import Polytope, scale_factor
from .scenario import Scenario

S_EXACT = 4.0


def fine_scale_factor(body_a: Polytope, position_a: np.ndarray, attitude_a: np.ndarray, radius_a: float,
                      body_b: Polytope, position_b: np.ndarray, attitude_b: np.ndarray,
                      radius_b: float) -> float:
    """s of two posed bodies (exact below S_EXACT, else the lower bound from the radii)."""
    bound = float(np.linalg.norm(position_a - position_b)) / (radius_a + radius_b)
    if bound >= S_EXACT:
        return bound
    result = scale_factor(body_a, (position_a, attitude_a), body_b, (position_b, attitude_b))
    if not result.ok:
        raise RuntimeError(f"scale factor LP failed ({result.status.name}) on the fine grid")
    return result.s


class AgentMetrics:
    """Accumulates one chaser's limit excess and Delta v over a run."""

    def __init__(self, scenario: Scenario) -> None:
        self.v_max = scenario.limits.velocity
        self.f_max = scenario.limits.force
        self.mass = scenario.chaser.mass
        self.v_excess = 0.0
        self.f_command_excess = 0.0
        self.f_delivered_excess = 0.0
        self.delta_v = 0.0

    def command(self, force_world: np.ndarray) -> None:
        self.f_command_excess = max(self.f_command_excess, float(np.max(np.abs(force_world))) - self.f_max)

    def substep(self, velocity: np.ndarray, force_world: np.ndarray, h: float) -> None:
        self.v_excess = max(self.v_excess, float(np.max(np.abs(velocity))) - self.v_max)
        self.f_delivered_excess = max(self.f_delivered_excess, float(np.max(np.abs(force_world))) - self.f_max)
        self.delta_v += float(np.linalg.norm(force_world)) / self.mass * h

    def summary(self) -> Dict[str, float]:
        return {
            "velocity_excess": max(0.0, self.v_excess),
            "force_command_excess": max(0.0, self.f_command_excess),
            "force_delivered_excess": max(0.0, self.f_delivered_excess),
            "delta_v": self.delta_v,
        }


def controller_summary(iterations: Sequence[int], seconds: Sequence[float], failures: int) -> Dict[str, float]:
    it = np.asarray(iterations, float)
    us = 1e6 * np.asarray(seconds, float)
    return {
        "steps": int(it.size),
        "iterations_mean": float(it.mean()) if it.size else 0.0,
        "iterations_max": int(it.max()) if it.size else 0,
        "step_us_mean": float(us.mean()) if us.size else 0.0,
        "step_us_max": float(us.max()) if us.size else 0.0,
        "solver_failures": int(failures),
    }


def _stats(values: Sequence[float]) -> Dict[str, float]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return {"count": 0}
    return {"count": int(v.size), "min": float(v.min()), "p01": float(np.percentile(v, 1)),
            "p05": float(np.percentile(v, 5)), "median": float(np.median(v)), "mean": float(v.mean()),
            "max": float(v.max())}


def campaign_summary(runs: List[dict]) -> dict:
    """The campaign's figures from the runs' summaries (ordered by index)."""
    outcomes: Dict[str, int] = {}
    for r in runs:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    agents = [a for r in runs for a in r["agents"]]
    pairs = sorted({p for r in runs for p in r["min_s"]})
    docked = outcomes.get("docked", 0)
    steps = sum(a["controller"]["steps"] for a in agents)
    return {
        "runs": len(runs),
        "docked": docked,
        "success_rate": docked / len(runs) if runs else 0.0,
        "outcomes": outcomes,
        "runs_with_s_below_1": sum(1 for r in runs if any(v is not None and v < 1.0 for v in r["min_s"].values())),
        "min_s": {p: _stats([r["min_s"][p] for r in runs]) for p in pairs},
        "min_s_keepout_phase": {p: _stats([r["min_s_keepout_phase"][p] for r in runs]) for p in pairs},
        "time_to_dock": _stats([a["time_to_dock"] for a in agents if a["time_to_dock"] is not None]),
        "capture": {k: max((a["capture"][k] for a in agents if a["capture"]), default=None)
                    for k in ("gap", "lateral", "speed", "attitude_deg")},
        "worst_velocity_excess": max(a["limits"]["velocity_excess"] for a in agents),
        "worst_force_command_excess": max(a["limits"]["force_command_excess"] for a in agents),
        "worst_force_delivered_excess": max(a["limits"]["force_delivered_excess"] for a in agents),
        "delta_v": _stats([a["limits"]["delta_v"] for a in agents]),
        "iterations_mean": (sum(a["controller"]["iterations_mean"] * a["controller"]["steps"] for a in agents)
                            / steps if steps else 0.0),
        "iterations_max": max(a["controller"]["iterations_max"] for a in agents),
        "step_us_mean": (sum(a["controller"]["step_us_mean"] * a["controller"]["steps"] for a in agents)
                         / steps if steps else 0.0),
        "step_us_max": max(a["controller"]["step_us_max"] for a in agents),
        "solver_failures": sum(a["controller"]["solver_failures"] for a in agents),
        "mode_switches_mean": float(np.mean([len(a["mode_log"]) for a in agents])),
        "aborts": sum(1 for a in agents for e in a["mode_log"] if e["from"] == "docking" and e["to"] != "docked"),
    }
