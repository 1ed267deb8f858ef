"""Status codes and controller options, mirroring ``mpc3_status`` and ``mpc3_options`` of mpc3.h."""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field, fields
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _ffi
from ._validate import as_bool, as_int, as_scalar, choice, per_axis

PerAxis = Union[float, Sequence[float], np.ndarray]


class Status(enum.IntEnum):
    """Outcome of a library call (``mpc3_status``)."""

    OPTIMAL = 0
    INFEASIBLE = 1
    ITERATION_LIMIT = 2
    STALLED = 3
    NUMERICAL_FAILURE = 4
    INVALID_DATA = 5
    NULL_ARGUMENT = 6
    UNSUPPORTED_SIZE = 7

    @property
    def ok(self) -> bool:
        return self is Status.OPTIMAL

    @property
    def is_solver_failure(self) -> bool:
        """A failure of the solver (reported in results, never raised)."""
        return self in (
            Status.INFEASIBLE,
            Status.ITERATION_LIMIT,
            Status.STALLED,
            Status.NUMERICAL_FAILURE,
        )

    def describe(self) -> str:
        """The library's short English name of this status."""
        ffi, lib = _ffi.load()
        return ffi.string(lib.mpc3_status_name(int(self))).decode("utf-8", "replace")


def to_status(code: int) -> Status:
    try:
        return Status(int(code))
    except ValueError:
        raise RuntimeError(f"libmpc3_c returned an unknown status code {code}") from None


def check_call(code: int, what: str) -> Status:
    """Raise for argument errors reported by C; return solver outcomes as a Status."""
    status = to_status(code)
    if status in (Status.INVALID_DATA, Status.UNSUPPORTED_SIZE):
        raise ValueError(f"{what}: the library rejected the arguments ({_name(status)})")
    if status is Status.NULL_ARGUMENT:
        raise RuntimeError(f"{what}: internal error, the library reported {_name(status)}")
    return status


def _name(status: Status) -> str:
    try:
        return f"MPC3_{status.name}: {status.describe()}"
    except Exception:  # pragma: no cover - the library is loaded whenever C returned a status
        return f"MPC3_{status.name}"


QUADRATURES = ("exact", "fejer")
UNITS = ("physical", "tau")
CONSTRAINT_POINTS = ("flown", "nodes_and_start", "nodes")
APPLIED_CONTROLS = ("sample_mean", "start")
FALLBACKS = ("zero", "previous_plan")

_PER_AXIS = (
    "control_weight",
    "position_weight",
    "velocity_weight",
    "u_min",
    "u_max",
    "v_min",
    "v_max",
    "u_softness",
    "v_softness",
)


