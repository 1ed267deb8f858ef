"""One closed-loop docking run, with one or two chasers.

Each control period, for every chaser still flying: its guidance picks the mode and the goals from
the true state (the paper's process noise is already in the velocities: navigation is otherwise
perfect), its MPC³ controller plans for the sensor point with keep-out against the target and the
other chaser, and the planned world force goes to the thrusters. Then every chaser's 6-DoF plant
advances ``substeps`` RK4 steps, and after each one the run measures s for every pair of bodies and
checks the soft-capture latch. A run ends when every chaser has docked, on contact (s < 1), after
``max_consecutive_failures`` failed solver steps in a row, or at ``duration`` (timeout).

Run ``i`` of seed ``S`` draws its noise from ``SeedSequence([S, i])`` (one child stream per chaser),
so it is reproducible on its own, in any process, in any order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from .control import Mpc, Obstacle
from .dynamics import Plant, thruster_force
from .geometry import Geometry, matrix
from .guidance import Guidance, Mode
from .metrics import AgentMetrics, controller_summary, fine_scale_factor
from .scenario import Scenario, ScenarioError

MODES = [m.value for m in Mode]
KEEPOUT_MODES = (Mode.APPROACH, Mode.ACQUISITION)  # the target is a keep-out obstacle


@dataclass(frozen=True)
class RunOptions:
    keepout: bool = True  # False: no keep-out rows, routing round the small sphere (it collides)
    trace: bool = False  # keep the full histories for plots (campaigns keep s per period only)
    # False: bodies pass through each other after a contact, to measure how deep the overlap
    # would go (the run is still a 'collision').
    stop_at_contact: bool = True


@dataclass
class RunResult:
    summary: dict  # JSON-serialisable
    s_time: np.ndarray  # end of each control period [s]
    s_min: Dict[str, np.ndarray]  # per pair, the smallest s of that period on the fine grid
    trace: Optional[dict] = None  # with RunOptions(trace=True)


def run_streams(seed: int, index: int, count: int) -> List[np.random.Generator]:
    """The noise streams of run ``index``: one per chaser, from SeedSequence([seed, index])."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence([seed, index]).spawn(count)]


@dataclass
class _Chaser:
    """One chaser in the loop."""

    name: str
    plant: Plant
    guidance: Guidance
    mpc: Mpc
    metrics: AgentMetrics
    force_body: np.ndarray = field(default_factory=lambda: np.zeros(3))
    attitude_goal: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    failures_in_row: int = 0
    docked_at: Optional[float] = None
    capture: Optional[dict] = None

    @property
    def flying(self) -> bool:
        return self.docked_at is None

    def sensor_state(self, geometry: Geometry):
        """Position and velocity of the sensor point, the MPC's state."""
        p = self.plant
        R = matrix(p.q)
        d = geometry.sensor_offset
        return p.r + R @ d, p.v + R @ np.cross(p.omega, d), R


def _obstacles(i: int, keepout_target: bool, chasers: List[_Chaser], paths: List[Optional[np.ndarray]],
               geometry: Geometry) -> List[Obstacle]:
    """Chaser i's keep-out scene: the target (unless docking) and every other chaser, the latter
    as a moving obstacle (its body about its sensor point, its predicted path)."""
    scene = []
    if keepout_target:
        scene.append(Obstacle(geometry.target, geometry.target_position, geometry.target_attitude))
    for j, other in enumerate(chasers):
        if j != i:
            position, _, _ = other.sensor_state(geometry)
            scene.append(Obstacle(geometry.chaser, position, other.plant.q.copy(), paths[j]))
    return scene


