"""The docking scenario: dataclasses with checked fields, loaded from TOML or JSON.

Every number of the study lives here, with the paper's case (Sec. IV) as the default. A file only
needs the fields it changes; every field is checked when the scenario is built, and a bad one is
reported by its dotted name (``controller.horizon: must be > control_period (1), got 0.5``).
Units: SI (m, s, kg, N, N m, rad/s); angles in the files are in degrees (fields ending ``_deg``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any, Dict, List, Tuple

FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
BUNDLED = ("paper", "two_chasers", "behind_face")


class ScenarioError(ValueError):
    """A scenario field is missing, unknown, of the wrong type or out of range (message names it)."""


# ---- field declarations ---------------------------------------------------------------------
# Each field carries its check in its metadata, so that loading and validation stay one table.
def number(default: float, *, gt: float | None = None, ge: float | None = None,
           lt: float | None = None, le: float | None = None, integer: bool = False) -> Any:
    return field(default=default, metadata=dict(kind="int" if integer else "float", gt=gt, ge=ge,
                                                lt=lt, le=le))


def vector(default: Tuple[float, ...], *, size: int = 3, positive: bool = False) -> Any:
    return field(default=tuple(default), metadata=dict(kind="vector", size=size, positive=positive))


def flag(default: bool) -> Any:
    return field(default=default, metadata=dict(kind="bool"))


def text(default: str, choices: Tuple[str, ...] | None = None) -> Any:
    return field(default=default, metadata=dict(kind="str", choices=choices))


def records(cls: type, default: Tuple[Any, ...]) -> Any:
    return field(default_factory=lambda: [dataclasses.replace(d) for d in default],
                 metadata=dict(kind="list", cls=cls))


def section(cls: type) -> Any:
    return field(default_factory=cls, metadata=dict(kind="section", cls=cls))


# ---- sections -------------------------------------------------------------------------------
@dataclass
class Chaser:
    """The chaser: a 1U CubeSat (TPODS) as a box about its centre of mass."""

    half_extents: Tuple[float, ...] = vector((0.05, 0.05, 0.05), positive=True)  # 10 cm cube
    mass: float = number(1.2, gt=0.0)  # 1U CubeSat class, 1-1.33 kg
    # Principal moments of a uniform cube, m a^2 / 6 = 1.2 * 0.1^2 / 6 = 2.0e-3 kg m^2.
    inertia: Tuple[float, ...] = vector((2.0e-3, 2.0e-3, 2.0e-3), positive=True)
    # The UWB navigation point that the MPC controls: off the centre of mass, inside the body.
    sensor_offset: Tuple[float, ...] = vector((0.02, 0.015, 0.01))
    fov_half_angle_deg: float = number(20.0, gt=0.0, lt=90.0)  # camera cone about body +x


@dataclass
class Target:
    """The stationary target: a box at a pose, with docking ports at face centres."""

    half_extents: Tuple[float, ...] = vector((0.1, 0.1, 0.1), positive=True)  # 20 cm cube
    position: Tuple[float, ...] = vector((0.0, 0.0, 0.0))
    attitude: Tuple[float, ...] = vector((1.0, 0.0, 0.0, 0.0), size=4)  # w, x, y, z; body->world


@dataclass
class Agent:
    """One chaser's initial state and the target face it docks to."""

    position: Tuple[float, ...] = vector((-0.9, 0.12, 0.06))  # centre of mass, world [m]
    velocity: Tuple[float, ...] = vector((0.0, 0.0, 0.0))
    attitude: Tuple[float, ...] = vector((1.0, 0.0, 0.0, 0.0), size=4)
    angular_velocity: Tuple[float, ...] = vector((0.0, 0.0, 0.0))  # body frame [rad/s]
    port: str = text("+x", FACES)


@dataclass
class Limits:
    """The paper's limits, per world axis, on the controlled point."""

    velocity: float = number(0.02, gt=0.0)  # |v_i| <= 0.02 m/s
    velocity_softness: float = number(0.1, ge=0.0)
    force: float = number(0.010, gt=0.0)  # |F_i| <= 10 mN, so |u_i| <= force / mass
    force_softness: float = number(0.01, ge=0.0)


