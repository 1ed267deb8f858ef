"""The paper's multi-mode guidance (Sec. IV, Fig. 5): approach, acquisition, docking.

APPROACH     fly to the acquisition point A on the docking axis, ``standoff`` in front of the port,
             routed around the target (a small sphere picks the way round; with keep-out the
             carrot runs along a tangent to the region s < routing_clearance); no vision;
             keep-out on.
ACQUISITION  hold A, point the camera at the port; keep-out on. Docking starts when the port is
             well inside the camera cone and position, speed, rate and attitude are settled, all
             held for ``dwell`` seconds.
DOCKING      keep-out off for the target; fly along the axis to the port (slower) until the soft
             capture latches (the simulation checks the capture every substep).
DOCKED       the end.

Every switch has hysteresis (entering thresholds stricter than leaving ones) and a minimum time in
the mode, so noise cannot make the mode chatter; each switch is logged as (t, from, to, reason).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Callable, List, Optional, Tuple

import numpy as np
from scipy.optimize import minimize_scalar

from .. import scale_factor
from .geometry import Geometry, Port, attitude_error, matrix
from .scenario import Scenario


class Mode(str, enum.Enum):
    APPROACH = "approach"
    ACQUISITION = "acquisition"
    DOCKING = "docking"
    DOCKED = "docked"


@dataclass(frozen=True)
class Command:
    """What guidance asks of the controllers for one control period."""

    mode: Mode
    goal: np.ndarray  # the MPC's goal for the sensor point, world
    attitude: np.ndarray  # the attitude controller's goal (w, x, y, z)
    keepout_target: bool  # whether the target is a keep-out obstacle now
    speed: float  # per-axis velocity limit for the MPC [m/s]
    routed: bool  # whether the goal is a routing point instead of A


def route(position: np.ndarray, goal: np.ndarray, centre: np.ndarray, radius: float, lead: float,
          side: Optional[np.ndarray],
          reach: Optional[Callable[[np.ndarray], float]] = None) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """The routing point ("carrot") for flying from ``position`` to ``goal`` around the target at
    ``centre``, and the side taken.

    The region gone round is the sphere (``centre``, ``radius``), or with ``reach`` (the distance
    from the centre to the region's boundary along a unit direction) a convex star-shaped region.
    If the segment position -> goal clears the region, the goal itself (side None). Otherwise the
    point ``lead`` metres beyond the tangent point T, along the tangent from ``position`` in the
    plane of position, centre and goal, on the goal's side (for a region given by ``reach``, T is
    found numerically).
    The segment to the carrot touches the region only at T, and on the boundary (T = position) it
    still points ahead, so the chaser slides round instead of stopping. Inside the region the
    carrot is the boundary point an arc ``lead`` ahead of the point straight out.

    ``side`` is the unit normal of that plane: once routing has begun the caller passes it back, so
    the way round stays the same even when position, centre and goal are (nearly) collinear, the
    straight-behind case, where the plane is ill-defined and noise would flip it.
    """
    if _clears(position, goal, centre, radius, reach):
        return goal, None
    u = position - centre
    d = float(np.linalg.norm(u))
    u_hat = u / d
    if side is None:
        g = goal - centre
        side = np.cross(u_hat, g)
        if np.linalg.norm(side) < 1e-3 * float(np.linalg.norm(g)):
            # Collinear: go round over the world axis least aligned with the line of approach.
            side = np.cross(u_hat, np.eye(3)[int(np.argmin(np.abs(u_hat)))])
        side = side / np.linalg.norm(side)
    w_hat = np.cross(side, u_hat)
    w_hat /= np.linalg.norm(w_hat)

    def boundary(phi: float) -> np.ndarray:  # in-plane, phi from u_hat towards w_hat
        e = math.cos(phi) * u_hat + math.sin(phi) * w_hat
        return (radius if reach is None else reach(e)) * e

    rho0 = float(np.linalg.norm(boundary(0.0)))
    if d < rho0:
        return centre + boundary(lead / rho0), side
    if reach is None:
        leg = math.sqrt(d * d - radius * radius)  # position to T
        return position + (leg + lead) * (radius * w_hat - leg * u_hat) / d, side

    def seen(phi: float) -> float:  # minus the angle at position between the centre and b(phi)
        b = boundary(phi)
        return -math.atan2(float(b @ w_hat), d - float(b @ u_hat))

    # For a convex region the angle is unimodal in phi; its maximum is the tangent point.
    best = minimize_scalar(seen, bounds=(0.0, math.pi), method="bounded", options={"xatol": 1e-3})
    tangent = centre + boundary(float(best.x))
    direction = tangent - position
    return tangent + lead * direction / np.linalg.norm(direction), side


def _clears(position: np.ndarray, goal: np.ndarray, centre: np.ndarray, radius: float,
            reach: Optional[Callable[[np.ndarray], float]]) -> bool:
    """Whether the segment position -> goal stays out of the region gone round."""
    seg = goal - position
    if reach is None:
        t = float(np.clip(np.dot(centre - position, seg) / max(float(seg @ seg), 1e-300), 0.0, 1.0))
        return bool(np.linalg.norm(position + t * seg - centre) >= radius)

    def depth(t: float) -> float:  # |x - c| / reach: < 1 inside, convex along a line for a gauge
        x = position + t * seg - centre
        r = float(np.linalg.norm(x))
        return r / reach(x / r) if r > 0.0 else 0.0

    best = minimize_scalar(depth, bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-3})
    return min(float(best.fun), depth(0.0), depth(1.0)) >= 1.0


class Guidance:
    """The mode machine of one chaser."""

    def __init__(self, scenario: Scenario, geometry: Geometry, port: Port, keepout: bool = True) -> None:
        self.g = scenario.guidance
        self.keepout = keepout  # whether routing points must satisfy the keep-out
        self.geometry = geometry
        self.port = port
        self.cruise_speed = scenario.limits.velocity
        self.acquisition_com = port.com_at(self.g.standoff)
        # Aim 1/2 capture range short of contact: the latch closes within capture_gap, and an
        # uncaptured chaser holds off the face instead of pressing on it.
        self.docked_com = port.com_at(0.5 * self.g.capture_gap)
        self.mode = Mode.APPROACH
        self.mode_since = 0.0
        self.aligned_since: Optional[float] = None
        self.side: Optional[np.ndarray] = None
        self.log: List[dict] = []

    def _switch(self, t: float, mode: Mode, reason: str) -> None:
        self.log.append({"t": round(t, 6), "from": self.mode.value, "to": mode.value, "reason": reason})
        self.mode, self.mode_since, self.aligned_since = mode, t, None

    def capture(self, t: float, errors: dict) -> bool:
        """Latch if the port errors are within the capture tolerances (in DOCKING only)."""
        g = self.g
        if self.mode is not Mode.DOCKING:
            return False
        ok = (errors["gap"] <= g.capture_gap and errors["lateral"] <= g.capture_lateral
              and errors["speed"] <= g.capture_speed and errors["attitude_deg"] <= g.capture_attitude_deg)
        if ok:
            self._switch(t, Mode.DOCKED, f"captured: gap {1e3 * errors['gap']:.1f} mm, lateral "
                         f"{1e3 * errors['lateral']:.1f} mm, speed {1e3 * errors['speed']:.2f} mm/s, "
                         f"attitude {errors['attitude_deg']:.2f} deg")
        return ok

    def update(self, t: float, r: np.ndarray, v: np.ndarray, q: np.ndarray, omega: np.ndarray,
               sensor: np.ndarray) -> Command:
        """Switch modes if due, then the command for the next control period."""
        g, geo = self.g, self.geometry
        R = matrix(q)
        settled = t - self.mode_since >= g.min_mode_time
        to_a = float(np.linalg.norm(r - self.acquisition_com))
        if self.mode is Mode.APPROACH:
            if settled and to_a < g.acquire_radius:
                self._switch(t, Mode.ACQUISITION, f"within {g.acquire_radius:g} m of A")
        elif self.mode is Mode.ACQUISITION:
            if settled and to_a > g.acquire_exit_radius:
                self._switch(t, Mode.APPROACH, f"{to_a:.3f} m from A (> {g.acquire_exit_radius:g})")
            else:
                aligned = (
                    geo.in_fov(r, R, self.port.position, g.fov_enter_fraction)
                    and to_a < g.align_position
                    and float(np.linalg.norm(v)) < g.align_speed
                    and math.degrees(float(np.linalg.norm(omega))) < g.align_rate_deg
                    and math.degrees(attitude_error(q, self.port.attitude)) < g.align_attitude_deg
                )
                if not aligned:
                    self.aligned_since = None
                elif self.aligned_since is None:
                    self.aligned_since = t
                if settled and aligned and t - self.aligned_since >= g.dwell:
                    self._switch(t, Mode.DOCKING, f"port in FOV and aligned for {g.dwell:g} s")
        elif self.mode is Mode.DOCKING and settled:
            errors = geo.port_errors(self.port, r, v, q, omega)
            if not geo.in_fov(r, R, self.port.position):
                self._switch(t, Mode.ACQUISITION, "port left the camera cone")
            elif errors["lateral"] > g.abort_lateral:
                self._switch(t, Mode.ACQUISITION, f"lateral offset {errors['lateral']:.3f} m "
                             f"(> {g.abort_lateral:g})")
        return self._command(r, sensor)

    def _reach(self, direction: np.ndarray) -> float:
        """Distance from the target centre, along a unit direction, to where the chaser (docked
        attitude) has s = routing_clearance: s is positively 1-homogeneous in the offset from the
        target (fixed attitudes), so one LP at unit offset gives it."""
        geo = self.geometry
        result = scale_factor(geo.chaser, (geo.target_position + direction, self.port.attitude),
                              geo.target, (geo.target_position, geo.target_attitude))
        if not result.ok:
            raise RuntimeError(f"routing: scale factor LP failed ({result.status.name})")
        return self.g.routing_clearance / result.s

    def _command(self, r: np.ndarray, sensor: np.ndarray) -> Command:
        geo, port = self.geometry, self.port
        if self.mode is Mode.APPROACH:
            goal = geo.sensor_goal(self.acquisition_com, port.attitude)
            routed = False
            if self.g.routing:
                # Without keep-out the chaser goes round the small sphere; with keep-out round the
                # region s < routing_clearance, until the straight line to A clears it: so that
                # the carrot is never where keep-out forbids, never straight behind a keep-out
                # face (where the chaser would stop), and the rows are a margin, not the route.
                carrot, self.side = route(sensor, goal, geo.target_position, self.g.routing_radius,
                                          self.g.routing_lead, self.side,
                                          self._reach if self.keepout else None)
                routed = carrot is not goal
                goal = carrot
            return Command(self.mode, goal, port.attitude, True, self.cruise_speed, routed)
        if self.mode is Mode.ACQUISITION:
            self.side = None
            return Command(self.mode, geo.sensor_goal(self.acquisition_com, port.attitude),
                           geo.pointing_attitude(r, port), True, self.cruise_speed, False)
        goal = geo.sensor_goal(self.docked_com, port.attitude)
        return Command(self.mode, goal, port.attitude, False, self.g.docking_speed, False)