def check_clearance(scenario: Scenario, geometry: Geometry) -> None:
    """Refuse initial poses in contact (s <= 1) with the target or with each other."""
    poses = []
    for i, a in enumerate(scenario.agents):
        q = np.array(a.attitude)
        p = geometry.sensor_goal(np.array(a.position), q)
        s = fine_scale_factor(geometry.chaser, p, q, geometry.chaser_radius, geometry.target,
                              geometry.target_position, geometry.target_attitude, geometry.target_radius)
        if s <= 1.0:
            raise ScenarioError(f"agents[{i}].position: the chaser starts in contact with the target (s = {s:.3f})")
        for j, (pj, qj) in enumerate(poses):
            s = fine_scale_factor(geometry.chaser, p, q, geometry.chaser_radius, geometry.chaser, pj, qj,
                                  geometry.chaser_radius)
            if s <= 1.0:
                raise ScenarioError(f"agents[{i}].position: the chaser starts in contact with agents[{j}] (s = {s:.3f})")
        poses.append((p, q))


def run(scenario: Scenario, seed: int, index: int, options: RunOptions = RunOptions()) -> RunResult:
    """Fly run ``index`` of ``seed``: one or two chasers until docked, contact, persistent solver
    failure or ``duration``."""
    loop = _Loop(scenario, seed, index, options)
    period = scenario.controller.control_period
    for k in range(int(round(scenario.duration / period))):
        t = k * period
        loop.plan(t)
        if loop.outcome is not None:
            loop.t_end = t
            break
        loop.advance(t)
        if loop.outcome is not None:
            break
        if not any(c.flying for c in loop.chasers):
            loop.finish("docked", "every chaser captured at its port", t + period)
            break
    return loop.result()