@dataclass
class KeepOut:
    enabled: bool = flag(True)
    threshold: float = number(1.5, gt=1.0)  # s_thr
    activation_radius: float = number(0.4, gt=0.0)  # from the target centre [m]
    softness: float = number(0.1, ge=0.0)
    passes: int = number(2, ge=1, integer=True)


@dataclass
class ControllerSpec:
    order: int = number(4, ge=3, le=10, integer=True)  # Chebyshev order n
    horizon: float = number(12.0, gt=0.0)  # s
    control_period: float = number(1.0, gt=0.0)  # s
    position_weight: float = number(1.0, ge=0.0)
    velocity_weight: float = number(0.0, ge=0.0)
    control_weight: float = number(1.0, gt=0.0)
    slack_weight: float = number(1.0e4, gt=0.0)
    # A run ends as 'solver failure' after this many failed steps in a row (it coasts meanwhile).
    max_consecutive_failures: int = number(10, ge=1, integer=True)


@dataclass
class Dynamics:
    # Fixed RK4 steps per control period; the metrics' fine grid is the same grid.
    substeps: int = number(20, ge=20, integer=True)
    thrust_max: float = number(0.012, gt=0.0)  # per body axis [N]
    torque_max: float = number(1.0e-4, gt=0.0)  # per body axis [N m]
    attitude_kp: float = number(1.6e-4, gt=0.0)  # [N m] per unit quaternion-vector error
    attitude_kd: float = number(8.0e-4, ge=0.0)  # [N m s]
    # White acceleration noise integrated into the velocities: Delta v = sigma sqrt(dt) N(0, 1).
    velocity_noise: float = number(2.0e-4, ge=0.0)  # [m/s / sqrt(s)]
    angular_velocity_noise: float = number(5.0e-5, ge=0.0)  # [rad/s / sqrt(s)]
    # Hill-Clohessy-Wiltshire mean motion [rad/s]; 0 = free space (the paper's case).
    mean_motion: float = number(0.0, ge=0.0)


@dataclass
class Guidance:
    routing: bool = flag(True)  # route the approach around the target (False: straight to A)
    standoff: float = number(0.2, gt=0.0)  # acquisition point: port-to-port distance [m]
    routing_radius: float = number(0.2, gt=0.0)  # sphere about the target centre [m]
    routing_clearance: float = number(1.8, gt=1.0)  # s of a routing point, with keep-out
    routing_lead: float = number(0.1, gt=0.0)  # carrot this far beyond the tangent point [m]
    acquire_radius: float = number(0.05, gt=0.0)  # APPROACH -> ACQUISITION within this of A
    acquire_exit_radius: float = number(0.12, gt=0.0)  # ACQUISITION -> APPROACH beyond this
    fov_enter_fraction: float = number(0.8, gt=0.0, le=1.0)  # port within 0.8 x half-angle
    align_position: float = number(0.02, gt=0.0)  # |CoM - A| to start docking [m]
    align_speed: float = number(0.003, gt=0.0)  # [m/s]
    align_rate_deg: float = number(0.6, gt=0.0)  # |omega| [deg/s]
    align_attitude_deg: float = number(3.0, gt=0.0)  # error to the docking attitude
    dwell: float = number(3.0, ge=0.0)  # alignment held this long before docking [s]
    min_mode_time: float = number(2.0, ge=0.0)  # no switch out of a mode earlier [s]
    abort_lateral: float = number(0.03, gt=0.0)  # DOCKING -> ACQUISITION beyond this [m]
    docking_speed: float = number(0.01, gt=0.0)  # velocity limit in DOCKING [m/s]
    capture_gap: float = number(0.01, gt=0.0)  # soft-capture tolerances at the port
    capture_lateral: float = number(0.01, gt=0.0)
    capture_speed: float = number(0.005, gt=0.0)
    capture_attitude_deg: float = number(5.0, gt=0.0)