@dataclass(eq=False)
class Options:
    """Options of :class:`Controller` and :class:`DiscreteMpc` (``mpc3_options``).

    Per-axis fields take a scalar (the same for every axis) or one value per axis. Limits may be
    ``±inf`` (no limit); softness 0 makes a limit hard. ``quadrature``, ``units`` and
    ``constraint_points`` apply to the Chebyshev controller only.

    The defaults equal ``mpc3_options_default``; :meth:`paper` gives ``mpc3_options_paper``.
    """

    horizon: float = 1.0
    control_weight: PerAxis = 1.0
    position_weight: PerAxis = 1.0
    velocity_weight: PerAxis = 0.0
    u_min: PerAxis = -math.inf
    u_max: PerAxis = math.inf
    v_min: PerAxis = -math.inf
    v_max: PerAxis = math.inf
    u_softness: PerAxis = 0.0
    v_softness: PerAxis = 0.0
    slack_weight: float = 1e4
    # the exact penalty mu s beside slack_weight's rho/2 s^2 (with a row s >= 0): a soft limit
    # then holds wherever it can be met at a marginal cost below mu; 0 = rho alone
    slack_linear_weight: float = 0.0
    quadrature: str = "exact"
    units: str = "physical"
    constraint_points: str = "flown"
    warm_start: bool = True
    max_iterations: int = 1000
    control_period: float = 0.0
    applied_control: str = "sample_mean"
    fallback: str = "zero"  # the control on a solver failure: "zero" or "previous_plan"

    def __post_init__(self) -> None:
        self.validate()

    # ---- construction --------------------------------------------------------------------
    @classmethod
    def names(cls) -> List[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def paper(cls, **overrides: Any) -> "Options":
        """The paper's literal formulation, as ``mpc3_options_paper`` fills it (Fejér quadrature,
        tau-domain weights, node-only constraint points), with optional overrides."""
        ffi, lib = _ffi.load()
        raw = ffi.new("mpc3_options *")
        lib.mpc3_options_paper(raw)
        return cls.from_c(raw).replace(**overrides)

    @classmethod
    def library_default(cls) -> "Options":
        """``mpc3_options_default`` as read from the library (equal to ``Options()``)."""
        ffi, lib = _ffi.load()
        raw = ffi.new("mpc3_options *")
        lib.mpc3_options_default(raw)
        return cls.from_c(raw)

    @classmethod
    def from_c(cls, raw: Any) -> "Options":
        """Options from a filled ``mpc3_options`` struct. A NULL array means the default; a
        non-NULL array in a preset is read as one value for every axis (its first entry)."""
        ffi, lib = _ffi.load()
        values: Dict[str, Any] = {}
        for f in fields(cls):
            if f.name in _PER_AXIS:
                pointer = getattr(raw, f.name)
                values[f.name] = f.default if pointer == ffi.NULL else float(pointer[0])
        values["horizon"] = float(raw.horizon)
        values["slack_weight"] = float(raw.slack_weight)
        values["slack_linear_weight"] = float(raw.slack_linear_weight)
        values["quadrature"] = _enum_name(
            raw.quadrature,
            {lib.MPC3_QUADRATURE_EXACT: "exact", lib.MPC3_QUADRATURE_FEJER: "fejer"},
            "quadrature",
        )
        values["units"] = _enum_name(
            raw.units, {lib.MPC3_UNITS_PHYSICAL: "physical", lib.MPC3_UNITS_TAU: "tau"}, "units"
        )
        values["constraint_points"] = _enum_name(
            raw.constraint_points,
            {
                lib.MPC3_POINTS_NODES_AND_START: "nodes_and_start",
                lib.MPC3_POINTS_NODES: "nodes",
                lib.MPC3_POINTS_FLOWN: "flown",
            },
            "constraint_points",
        )
        values["warm_start"] = bool(raw.warm_start)
        values["max_iterations"] = int(raw.max_iterations)
        values["control_period"] = float(raw.control_period)
        values["applied_control"] = _enum_name(
            raw.applied_control,
            {lib.MPC3_APPLIED_SAMPLE_MEAN: "sample_mean", lib.MPC3_APPLIED_START: "start"},
            "applied_control",
        )
        values["fallback"] = _enum_name(
            raw.fallback,
            {lib.MPC3_FALLBACK_ZERO: "zero", lib.MPC3_FALLBACK_PREVIOUS_PLAN: "previous_plan"},
            "fallback",
        )
        return cls(**values)

    def replace(self, **changes: Any) -> "Options":
        """A copy with some fields changed (unknown names raise TypeError)."""
        check_option_names(changes)
        return dataclasses.replace(self, **changes)

    # ---- checks --------------------------------------------------------------------------
    def validate(self, q: Optional[int] = None) -> None:
        """Raise TypeError/ValueError naming the first bad field. With q, per-axis fields must be
        scalars or have q entries."""
        normalized(self, q)

    def as_dict(self) -> Dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def __eq__(self, other: object) -> bool:
        """Field by field; per-axis values compare by value (a scalar equals a constant array)."""
        if not isinstance(other, Options):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name in _PER_AXIS:
                try:
                    if not np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float)):
                        return False
                except (TypeError, ValueError):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]  # mutable


def _enum_name(value: int, table: Dict[int, str], name: str) -> str:
    try:
        return table[int(value)]
    except KeyError:
        raise RuntimeError(f"the library filled {name} = {value}, an unknown value") from None


def check_option_names(kwargs: Dict[str, Any]) -> None:
    valid = Options.names()
    unknown = [k for k in kwargs if k not in valid]
    if unknown:
        raise TypeError(
            f"unknown option{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
            f"valid options are: {', '.join(valid)}"
        )


def merge_options(base: Optional[Options], kwargs: Dict[str, Any]) -> Options:
    """``base`` (or the defaults) with keyword overrides."""
    if base is not None and not isinstance(base, Options):
        raise TypeError(f"options must be an mpc3_c.Options, got {type(base).__name__}")
    check_option_names(kwargs)
    if base is None:
        return Options(**kwargs)
    return dataclasses.replace(base, **kwargs)


@dataclass
class _Normalized:
    scalars: Dict[str, Any]
    arrays: Dict[str, np.ndarray] = field(default_factory=dict)