class _Loop:
    """The state of one run between control periods."""

    def __init__(self, scenario: Scenario, seed: int, index: int, options: RunOptions) -> None:
        self.scenario, self.seed, self.index, self.options = scenario, seed, index, options
        self.geometry = geometry = Geometry(scenario)
        check_clearance(scenario, geometry)
        self.keepout = options.keepout and scenario.keepout.enabled
        streams = run_streams(seed, index, len(scenario.agents))
        self.chasers = [
            _Chaser(f"chaser{i}", Plant(scenario, i, streams[i]),
                    Guidance(scenario, geometry, geometry.ports[agent.port], self.keepout),
                    Mpc(scenario, geometry, self.keepout), AgentMetrics(scenario))
            for i, agent in enumerate(scenario.agents)
        ]
        pairs = [f"{c.name}-target" for c in self.chasers]
        if len(self.chasers) == 2:
            pairs.append(f"{self.chasers[0].name}-{self.chasers[1].name}")
        self.min_s = {key: math.inf for key in pairs}
        # The same minimum over the time the pair is under keep-out (chaser-target: not in DOCKING).
        self.min_s_guarded = dict(self.min_s)
        self.target_pairs = {f"{c.name}-target": c for c in self.chasers}
        self.s_time: List[float] = []
        self.s_min: Dict[str, List[float]] = {key: [] for key in pairs}
        self.trace = _Trace(len(self.chasers), pairs) if options.trace else None
        self.outcome: Optional[str] = None
        self.reason = ""
        self.t_end = scenario.duration
        self.first_contact: Optional[str] = None

    def finish(self, outcome: str, reason: str, t: float) -> None:
        self.outcome, self.reason, self.t_end = outcome, reason, t

    def plan(self, t: float) -> None:
        """Guidance, MPC step and thruster command of every flying chaser at time t."""
        sc, geo, chasers = self.scenario, self.geometry, self.chasers
        period = sc.controller.control_period
        # Predictions from the previous plans, taken before anyone plans again this period (a
        # docked chaser is static); one chaser alone needs none.
        paths = [c.mpc.predicted_positions(period) if c.flying and len(chasers) > 1 else None
                 for c in chasers]
        for i, c in enumerate(chasers):
            if not c.flying:
                continue
            p = c.plant
            position, velocity, _ = c.sensor_state(geo)
            cmd = c.guidance.update(t, p.r, p.v, p.q, p.omega, position)
            c.mpc.set_speed(cmd.speed)
            result = c.mpc.step(position, velocity, cmd.goal, p.q.copy(),
                                _obstacles(i, cmd.keepout_target, chasers, paths, geo))
            if result.ok:
                force_world = sc.chaser.mass * result.control
                c.failures_in_row = 0
            else:  # coast: no plan to trust; the controller restarts cold next period
                force_world = np.zeros(3)
                c.failures_in_row += 1
                if c.failures_in_row >= sc.controller.max_consecutive_failures and self.outcome is None:
                    self.finish("solver failure", f"{c.name}: {c.failures_in_row} failed steps in a "
                                f"row ({result.status.name})", t)
            c.force_body = thruster_force(p.q, force_world, sc.dynamics.thrust_max)
            c.attitude_goal = cmd.attitude
            c.metrics.command(force_world)
            if self.trace is not None:
                self.trace.command(i, t, cmd, force_world, result.keepout_rows)

    def advance(self, t: float) -> None:
        """One control period of the plants, measured after every substep."""
        sc = self.scenario
        substeps = sc.dynamics.substeps
        h = sc.controller.control_period / substeps
        period_min = {key: math.inf for key in self.min_s}
        for j in range(substeps):
            t_sub = t + (j + 1) * h
            states = []
            for c in self.chasers:
                if c.flying:
                    c.plant.substep(c.force_body, c.attitude_goal)
                position, velocity, R = c.sensor_state(self.geometry)
                force_world = R @ c.force_body if c.flying else np.zeros(3)
                if c.flying:
                    c.metrics.substep(velocity, force_world, h)
                states.append((position, velocity, force_world))
            s_now = self._scale_factors(states)
            for key, s in s_now.items():
                period_min[key] = min(period_min[key], s)
                self.min_s[key] = min(self.min_s[key], s)
                if key not in self.target_pairs or self.target_pairs[key].guidance.mode in KEEPOUT_MODES:
                    self.min_s_guarded[key] = min(self.min_s_guarded[key], s)
            if self.trace is not None:
                self.trace.substep(t_sub, self.chasers, states, s_now)
            contact = [key for key, s in s_now.items() if s < 1.0]
            if contact and self.first_contact is None:
                self.first_contact = f"{contact[0]}: s = {s_now[contact[0]]:.4f} at t = {t_sub:.3f} s"
                if self.options.stop_at_contact:
                    self.finish("collision", self.first_contact, t_sub)
                    break
            self._latch(t_sub)
        self.s_time.append(t + sc.controller.control_period)
        for key in self.s_min:
            self.s_min[key].append(period_min[key])

    def _scale_factors(self, states: list) -> Dict[str, float]:
        """s on the fine grid: each flying chaser against the target, and chaser against chaser."""
        geo, chasers = self.geometry, self.chasers
        s_now = {}
        for i, c in enumerate(chasers):
            if c.flying:
                s_now[f"{c.name}-target"] = fine_scale_factor(
                    geo.chaser, states[i][0], c.plant.q, geo.chaser_radius,
                    geo.target, geo.target_position, geo.target_attitude, geo.target_radius)
        if len(chasers) == 2:
            a, b = chasers
            s_now[f"{a.name}-{b.name}"] = fine_scale_factor(
                geo.chaser, states[0][0], a.plant.q, geo.chaser_radius,
                geo.chaser, states[1][0], b.plant.q, geo.chaser_radius)
        return s_now

    def _latch(self, t: float) -> None:
        """The soft-capture latch of every chaser in DOCKING."""
        for c in self.chasers:
            if c.flying and c.guidance.mode is Mode.DOCKING:
                p = c.plant
                errors = self.geometry.port_errors(c.guidance.port, p.r, p.v, p.q, p.omega)
                if errors["gap"] <= self.scenario.guidance.capture_gap and c.guidance.capture(t, errors):
                    c.docked_at, c.capture = t, errors
                    p.x[3:6] = 0.0  # latched to the stationary target
                    p.x[10:13] = 0.0

    def result(self) -> RunResult:
        if self.outcome is None:
            modes = ", ".join(f"{c.name} in {c.guidance.mode.value}" for c in self.chasers if c.flying)
            self.reason = f"{self.scenario.duration:g} s elapsed ({modes})"
            self.outcome = "timeout"
        if self.first_contact is not None and self.outcome != "collision":  # flown through it
            self.outcome, self.reason = "collision", (
                f"{self.first_contact}; flown on through it, then {self.outcome}: {self.reason}")
        summary = {
            "index": self.index,
            "seed": self.seed,
            "scenario": self.scenario.name,
            "keepout": self.keepout,
            "stop_at_contact": self.options.stop_at_contact,
            "outcome": self.outcome,
            "reason": self.reason,
            "t_end": self.t_end,
            "min_s": _finite(self.min_s),
            "min_s_keepout_phase": _finite(self.min_s_guarded),
            "agents": [_agent_summary(c) for c in self.chasers],
        }
        return RunResult(summary, np.array(self.s_time), {k: np.array(v) for k, v in self.s_min.items()},
                         self.trace.arrays() if self.trace is not None else None)