@dataclass
class Scenario:
    name: str = text("paper")
    description: str = text("TPODS docking, paper Sec. IV: the straight path crosses the target")
    duration: float = number(400.0, gt=0.0)  # simulated time before 'timeout' [s]
    chaser: Chaser = section(Chaser)
    target: Target = section(Target)
    agents: List[Agent] = records(Agent, (Agent(),))
    limits: Limits = section(Limits)
    keepout: KeepOut = section(KeepOut)
    controller: ControllerSpec = section(ControllerSpec)
    dynamics: Dynamics = section(Dynamics)
    guidance: Guidance = section(Guidance)

    def __post_init__(self) -> None:
        _check_fields(self, "")
        _check_relations(self)

    # ---- construction -----------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Any) -> "Scenario":
        return _build(cls, data, "")

    @classmethod
    def from_file(cls, path: str | Path) -> "Scenario":
        """A TOML (.toml) or JSON (.json) file; fields not given keep their defaults."""
        path = Path(path)
        if not path.is_file():
            raise ScenarioError(f"{path}: no such scenario file")
        raw = path.read_bytes()
        try:
            if path.suffix.lower() == ".toml":
                data = tomllib.loads(raw.decode("utf-8"))
            elif path.suffix.lower() == ".json":
                data = json.loads(raw.decode("utf-8"))
            else:
                raise ScenarioError(f"{path}: a scenario file must end in .toml or .json")
        except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{path}: not valid {path.suffix[1:].upper()}: {exc}") from None
        try:
            return cls.from_dict(data)
        except ScenarioError as exc:
            raise ScenarioError(f"{path}: {exc}") from None

    @classmethod
    def bundled(cls, name: str) -> "Scenario":
        """One of the scenarios shipped with the package (``BUNDLED``)."""
        if name not in BUNDLED:
            raise ScenarioError(f"no bundled scenario {name!r}; bundled: {', '.join(BUNDLED)}")
        with resources.as_file(resources.files(__package__) / "scenarios" / f"{name}.toml") as p:
            return cls.from_file(p)

    @classmethod
    def load(cls, spec: str) -> "Scenario":
        """A bundled scenario's name or a file path."""
        return cls.bundled(spec) if spec in BUNDLED else cls.from_file(spec)

    def to_dict(self) -> Dict[str, Any]:
        return _to_plain(dataclasses.asdict(self))

    def replace(self, **sections: Any) -> "Scenario":
        """A checked copy with whole fields replaced (e.g. ``agents=[...]``)."""
        return dataclasses.replace(self, **sections)