def normalized(options: Options, q: Optional[int]) -> _Normalized:
    """Checked, converted values of every field (per-axis ones as float64 arrays of length q)."""
    o = options
    scalars: Dict[str, Any] = {
        "horizon": as_scalar(o.horizon, "horizon", minimum=0.0, strict_minimum=True),
        "slack_weight": as_scalar(o.slack_weight, "slack_weight", minimum=0.0, strict_minimum=True),
        "slack_linear_weight": as_scalar(o.slack_linear_weight, "slack_linear_weight", minimum=0.0),
        "quadrature": choice(o.quadrature, "quadrature", QUADRATURES),
        "units": choice(o.units, "units", UNITS),
        "constraint_points": choice(o.constraint_points, "constraint_points", CONSTRAINT_POINTS),
        "warm_start": as_bool(o.warm_start, "warm_start"),
        "max_iterations": as_int(o.max_iterations, "max_iterations", minimum=1),
        "control_period": as_scalar(o.control_period, "control_period", minimum=0.0),
        "applied_control": choice(o.applied_control, "applied_control", APPLIED_CONTROLS),
        "fallback": choice(o.fallback, "fallback", FALLBACKS),
    }
    if scalars["control_period"] > scalars["horizon"]:
        raise ValueError(
            f"control_period must be <= horizon ({scalars['horizon']:g}), "
            f"got {scalars['control_period']:g}"
        )
    if scalars["fallback"] == "previous_plan" and not scalars["control_period"] > 0:
        raise ValueError(
            "fallback='previous_plan' needs control_period > 0 (the plan is shifted by it each "
            "failed step)"
        )
    arrays: Dict[str, np.ndarray] = {}
    for name in ("control_weight", "position_weight", "velocity_weight", "u_softness", "v_softness"):
        arrays[name] = per_axis(getattr(o, name), name, q, minimum=0.0)
    arrays.update(normalized_limits(o, q))
    return _Normalized(scalars, arrays)


def normalized_limits(options: Options, q: Optional[int]) -> Dict[str, np.ndarray]:
    """Checked u_min, u_max, v_min, v_max as float64 arrays (1 or q entries each)."""
    arrays: Dict[str, np.ndarray] = {}
    for name in ("u_min", "u_max", "v_min", "v_max"):
        arrays[name] = per_axis(getattr(options, name), name, q, allow_inf=True)
    for lo_name, hi_name in (("u_min", "u_max"), ("v_min", "v_max")):
        lo, hi = arrays[lo_name], arrays[hi_name]
        if np.isposinf(lo).any():
            raise ValueError(f"{lo_name} must not be +inf")
        if np.isneginf(hi).any():
            raise ValueError(f"{hi_name} must not be -inf")
        if lo.size != hi.size and lo.size > 1 and hi.size > 1:
            raise ValueError(
                f"{lo_name} and {hi_name} have different lengths ({lo.size} and {hi.size})"
            )
        bad = lo > hi  # broadcasts a 1-entry side
        if bad.any():
            i = int(np.argwhere(bad)[0][0])
            raise ValueError(
                f"{lo_name} must be <= {hi_name}, got {lo_name}={_entry(lo, i):g} > "
                f"{hi_name}={_entry(hi, i):g}" + (f" on axis {i}" if bad.size > 1 else "")
            )
    return arrays


def _entry(array: np.ndarray, i: int) -> float:
    return float(array[i if array.size > 1 else 0])


class COptions:
    """A filled ``mpc3_options`` struct plus the float64 arrays its pointers refer to (kept alive
    for as long as this object lives)."""

    def __init__(self, options: Options, q: int) -> None:
        ffi, lib = _ffi.load()
        values = normalized(options, q)
        self.options = options
        self._keep: List[Any] = []
        raw = ffi.new("mpc3_options *")
        lib.mpc3_options_default(raw)
        s = values.scalars
        raw.horizon = s["horizon"]
        raw.slack_weight = s["slack_weight"]
        raw.slack_linear_weight = s["slack_linear_weight"]
        raw.quadrature = {
            "exact": lib.MPC3_QUADRATURE_EXACT,
            "fejer": lib.MPC3_QUADRATURE_FEJER,
        }[s["quadrature"]]
        raw.units = {"physical": lib.MPC3_UNITS_PHYSICAL, "tau": lib.MPC3_UNITS_TAU}[s["units"]]
        raw.constraint_points = {
            "nodes_and_start": lib.MPC3_POINTS_NODES_AND_START,
            "nodes": lib.MPC3_POINTS_NODES,
            "flown": lib.MPC3_POINTS_FLOWN,
        }[s["constraint_points"]]
        raw.warm_start = 1 if s["warm_start"] else 0
        raw.max_iterations = s["max_iterations"]
        raw.control_period = s["control_period"]
        raw.applied_control = {
            "sample_mean": lib.MPC3_APPLIED_SAMPLE_MEAN,
            "start": lib.MPC3_APPLIED_START,
        }[s["applied_control"]]
        raw.fallback = {
            "zero": lib.MPC3_FALLBACK_ZERO,
            "previous_plan": lib.MPC3_FALLBACK_PREVIOUS_PLAN,
        }[s["fallback"]]
        for name, array in values.arrays.items():
            assert array.dtype == np.float64 and array.flags.c_contiguous and array.shape == (q,)
            pointer = ffi.from_buffer("double[]", array)
            self._keep.append((array, pointer))
            setattr(raw, name, pointer)
        self.raw = raw