def _finite(values: Dict[str, float]) -> Dict[str, Optional[float]]:
    """inf (a pair never measured, e.g. a run that ended in its first period) as None, for JSON."""
    return {k: (v if math.isfinite(v) else None) for k, v in values.items()}


def _agent_summary(c: _Chaser) -> dict:
    return {
        "name": c.name,
        "port": c.guidance.port.face,
        "docked": c.docked_at is not None,
        "time_to_dock": c.docked_at,
        "final_mode": c.guidance.mode.value,
        "capture": c.capture,
        "mode_log": c.guidance.log,
        "limits": c.metrics.summary(),
        "controller": controller_summary(c.mpc.iterations, c.mpc.step_seconds, c.mpc.failures),
    }


class _Trace:
    """Full histories for the plots of one run."""

    def __init__(self, count: int, pairs: List[str]) -> None:
        self.count = count
        self.t_cmd: List[List[float]] = [[] for _ in range(count)]
        self.goal: List[list] = [[] for _ in range(count)]
        self.force_cmd: List[list] = [[] for _ in range(count)]
        self.mode_cmd: List[list] = [[] for _ in range(count)]
        self.rows: List[list] = [[] for _ in range(count)]
        self.t: List[float] = []
        self.com: List[list] = [[] for _ in range(count)]
        self.sensor: List[list] = [[] for _ in range(count)]
        self.q: List[list] = [[] for _ in range(count)]
        self.velocity: List[list] = [[] for _ in range(count)]
        self.force: List[list] = [[] for _ in range(count)]
        self.mode: List[list] = [[] for _ in range(count)]
        self.s: Dict[str, List[float]] = {p: [] for p in pairs}

    def command(self, i: int, t: float, cmd, force_world: np.ndarray, rows: int) -> None:
        self.t_cmd[i].append(t)
        self.goal[i].append(cmd.goal.copy())
        self.force_cmd[i].append(force_world.copy())
        self.mode_cmd[i].append(MODES.index(cmd.mode.value))
        self.rows[i].append(rows)

    def substep(self, t: float, chasers: List[_Chaser], states: list, s_now: Dict[str, float]) -> None:
        self.t.append(t)
        for i, c in enumerate(chasers):
            self.com[i].append(c.plant.r.copy())
            self.sensor[i].append(states[i][0])
            self.q[i].append(c.plant.q.copy())
            self.velocity[i].append(states[i][1])
            self.force[i].append(states[i][2])
            self.mode[i].append(MODES.index(c.guidance.mode.value))
        for key in self.s:
            self.s[key].append(s_now.get(key, math.nan))

    def arrays(self) -> dict:
        out = {"t": np.array(self.t), "s": {k: np.array(v) for k, v in self.s.items()}, "agents": []}
        for i in range(self.count):
            out["agents"].append({name: np.array(getattr(self, name)[i]) for name in (
                "t_cmd", "goal", "force_cmd", "mode_cmd", "rows", "com", "sensor", "q", "velocity",
                "force", "mode")})
        return out