# ---- building and checking --------------------------------------------------------------------
def _where(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _build(cls: type, data: Any, path: str) -> Any:
    """cls from a mapping, refusing unknown keys. Values are checked once, by the Scenario's
    __post_init__ (so a scenario built in Python is checked like one read from a file)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'}: must be a table/object, got {type(data).__name__}")
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ScenarioError(
            f"{_where(path, unknown[0])}: unknown field (known: {', '.join(sorted(known))})"
        )
    values = {}
    for name, value in data.items():
        meta, where = known[name].metadata, _where(path, name)
        if meta["kind"] == "section":
            values[name] = _build(meta["cls"], value, where)
        elif meta["kind"] == "list":
            if not isinstance(value, list) or not value:
                raise ScenarioError(f"{where}: must be a non-empty list of tables")
            values[name] = [_build(meta["cls"], item, f"{where}[{i}]") for i, item in enumerate(value)]
        else:
            values[name] = value
    return cls(**values)


def _check_fields(obj: Any, path: str) -> None:
    """Type and range of every field of a dataclass and its sections (normalises in place)."""
    for f in fields(obj):
        meta, value, where = f.metadata, getattr(obj, f.name), _where(path, f.name)
        kind = meta["kind"]
        if kind in ("float", "int"):
            setattr(obj, f.name, _number(value, where, meta))
        elif kind == "vector":
            setattr(obj, f.name, _vector(value, where, meta))
        elif kind == "bool":
            if not isinstance(value, bool):
                raise ScenarioError(f"{where}: must be true or false, got {value!r}")
        elif kind == "str":
            if not isinstance(value, str):
                raise ScenarioError(f"{where}: must be a string, got {value!r}")
            if meta["choices"] and value not in meta["choices"]:
                raise ScenarioError(f"{where}: must be one of {', '.join(meta['choices'])}, got {value!r}")
        elif kind == "list":
            if not isinstance(value, list) or not value or not all(isinstance(v, meta["cls"]) for v in value):
                raise ScenarioError(f"{where}: must be a non-empty list of {meta['cls'].__name__}")
            for i, item in enumerate(value):
                _check_fields(item, f"{where}[{i}]")
        elif kind == "section":
            if not isinstance(value, meta["cls"]):
                raise ScenarioError(f"{where}: must be a {meta['cls'].__name__} table")
            _check_fields(value, where)


def _number(value: Any, where: str, meta: Dict[str, Any]) -> float | int:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(f"{where}: must be a number, got {value!r}")
    if meta["kind"] == "int":
        if not float(value).is_integer():
            raise ScenarioError(f"{where}: must be an integer, got {value!r}")
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise ScenarioError(f"{where}: must be finite, got {value!r}")
    for key, ok, words in (("gt", lambda a, b: a > b, ">"), ("ge", lambda a, b: a >= b, ">="),
                           ("lt", lambda a, b: a < b, "<"), ("le", lambda a, b: a <= b, "<=")):
        bound = meta.get(key)
        if bound is not None and not ok(value, bound):
            raise ScenarioError(f"{where}: must be {words} {bound:g}, got {value:g}")
    return value


def _vector(value: Any, where: str, meta: Dict[str, Any]) -> Tuple[float, ...]:
    size = meta["size"]
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ScenarioError(f"{where}: must be a list of {size} numbers, got {value!r}")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
            raise ScenarioError(f"{where}[{i}]: must be a finite number, got {v!r}")
        if meta["positive"] and not v > 0:
            raise ScenarioError(f"{where}[{i}]: must be > 0, got {v!r}")
        out.append(float(v))
    if size == 4:  # a quaternion (w, x, y, z): unit norm within 1e-6, then normalised
        norm = math.sqrt(sum(v * v for v in out))
        if abs(norm - 1.0) > 1e-6:
            raise ScenarioError(f"{where}: must be a unit quaternion (w, x, y, z), got norm {norm:.9g}")
        out = [v / norm for v in out]
    return tuple(out)


def _check_relations(s: Scenario) -> None:
    """Checks that involve more than one field."""
    c, g, k, ctl = s.chaser, s.guidance, s.keepout, s.controller
    for i, (d, h) in enumerate(zip(c.sensor_offset, c.half_extents)):
        if not abs(d) < h:
            raise ScenarioError(
                f"chaser.sensor_offset[{i}]: the sensor point must lie strictly inside the body "
                f"(|d| < {h:g}), got {d:g}"
            )
    if ctl.horizon <= ctl.control_period:
        raise ScenarioError(
            f"controller.horizon: must be > control_period ({ctl.control_period:g}), got {ctl.horizon:g}"
        )
    if s.duration < 10 * ctl.control_period:
        raise ScenarioError(f"duration: must cover at least 10 control periods, got {s.duration:g}")
    if not 1 <= len(s.agents) <= 2:
        raise ScenarioError(f"agents: 1 or 2 chasers are supported, got {len(s.agents)}")
    ports = [a.port for a in s.agents]
    if len(set(ports)) != len(ports):
        raise ScenarioError(f"agents[1].port: each chaser needs its own target face, both use {ports[0]}")
    if g.routing_clearance < k.threshold:
        raise ScenarioError(
            f"guidance.routing_clearance: must be >= keepout.threshold ({k.threshold:g}), "
            f"got {g.routing_clearance:g}"
        )
    if g.acquire_exit_radius <= g.acquire_radius:
        raise ScenarioError(
            f"guidance.acquire_exit_radius: must be > acquire_radius ({g.acquire_radius:g}) "
            f"for hysteresis, got {g.acquire_exit_radius:g}"
        )
    if g.abort_lateral <= g.capture_lateral:
        raise ScenarioError(
            f"guidance.abort_lateral: must be > capture_lateral ({g.capture_lateral:g}), got {g.abort_lateral:g}"
        )
    circumradius = math.sqrt(sum(h * h for h in s.target.half_extents))
    if g.routing_radius <= circumradius:
        raise ScenarioError(
            f"guidance.routing_radius: must exceed the target's circumradius ({circumradius:.4g} m), "
            f"got {g.routing_radius:g}"
        )
    if k.activation_radius <= circumradius:
        raise ScenarioError(
            f"keepout.activation_radius: must exceed the target's circumradius ({circumradius:.4g} m), "
            f"got {k.activation_radius:g}"
        )


def _to_plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_plain(v) for v in value]
    return value
