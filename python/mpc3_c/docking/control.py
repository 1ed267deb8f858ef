"""One chaser's MPC³ controller: its options, its keep-out scene, its step.

The MPC sees a 3-axis double integrator: the chaser's sensor (UWB) point, u = F/m. Its options are
built in one function (``controller_options``) and its obstacles in one type (``Obstacle``), so that
the whole application changes in one place when the library does.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .. import Controller, Polytope, StepResult
from .geometry import Geometry
from .scenario import Scenario


@dataclass(frozen=True)
class Obstacle:
    """A keep-out obstacle for one step: its body, its pose now and, for a moving obstacle, its
    predicted positions at the controller's n+1 nodes (None: static at its pose)."""

    body: Polytope
    position: np.ndarray
    attitude: np.ndarray
    path: Optional[np.ndarray] = None


def controller_options(scenario: Scenario, speed: float) -> dict:
    """The MPC's options for a per-axis velocity limit ``speed`` (the paper's limits otherwise).

    The control is held for a control period (zero-order hold), so the controller returns the
    plan's mean control over that period and enforces the limits on it and on the velocity at
    its end (``applied_control='sample_mean'``): applying u(t0) over 1 s limit-cycles."""
    c, lim = scenario.controller, scenario.limits
    u_max = lim.force / scenario.chaser.mass
    return dict(
        horizon=c.horizon, control_period=c.control_period, applied_control="sample_mean",
        position_weight=c.position_weight, velocity_weight=c.velocity_weight,
        control_weight=c.control_weight, slack_weight=c.slack_weight,
        u_min=-u_max, u_max=u_max, u_softness=lim.force_softness,
        v_min=-speed, v_max=speed, v_softness=lim.velocity_softness,
    )


class Mpc:
    """A Controller with the scenario's options, keep-out bodies and bookkeeping."""

    def __init__(self, scenario: Scenario, geometry: Geometry, keepout: bool) -> None:
        self.scenario = scenario
        self.geometry = geometry
        self.keepout = keepout
        self.speed = scenario.limits.velocity
        c = scenario.controller
        self.ctl = Controller(c.order, 3, **controller_options(scenario, self.speed))
        self._bodies: Tuple[int, ...] = ()  # ids of the obstacle bodies set on the controller
        self.step_seconds: List[float] = []
        self.iterations: List[int] = []
        self.failures = 0
        self.has_plan = False  # whether the last step left a plan (configure drops it)

    def set_speed(self, speed: float) -> None:
        if speed != self.speed:
            self.ctl.configure(**controller_options(self.scenario, speed))
            self.speed = speed
            self.has_plan = False

    def _set_bodies(self, obstacles: Sequence[Obstacle]) -> None:
        ids = tuple(id(o.body) for o in obstacles)
        if ids == self._bodies:
            return
        k = self.scenario.keepout
        self.ctl.set_keepout(self.geometry.chaser, [o.body for o in obstacles], enabled=bool(obstacles),
                             threshold=k.threshold, activation_radius=k.activation_radius,
                             softness=k.softness, passes=k.passes)
        self._bodies = ids

    def step(self, position: np.ndarray, velocity: np.ndarray, goal: np.ndarray,
             attitude: np.ndarray, obstacles: Sequence[Obstacle]) -> StepResult:
        """One control step; keep-out against ``obstacles`` (the chaser's attitude held)."""
        obstacles = list(obstacles) if self.keepout else []
        self._set_bodies(obstacles)
        t0 = time.perf_counter()
        if obstacles:
            result = self.ctl.step(position, velocity, goal,
                                   obstacle_poses=[(o.position, o.attitude) for o in obstacles],
                                   obstacle_paths=[o.path for o in obstacles],
                                   chaser_attitude=attitude)
        else:
            result = self.ctl.step(position, velocity, goal)
        self.step_seconds.append(time.perf_counter() - t0)
        self.iterations.append(result.iterations)
        self.has_plan = result.ok
        if not result.ok:
            self.failures += 1
        return result

    def predicted_positions(self, delay: float) -> Optional[np.ndarray]:
        """The last plan's positions at this controller's nodes of a step taken ``delay`` seconds
        after that plan (clipped to its horizon), or None without a plan."""
        if not self.has_plan:
            return None
        t = np.clip(self.ctl.node_times + delay, 0.0, self.scenario.controller.horizon)
        return self.ctl.evaluate(t)[0]
