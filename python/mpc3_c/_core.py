"""The controller, the discrete-time baseline, the QP solver and the Chebyshev operators."""

from __future__ import annotations

import math
from typing import Any, Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from . import _ffi
from ._options import (
    COptions, Options, Status, check_call, merge_options, normalized_limits, to_status,
)
from ._validate import (
    as_float_array,
    as_int,
    as_numeric_array,
    check_finite,
    state_vector,
)


# ---- results ------------------------------------------------------------------------------
class StepResult(NamedTuple):
    """One controller step. On a solver failure ``control`` is the fallback (``Options.fallback``:
    zero, or the previous plan continued; ``source`` tells which), ``alpha`` is all NaN and
    ``slack`` NaN; the controller stays usable and starts cold next time."""

    status: Status
    control: np.ndarray  # (q,) control to hold until the next step (Options.applied_control)
    iterations: int
    alpha: np.ndarray  # (q, n+1) tau-domain x'' Chebyshev coefficients
    slack: float
    keepout_rows: int = 0  # keep-out rows in the final solve
    keepout_dropped: int = 0  # nodes that wanted a keep-out row but found the capacity full
    source: str = "plan"  # where control comes from: "plan", "previous_plan" or "zero"
    plan_age: int = 0  # failed steps since the last successful plan (0 after a success)

    @property
    def ok(self) -> bool:
        return self.status is Status.OPTIMAL


class DiscreteStepResult(NamedTuple):
    """One step of the discrete baseline; ``controls`` is the plan, (q, p)."""

    status: Status
    control: np.ndarray  # (q,)
    iterations: int
    controls: np.ndarray  # (q, p)
    slack: float

    @property
    def ok(self) -> bool:
        return self.status is Status.OPTIMAL


class QpData(NamedTuple):
    """``0.5 x'Hx + f'x + constant`` subject to ``lo <= A x <= hi``; variables
    ``[alpha axis 0, ..., alpha axis q-1, slack]``."""

    H: np.ndarray
    f: np.ndarray
    A: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    constant: float


class QpResult(NamedTuple):
    """A QP solve. ``lam``: multipliers, > 0 at an upper bound, < 0 at a lower bound."""

    status: Status
    x: np.ndarray
    lam: np.ndarray
    iterations: int

    @property
    def ok(self) -> bool:
        return self.status is Status.OPTIMAL


# mpc3_step_info.control_source (MPC3_CONTROL_PLAN, _PREVIOUS_PLAN, _ZERO)
_CONTROL_SOURCES = ("plan", "previous_plan", "zero")


# ---- helpers --------------------------------------------------------------------------------
def _dbl(ffi: Any, array: np.ndarray) -> Any:
    """A double* onto a float64 C-contiguous array (checked: nothing else reaches C)."""
    if array.dtype != np.float64 or not array.flags.c_contiguous:
        raise AssertionError("internal error: a non-float64 or non-contiguous buffer")
    return ffi.from_buffer("double[]", array, require_writable=False)


def _out(ffi: Any, array: np.ndarray) -> Any:
    if array.dtype != np.float64 or not array.flags.c_contiguous or not array.flags.writeable:
        raise AssertionError("internal error: a bad output buffer")
    return ffi.from_buffer("double[]", array, require_writable=True)


_F64 = np.dtype(np.float64)
_STATE_NAMES = ("position", "velocity", "target_position", "target_velocity")


class _StepBuffers:
    """Arrays a step reads and writes, allocated once per object with their C pointers, so
    that a step makes no cffi pointer and no array but the copies it returns."""

    def __init__(self, ffi: Any, q: int, plan_shape: Tuple[int, int]) -> None:
        self.states = np.zeros((4, q))  # position, velocity, target position, target velocity
        base = ffi.from_buffer("double[]", self.states, require_writable=True)
        self.state_ptrs = tuple(base + i * q for i in range(4))
        self.control = np.zeros(q)
        self.control_ptr = ffi.from_buffer("double[]", self.control, require_writable=True)
        self.plan = np.zeros(plan_shape)
        self.plan_ptr = ffi.from_buffer("double[]", self.plan, require_writable=True)
        self.slack = ffi.new("double *")
        self.iterations = ffi.new("int *")


class _StepBlock:
    """The controller's step block (mpc3_controller_io): the state and target in, the control,
    plan, slack and iterations out, as numpy views onto memory the C controller owns, so that a
    step is one cffi call with one argument (each argument costs about as much as a warm step).
    The views are valid while the handle is: read them only after _Handle._h()."""

    def __init__(self, ffi: Any, lib: Any, handle: Any, q: int, nodes: int) -> None:
        block = lib.mpc3_controller_io(handle)
        if block == ffi.NULL:
            raise MemoryError("Controller: the library could not allocate its step block")
        size = 5 * q + q * nodes + 2
        values = np.frombuffer(ffi.buffer(block, 8 * size), dtype=np.float64)
        # position, velocity, target position, target velocity: one view per row (row[...] = x
        # skips the indexing of inputs[k] = x, 0.1 µs each)
        self.rows = tuple(values[: 4 * q].reshape(4, q))
        self.control = values[4 * q : 5 * q]
        self.alpha = values[5 * q : 5 * q + q * nodes].reshape(q, nodes)
        self.tail = values[5 * q + q * nodes :]  # slack, iterations
        self.target_velocity_zero = True  # inputs[3] holds zeros


class _KeepOutBuffers:
    """The keep-out arguments of a step (poses, chaser attitude, paths), allocated once by
    set_keepout with their C pointers, and filled per step without new arrays when they are
    float64 arrays of the right shapes (the library checks their values)."""

    def __init__(self, ffi: Any, count: int, nodes: int) -> None:
        self.count, self.nodes = count, nodes
        self.poses = np.zeros((max(count, 1), 7))
        self.paths = np.zeros((max(count, 1), nodes, 3))
        self.attitude = np.array([1.0, 0.0, 0.0, 0.0])
        self.poses_ptr = ffi.from_buffer("double[]", self.poses, require_writable=True)
        self.paths_ptr = ffi.from_buffer("double[]", self.paths, require_writable=True)
        self.attitude_ptr = ffi.from_buffer("double[]", self.attitude, require_writable=True)
        self.info = ffi.new("mpc3_step_info *")
        self.null = ffi.NULL
        self.has_attitude = self.has_paths = False

    def fill_fast(self, poses: Any, attitude: Any, paths: Any) -> bool:
        """Copy float64 arrays of the right shapes as they are; False (buffers unspecified) for
        anything else, which then goes through the full checks and load()."""
        entries = () if poses is None else poses
        if type(entries) not in (list, tuple) or len(entries) != self.count:
            return False
        for i, entry in enumerate(entries):
            if type(entry) not in (list, tuple) or len(entry) != 2:
                return False
            position, quaternion = entry
            if not (type(position) is np.ndarray and type(quaternion) is np.ndarray and
                    position.dtype == _F64 and quaternion.dtype == _F64 and
                    position.shape == (3,) and quaternion.shape == (4,)):
                return False
            self.poses[i, :3] = position
            self.poses[i, 3:] = quaternion
        if attitude is not None:
            if not (type(attitude) is np.ndarray and attitude.dtype == _F64 and attitude.shape == (4,)):
                return False
            self.attitude[:] = attitude
        self.has_attitude = attitude is not None
        self.has_paths = False
        if paths is not None:
            if type(paths) not in (list, tuple) or len(paths) != self.count:
                return False
            for i, path in enumerate(paths):
                if path is None:
                    self.paths[i] = self.poses[i, :3]
                elif (type(path) is np.ndarray and path.dtype == _F64 and
                      path.shape == (self.nodes, 3)):
                    self.paths[i] = path
                    self.has_paths = True
                else:
                    return False
        return True

    def load(self, poses: Optional[np.ndarray], attitude: Optional[np.ndarray],
             paths: Optional[np.ndarray]) -> None:
        """The checked arrays of Controller._keepout_poses and _keepout_paths."""
        if poses is not None:
            self.poses[: self.count] = poses.reshape(self.count, 7)
        self.has_attitude = attitude is not None
        if attitude is not None:
            self.attitude[:] = attitude
        self.has_paths = paths is not None
        if paths is not None:
            self.paths[: self.count] = paths

    def pointers(self) -> Tuple[Any, Any, Any]:
        return (self.attitude_ptr if self.has_attitude else self.null,
                self.poses_ptr if self.count else self.null,
                self.paths_ptr if self.has_paths else self.null)


def _sizes(getter: Any) -> List[Tuple[int, int]]:
    ffi, _ = _ffi.load()
    a = ffi.new("int[1]")
    b = ffi.new("int[1]")
    count = int(getter(a, b, 0))
    if count <= 0:
        return []
    a = ffi.new("int[]", count)
    b = ffi.new("int[]", count)
    count = min(count, int(getter(a, b, count)))
    return [(int(a[i]), int(b[i])) for i in range(count)]


def supported_sizes() -> List[Tuple[int, int]]:
    """The (n, q) pairs compiled into the library for :class:`Controller`."""
    return _sizes(_ffi.lib().mpc3_controller_sizes)


def supported_discrete_sizes() -> List[Tuple[int, int]]:
    """The (p, q) pairs compiled into the library for :class:`DiscreteMpc`."""
    return _sizes(_ffi.lib().mpc3_discrete_sizes)


def _format_sizes(sizes: List[Tuple[int, int]], names: Tuple[str, str]) -> str:
    if not sizes:
        return "none"
    return ", ".join(f"({names[0]}={a}, {names[1]}={b})" for a, b in sizes)


def max_qp_variables() -> int:
    """The largest num_variables of :class:`QpSolver`."""
    return int(_ffi.lib().mpc3_qp_max_variables())


def max_qp_rows() -> int:
    """The largest num_rows of :class:`QpSolver`."""
    return int(_ffi.lib().mpc3_qp_max_rows())


def operators(n: int) -> Dict[str, np.ndarray]:
    """The Chebyshev/ICC operators of order n, as the library builds them.

    ``nodes`` (n+1,) Chebyshev-Gauss nodes (descending); ``T``, ``beta``, ``gamma`` (n+1, n+1), row k
    the operator at node k; ``T_start`` (n+1,) T at tau = -1; ``weights`` (n+1,) Fejér's first rule.
    """
    ffi, lib = _ffi.load()
    n = as_int(n, "n")
    if not lib.mpc3_operators_supported(n):
        supported = [k for k in range(0, 65) if lib.mpc3_operators_supported(k)]
        raise ValueError(f"n={n} is not supported by mpc3_operators; supported n: {_ranges(supported)}")
    m = n + 1
    out = {
        "nodes": np.full(m, np.nan),
        "T": np.full((m, m), np.nan),
        "T_start": np.full(m, np.nan),
        "beta": np.full((m, m), np.nan),
        "gamma": np.full((m, m), np.nan),
        "weights": np.full(m, np.nan),
    }
    check_call(
        lib.mpc3_operators(
            n,
            _out(ffi, out["nodes"]),
            _out(ffi, out["T"]),
            _out(ffi, out["T_start"]),
            _out(ffi, out["beta"]),
            _out(ffi, out["gamma"]),
            _out(ffi, out["weights"]),
        ),
        "operators",
    )
    return out


def _ranges(values: List[int]) -> str:
    if not values:
        return "none"
    parts, start, prev = [], values[0], values[0]
    for v in values[1:] + [None]:  # type: ignore[list-item]
        if v is not None and v == prev + 1:
            prev = v
            continue
        parts.append(str(start) if start == prev else f"{start}..{prev}")
        if v is not None:
            start = prev = v
    return ", ".join(parts)


class _Handle:
    """Owns one C handle, freed by ffi.gc (or earlier by close() / the with statement)."""

    _handle: Any = None

    def _set_handle(self, handle: Any, destroy: Any) -> None:
        ffi, _ = _ffi.load()
        self._handle = ffi.gc(handle, destroy)

    def _h(self) -> Any:
        if self._handle is None:
            raise RuntimeError(f"this {type(self).__name__} has been closed")
        return self._handle

    def close(self) -> None:
        """Free the C object now (it is also freed when this object is garbage collected)."""
        if self._handle is not None:
            ffi, _ = _ffi.load()
            handle, self._handle = self._handle, None
            ffi.release(handle)

    @property
    def closed(self) -> bool:
        return self._handle is None

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class _Mpc(_Handle):
    """What Controller and DiscreteMpc share: options, step, reset, configure."""

    _prefix = ""
    _size_names = ("n", "q")

    def __init__(self, size: int, q: int, options: Optional[Options], kwargs: Dict[str, Any]):
        ffi, lib = _ffi.load()
        a_name, q_name = self._size_names
        size = as_int(size, a_name, minimum=1)
        q = as_int(q, q_name, minimum=1)
        supported = getattr(lib, f"mpc3_{self._prefix}_supported")
        if not supported(size, q):
            sizes = _sizes(getattr(lib, f"mpc3_{self._prefix}_sizes"))
            raise ValueError(
                f"size ({a_name}={size}, {q_name}={q}) of {type(self).__name__} is not compiled into "
                f"libmpc3_c; compiled sizes: {_format_sizes(sizes, self._size_names)}"
            )
        opts = merge_options(options, kwargs)
        c_opts = COptions(opts, q)  # validates for this q before anything reaches C
        out = ffi.new(f"mpc3_{self._prefix} **")
        status = check_call(
            getattr(lib, f"mpc3_{self._prefix}_create")(size, q, c_opts.raw, out),
            f"{type(self).__name__}({a_name}={size}, {q_name}={q})",
        )
        if status is not Status.OPTIMAL or out[0] == ffi.NULL:
            raise RuntimeError(f"{type(self).__name__}: creation failed ({status.name})")
        self._set_handle(out[0], getattr(lib, f"mpc3_{self._prefix}_destroy"))
        self._size = size
        self._q = q
        self._options = opts
        self._has_plan = False
        self._io = _StepBuffers(ffi, q, self._plan_shape())
        self._c_step = getattr(lib, f"mpc3_{self._prefix}_step")
        self._c_plan = getattr(lib, f"mpc3_{self._prefix}_plan")

    # ---- properties ---------------------------------------------------------------------------
    @property
    def q(self) -> int:
        return self._q

    @property
    def options(self) -> Options:
        """A copy of the options in force."""
        return self._options.replace()

    # ---- calls ----------------------------------------------------------------------------------
    def configure(self, options: Optional[Options] = None, **kwargs: Any) -> None:
        """Change options: ``options`` replaces them all, keywords change single fields of the
        current (or the given) options. On any error nothing changes."""
        ffi, lib = _ffi.load()
        new = merge_options(options if options is not None else self._options, kwargs)
        c_opts = COptions(new, self._q)
        check_call(
            getattr(lib, f"mpc3_{self._prefix}_configure")(self._h(), c_opts.raw),
            f"{type(self).__name__}.configure",
        )
        self._options = new

    def reset(self) -> None:
        """Forget the warm start (the next step starts cold)."""
        _, lib = _ffi.load()
        getattr(lib, f"mpc3_{self._prefix}_reset")(self._h())

    def _states(
        self, position: Any, velocity: Any, target_position: Any, target_velocity: Any
    ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        q = self._q
        p = state_vector(position, "position", q)
        v = state_vector(velocity, "velocity", q)
        tp = state_vector(target_position, "target_position", q)
        if target_velocity is None:
            tv = np.zeros(q)
        else:
            tv = state_vector(target_velocity, "target_velocity", q)
        return p, v, tp, tv

    def _load_states(self, values: Tuple[Any, Any, Any, Any]) -> None:
        """Copy the state and target into the input buffer. A float64 array of shape (q,) is
        copied as it is, and its values are left to the library's finiteness check (_step names
        the argument if C rejects it); anything else goes through the full checks first."""
        rows = self._io.states
        shape = rows.shape[1:]
        for i, value in enumerate(values):
            if value is None:  # target_velocity
                rows[i] = 0.0
            elif type(value) is np.ndarray and value.dtype == _F64 and value.shape == shape:
                rows[i] = value
            else:
                rows[i] = state_vector(value, _STATE_NAMES[i], self._q)

    def _step(self, position: Any, velocity: Any, target_position: Any, target_velocity: Any,
              call: Any = None, check_more: Any = None):
        values = (position, velocity, target_position, target_velocity)
        handle = self._h()
        self._load_states(values)
        io = self._io
        p, v, tp, tv = io.state_ptrs
        if call is None:
            code = self._c_step(handle, p, v, tp, tv, io.control_ptr, io.iterations)
        else:  # the keep-out step: call(handle, p, v, tp, tv, control) -> (code, iterations)
            code, io.iterations[0] = call(handle, p, v, tp, tv, io.control_ptr)
        if code != 0:  # not MPC3_OPTIMAL: argument errors raise, solver failures are returned
            if code == Status.INVALID_DATA:
                self._states(*values)  # raises, naming the argument, if the state is at fault
                if check_more is not None:
                    check_more()  # the same for the keep-out arguments
            status = check_call(code, f"{type(self).__name__}.step")
            return status, io.control.copy(), int(io.iterations[0]), np.full(io.plan.shape, np.nan), math.nan
        code = self._c_plan(handle, io.plan_ptr, io.slack)
        if code != 0:
            check_call(code, f"{type(self).__name__}.step (reading the plan)")
        self._has_plan = True
        return Status.OPTIMAL, io.control.copy(), int(io.iterations[0]), io.plan.copy(), float(io.slack[0])

    def __repr__(self) -> str:
        a, b = self._size_names
        state = "closed" if self.closed else "open"
        return f"{type(self).__name__}({a}={self._size}, {b}={self._q}, {state})"


class Controller(_Mpc):
    """The MPC³ controller for q double-integrator axes with Chebyshev order n.

    ``Controller(n, q, options=None, **fields)``: options as an :class:`Options` and/or as keyword
    fields (e.g. ``horizon=2.0, u_max=0.3``).
    """

    _prefix = "controller"
    _size_names = ("n", "q")

    def __init__(self, n: int, q: int, options: Optional[Options] = None, **kwargs: Any) -> None:
        super().__init__(n, q, options, kwargs)
        self._keepout_obstacles = 0  # obstacles set by set_keepout (while enabled)
        self._keepout_io: Optional[_KeepOutBuffers] = None
        ffi, lib = _ffi.load()
        self._block = _StepBlock(ffi, lib, self._h(), q, n + 1)
        self._c_step_io = lib.mpc3_controller_step_io
        self._c_step_keepout = lib.mpc3_controller_step_keepout
        self._state_shape = (q,)

    @property
    def n(self) -> int:
        return self._size

    @property
    def num_variables(self) -> int:
        return int(_ffi.lib().mpc3_controller_num_variables(self._h()))

    @property
    def num_rows(self) -> int:
        return int(_ffi.lib().mpc3_controller_num_rows(self._h()))

    def _plan_shape(self) -> Tuple[int, int]:
        return (self._q, self._size + 1)

    def configure(self, options: Optional[Options] = None, **kwargs: Any) -> None:
        super().configure(options, **kwargs)
        self._has_plan = False  # a plan of the old horizon is not evaluated with the new one

    def set_limits(self, *, u_min: Any = None, u_max: Any = None, v_min: Any = None,
                   v_max: Any = None) -> None:
        """New control and velocity limits (a scalar or q entries each; None keeps the current
        one), everything else as configured. Only the rows' bounds change: no factorisation, and
        the warm start is kept, so a limit may follow the mode or the distance every step
        (:meth:`configure` rebuilds everything and starts cold). Hard stays hard and soft stays
        soft (the softness is part of the rows). On any error nothing changes."""
        given = dict(u_min=u_min, u_max=u_max, v_min=v_min, v_max=v_max)
        new = merge_options(self._options, {k: v for k, v in given.items() if v is not None})
        limits = normalized_limits(new, self._q)
        ffi, lib = _ffi.load()
        q = self._q
        arrays = [np.ascontiguousarray(np.broadcast_to(limits[k], (q,)), dtype=np.float64)
                  for k in ("u_min", "u_max", "v_min", "v_max")]
        check_call(lib.mpc3_controller_set_limits(self._h(), *[_dbl(ffi, a) for a in arrays]),
                   "Controller.set_limits")
        self._options = new

    def step(
        self,
        position: Any,
        velocity: Any,
        target_position: Any,
        target_velocity: Any = None,
        *,
        obstacle_poses: Any = None,
        chaser_attitude: Any = None,
        obstacle_paths: Any = None,
    ) -> StepResult:
        """One control step from the current state (q entries each) towards the target
        (target_velocity defaults to zero).

        With keep-out set (:meth:`set_keepout`), ``obstacle_poses`` gives each obstacle's pose now
        as ``(position, quaternion w-first)`` and ``chaser_attitude`` the chaser's unit quaternion
        held over the horizon (default identity). ``obstacle_paths`` (moving obstacles) has one
        entry per obstacle: None (it stays at its pose) or its predicted positions at the plan's
        nodes, shape (n+1, 3), row k at :attr:`node_times` [k] after this step (e.g. another
        vehicle's plan)."""
        if obstacle_poses is not None or chaser_attitude is not None or obstacle_paths is not None:
            return self._step_keepout(position, velocity, target_position, target_velocity,
                                      obstacle_poses, chaser_attitude, obstacle_paths)
        # The path a control loop runs every period, written for speed (this body is inlined
        # here, and _h() too: each Python call costs about 0.2 µs). A float64 array of shape (q,)
        # is copied as it is, its values left to the library's finiteness check (on a refusal
        # the full checks name the argument); anything else goes through the full checks first.
        handle = self._handle
        if handle is None:
            handle = self._h()  # raises: closed
        block = self._block
        shape = self._state_shape
        x_in, v_in, xt_in, vt_in = block.rows
        if type(position) is np.ndarray and position.dtype is _F64 and position.shape == shape:
            x_in[...] = position
        else:
            x_in[...] = state_vector(position, "position", self._q)
        if type(velocity) is np.ndarray and velocity.dtype is _F64 and velocity.shape == shape:
            v_in[...] = velocity
        else:
            v_in[...] = state_vector(velocity, "velocity", self._q)
        if type(target_position) is np.ndarray and target_position.dtype is _F64 and target_position.shape == shape:
            xt_in[...] = target_position
        else:
            xt_in[...] = state_vector(target_position, "target_position", self._q)
        if target_velocity is None:
            if not block.target_velocity_zero:
                vt_in[...] = 0.0
                block.target_velocity_zero = True
        else:
            block.target_velocity_zero = False
            if type(target_velocity) is np.ndarray and target_velocity.dtype is _F64 and target_velocity.shape == shape:
                vt_in[...] = target_velocity
            else:
                vt_in[...] = state_vector(target_velocity, "target_velocity", self._q)
        code = self._c_step_io(handle)
        if code == 0:  # MPC3_OPTIMAL
            self._has_plan = True
            slack, iterations = block.tail.tolist()
            # tuple.__new__ skips the NamedTuple's argument handling (a third of its cost here)
            return tuple.__new__(StepResult, (Status.OPTIMAL, block.control.copy(), int(iterations),
                                              block.alpha.copy(), slack, 0, 0, "plan", 0))
        if code == Status.INVALID_DATA:  # raises, naming the argument, if the state is at fault
            self._states(position, velocity, target_position, target_velocity)
        status = check_call(code, "Controller.step")
        return StepResult(status, block.control.copy(), int(block.tail[1]), block.alpha.copy(),
                          math.nan, 0, 0, *self._source(status))

    def _step_keepout(self, position: Any, velocity: Any, target_position: Any,
                      target_velocity: Any, obstacle_poses: Any, chaser_attitude: Any,
                      obstacle_paths: Any) -> StepResult:
        """step with keep-out arguments (through the pointer API and mpc3_step_info)."""
        ko = self._keepout_io
        if ko is None or ko.count != self._keepout_obstacles:  # keep-out set disabled, or never
            ko = self._keepout_io = _KeepOutBuffers(_ffi.load()[0], self._keepout_obstacles, self._size + 1)

        def check() -> None:  # the full checks: they raise, naming the argument
            poses, attitude = self._keepout_poses(obstacle_poses, chaser_attitude)
            return poses, attitude, self._keepout_paths(obstacle_paths, poses)

        if not ko.fill_fast(obstacle_poses, chaser_attitude, obstacle_paths):
            ko.load(*check())
        attitude_ptr, poses_ptr, paths_ptr = ko.pointers()
        info = ko.info
        step_keepout = self._c_step_keepout

        def call(handle: Any, p: Any, v: Any, tp: Any, tv: Any, control: Any):
            code = step_keepout(handle, p, v, tp, tv, attitude_ptr, poses_ptr, paths_ptr, control, info)
            return code, info.iterations

        result = self._step(position, velocity, target_position, target_velocity, call, check)
        return StepResult(
            *result, int(info.keepout_rows), int(info.keepout_dropped),
            _CONTROL_SOURCES[int(info.control_source)], int(info.plan_age),
        )

    def _source(self, status: Status) -> Tuple[str, int]:
        """Where the last step's control came from, and the plan's age (asked only on failure)."""
        if status is Status.OPTIMAL:
            return "plan", 0
        ffi, lib = _ffi.load()
        info = ffi.new("mpc3_step_info *")
        check_call(lib.mpc3_controller_step_info(self._h(), info), "Controller.step (its info)")
        return _CONTROL_SOURCES[int(info.control_source)], int(info.plan_age)

    # ---- keep-out -------------------------------------------------------------------------
    @property
    def keepout_capacity(self) -> int:
        """Keep-out rows this controller can hold (2(n+1) for q >= 3, 0 otherwise)."""
        return int(_ffi.lib().mpc3_controller_keepout_capacity(self._h()))

    def set_keepout(
        self,
        chaser: Any,
        obstacles: Any = (),
        *,
        enabled: bool = True,
        threshold: float = 1.5,
        activation_radius: float = math.inf,
        softness: float = 0.1,
        passes: int = 2,
        from_previous_plan: bool = True,
        lp_iterations: int = 100,
    ) -> None:
        """Keep the chaser polytope's scaling factor s >= ``threshold`` against each obstacle
        (axes 0..2 are the position; q >= 3). Each step then solves, evaluates s at the plan's
        nodes, adds the linearised rows ``g . (r(tau_k) - r_o) >= threshold - softness * slack``
        where s < threshold, and re-solves (``passes`` rounds). Obstacles farther than
        ``activation_radius`` from the chaser are ignored. A goal straight behind an obstacle's
        face stops the chaser in front of it (safe, short of the goal). On any error nothing
        changes."""
        from ._keepout import Polytope, keepout_c_options

        if not isinstance(chaser, Polytope):
            raise TypeError(f"chaser must be a Polytope, got {type(chaser).__name__}")
        obstacles = list(obstacles)
        ffi, lib = _ffi.load()
        if len(obstacles) > int(lib.MPC3_MAX_OBSTACLES):
            raise ValueError(
                f"obstacles: at most {int(lib.MPC3_MAX_OBSTACLES)} are supported, got {len(obstacles)}"
            )
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, Polytope):
                raise TypeError(f"obstacles[{i}] must be a Polytope, got {type(ob).__name__}")
        if enabled and self._q < 3:
            raise ValueError(f"keep-out needs q >= 3 (axes 0..2 are the position), this has q={self._q}")
        opts = keepout_c_options(
            enabled=enabled, threshold=threshold, activation_radius=activation_radius,
            softness=softness, passes=passes, from_previous_plan=from_previous_plan,
            lp_iterations=lp_iterations,
        )
        c_chaser = chaser._c_struct()
        c_obstacles = ffi.new("mpc3_polytope[]", max(1, len(obstacles)))
        for i, ob in enumerate(obstacles):
            c_obstacles[i] = ob._c_struct()[0]
        check_call(
            lib.mpc3_controller_set_keepout(self._h(), opts, c_chaser, c_obstacles, len(obstacles)),
            "Controller.set_keepout",
        )
        self._keepout_obstacles = len(obstacles) if enabled else 0
        self._keepout_io = None  # rebuilt for this count on the next keep-out step

    def keepout_rows(self) -> List[Dict[str, Any]]:
        """The keep-out rows of the last step: obstacle index, node (0..n, or n + 1: the position
        a hold of the applied control reaches at t0 + control_period, which replaces the nodes
        within the first period with ``constraint_points='flown'`` and the sample-mean control),
        s there before the re-solve, and the gradient g (3,) of the row
        ``g . (r(tau_node) - r_o) >= s_thr``."""
        ffi, lib = _ffi.load()
        handle = self._h()
        rows = []
        obstacle, node, s, g = ffi.new("int *"), ffi.new("int *"), ffi.new("double *"), np.zeros(3)
        i = 0
        while to_status(lib.mpc3_controller_keepout_row(handle, i, obstacle, node, s, _out(ffi, g))) is Status.OPTIMAL:
            rows.append({"obstacle": int(obstacle[0]), "node": int(node[0]), "s": float(s[0]),
                         "gradient": g.copy()})
            i += 1
        return rows

    def _keepout_poses(self, obstacle_poses: Any, chaser_attitude: Any):
        from ._keepout import quaternion_pose, unit_quaternion

        count = self._keepout_obstacles
        poses_list = [] if obstacle_poses is None else list(obstacle_poses)
        if len(poses_list) != count:
            raise ValueError(
                f"obstacle_poses must have one pose per obstacle given to set_keepout ({count}), "
                f"got {len(poses_list)}"
            )
        poses = None
        if count:
            poses = np.ascontiguousarray(
                np.concatenate([quaternion_pose(p, f"obstacle_poses[{i}]") for i, p in enumerate(poses_list)])
            )
        attitude = None if chaser_attitude is None else unit_quaternion(chaser_attitude, "chaser_attitude")
        return poses, attitude

    def _keepout_paths(self, obstacle_paths: Any, poses: Optional[np.ndarray]) -> Optional[np.ndarray]:
        """(obstacles, n+1, 3) float64 for C, static obstacles repeating their position; None
        when no obstacle moves."""
        if obstacle_paths is None:
            return None
        count = self._keepout_obstacles
        entries = list(obstacle_paths)
        if len(entries) != count:
            raise ValueError(
                f"obstacle_paths must have one entry per obstacle given to set_keepout ({count}), "
                f"got {len(entries)}"
            )
        if all(e is None for e in entries):
            return None
        nodes = self._size + 1
        out = np.empty((count, nodes, 3))
        for i, entry in enumerate(entries):
            if entry is None:
                out[i] = poses[7 * i : 7 * i + 3]
            else:
                out[i] = as_float_array(
                    entry, f"obstacle_paths[{i}]", (nodes, 3),
                    shape_text=f"shape ({nodes}, 3), the position at each of the n+1 nodes",
                )
        return out

    @property
    def node_times(self) -> np.ndarray:
        """The times after a step, in [0, horizon], of the plan's n+1 Chebyshev nodes (tau_k
        descending, so the times are too): where keep-out rows act and where ``obstacle_paths``
        rows are given."""
        tau = np.cos((np.arange(self._size + 1) + 0.5) * np.pi / (self._size + 1))
        return 0.5 * float(self._options.horizon) * (tau + 1.0)

    def _require_plan(self, what: str) -> None:
        if not self._has_plan:
            raise RuntimeError(f"{what}: there is no plan yet; call step() successfully first")

    def evaluate(self, t: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, control) of the last plan at time t in [0, horizon] after the
        step: arrays (q,) for a scalar t, (len(t), q) for a 1-D array of times."""
        ffi, lib = _ffi.load()
        handle = self._h()
        self._require_plan("evaluate")
        horizon = float(self._options.horizon)
        scalar = np.ndim(t) == 0
        times = as_numeric_array(t, "t")
        if times.ndim > 1:
            raise ValueError(f"t must be a scalar or a 1-D array of times, got shape {times.shape}")
        times = np.ascontiguousarray(times, dtype=np.float64).reshape(-1)
        check_finite(times, "t")
        outside = (times < 0.0) | (times > horizon)
        if outside.any():
            bad = float(times[np.argmax(outside)])
            raise ValueError(f"t must lie in [0, horizon={horizon:g}], got {bad:g}")
        q = self._q
        pos = np.empty((times.size, q))
        vel = np.empty((times.size, q))
        ctl = np.empty((times.size, q))
        for i, ti in enumerate(times):
            check_call(
                lib.mpc3_controller_evaluate(
                    handle, float(ti), _out(ffi, pos[i]), _out(ffi, vel[i]), _out(ffi, ctl[i])
                ),
                "Controller.evaluate",
            )
        if scalar:
            return pos[0], vel[0], ctl[0]
        return pos, vel, ctl

    def plan_cost(self) -> float:
        """The cost integral of the last plan (without the slack penalty), configured units."""
        ffi, lib = _ffi.load()
        handle = self._h()
        self._require_plan("plan_cost")
        cost = ffi.new("double *")
        status = check_call(lib.mpc3_controller_plan_cost(handle, cost), "Controller.plan_cost")
        if status is not Status.OPTIMAL:
            raise RuntimeError(f"Controller.plan_cost: the library returned {status.name}")
        return float(cost[0])

    def qp(
        self,
        position: Any,
        velocity: Any,
        target_position: Any,
        target_velocity: Any = None,
    ) -> QpData:
        """The QP the next step would solve for this state and target."""
        ffi, lib = _ffi.load()
        handle = self._h()
        p, v, tp, tv = self._states(position, velocity, target_position, target_velocity)
        nv, rows = self.num_variables, self.num_rows
        H = np.full((nv, nv), np.nan)
        f = np.full(nv, np.nan)
        A = np.full((rows, nv), np.nan)
        lo = np.full(rows, np.nan)
        hi = np.full(rows, np.nan)
        constant = ffi.new("double *")
        status = check_call(
            lib.mpc3_controller_qp(
                handle, _dbl(ffi, p), _dbl(ffi, v), _dbl(ffi, tp), _dbl(ffi, tv),
                _out(ffi, H), _out(ffi, f), _out(ffi, A), _out(ffi, lo), _out(ffi, hi), constant,
            ),
            "Controller.qp",
        )
        if status is not Status.OPTIMAL:
            raise RuntimeError(f"Controller.qp: the library returned {status.name}")
        return QpData(H, f, A, lo, hi, float(constant[0]))


class DiscreteMpc(_Mpc):
    """The discrete-time baseline: condensed zero-order-hold double integrator with p samples of
    horizon/p over q axes. Same options as :class:`Controller` (quadrature, units and
    constraint_points are ignored)."""

    _prefix = "discrete"
    _size_names = ("p", "q")

    def __init__(self, p: int, q: int, options: Optional[Options] = None, **kwargs: Any) -> None:
        super().__init__(p, q, options, kwargs)

    @property
    def p(self) -> int:
        return self._size

    def _plan_shape(self) -> Tuple[int, int]:
        return (self._q, self._size)

    def step(
        self,
        position: Any,
        velocity: Any,
        target_position: Any,
        target_velocity: Any = None,
    ) -> DiscreteStepResult:
        """One control step; the result's ``controls`` is the plan, (q, p)."""
        return DiscreteStepResult(*self._step(position, velocity, target_position, target_velocity))


class QpSolver(_Handle):
    """The library's dense dual active-set QP solver:
    ``min 0.5 x'Hx + f'x  s.t.  lo <= A x <= hi`` (H symmetric positive definite; lo = hi makes an
    equality row; ±inf: no bound). Warm-started from the previous working set unless reset."""

    def __init__(self, num_variables: int, num_rows: int) -> None:
        ffi, lib = _ffi.load()
        max_v, max_r = max_qp_variables(), max_qp_rows()
        nv = as_int(num_variables, "num_variables", minimum=1)
        rows = as_int(num_rows, "num_rows", minimum=0)
        if nv > max_v:
            raise ValueError(f"num_variables must be <= {max_v} (max_qp_variables()), got {nv}")
        if rows > max_r:
            raise ValueError(f"num_rows must be <= {max_r} (max_qp_rows()), got {rows}")
        out = ffi.new("mpc3_qp **")
        status = check_call(
            lib.mpc3_qp_create(nv, rows, out), f"QpSolver(num_variables={nv}, num_rows={rows})"
        )
        if status is not Status.OPTIMAL or out[0] == ffi.NULL:
            raise RuntimeError(f"QpSolver: creation failed ({status.name})")
        self._set_handle(out[0], lib.mpc3_qp_destroy)
        self._nv = nv
        self._rows = rows
        self._is_setup = False

    @property
    def num_variables(self) -> int:
        return self._nv

    @property
    def num_rows(self) -> int:
        return self._rows

    @property
    def max_iterations(self) -> int:
        """The cap on active-set changes per solve (default 1000)."""
        _, lib = _ffi.load()
        return int(lib.mpc3_qp_max_iterations(self._h()))

    @max_iterations.setter
    def max_iterations(self, value: int) -> None:
        _, lib = _ffi.load()
        value = as_int(value, "max_iterations", minimum=1)
        check_call(lib.mpc3_qp_set_max_iterations(self._h(), value), "QpSolver.max_iterations")

    def setup(self, H: Any, A: Any) -> Status:
        """Factorise H (num_variables x num_variables, symmetric positive definite) and store the
        row matrix A (num_rows x num_variables). Forgets the warm start."""
        ffi, lib = _ffi.load()
        handle = self._h()
        nv, rows = self._nv, self._rows
        H = as_float_array(H, "H", (nv, nv))
        A = as_float_array(A, "A", (rows, nv))
        scale = max(1.0, float(np.max(np.abs(H))))
        asym = float(np.max(np.abs(H - H.T))) if nv > 1 else 0.0
        if asym > 1e-10 * scale:
            raise ValueError(f"H must be symmetric, max |H - H'| = {asym:g}")
        code = lib.mpc3_qp_setup(handle, _dbl(ffi, H), _dbl(ffi, A))
        status = to_status(code)
        if status in (Status.INVALID_DATA, Status.NUMERICAL_FAILURE):
            # Shapes, finiteness and symmetry were checked above: what is left is definiteness.
            # MPC3_INVALID_DATA changed nothing in C; after a failed factorisation, trust nothing.
            if status is Status.NUMERICAL_FAILURE:
                self._is_setup = False
            raise ValueError(
                "H must be positive definite: the library could not factorise it "
                f"(MPC3_{status.name}: {status.describe()})"
            )
        status = check_call(code, "QpSolver.setup")
        self._is_setup = status is Status.OPTIMAL
        return status

    def reset(self) -> None:
        """Forget the warm start."""
        _ffi.lib().mpc3_qp_reset(self._h())

    def solve(self, f: Any, lo: Any, hi: Any) -> QpResult:
        """Solve for the linear term f (num_variables) and row bounds lo <= A x <= hi (num_rows
        each; ±inf allowed, NaN not)."""
        ffi, lib = _ffi.load()
        handle = self._h()
        if not self._is_setup:
            raise RuntimeError("QpSolver.solve: call setup(H, A) successfully first")
        nv, rows = self._nv, self._rows
        f = as_float_array(f, "f", (nv,))
        lo = as_float_array(lo, "lo", (rows,), allow_inf=True)
        hi = as_float_array(hi, "hi", (rows,), allow_inf=True)
        if np.isposinf(lo).any():
            raise ValueError(f"lo must not be +inf (row {int(np.argmax(np.isposinf(lo)))})")
        if np.isneginf(hi).any():
            raise ValueError(f"hi must not be -inf (row {int(np.argmax(np.isneginf(hi)))})")
        bad = lo > hi
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"lo must be <= hi, got lo={lo[i]:g} > hi={hi[i]:g} in row {i}")
        x = np.full(nv, np.nan)
        lam = np.full(rows, np.nan)
        iterations = ffi.new("int *")
        code = lib.mpc3_qp_solve(
            handle, _dbl(ffi, f), _dbl(ffi, lo), _dbl(ffi, hi), _out(ffi, x),
            _out(ffi, lam) if rows > 0 else ffi.NULL, iterations,
        )
        status = check_call(code, "QpSolver.solve")
        return QpResult(status, x, lam, int(iterations[0]))

    def __repr__(self) -> str:
        state = "closed" if self.closed else "open"
        return f"QpSolver(num_variables={self._nv}, num_rows={self._rows}, {state})"
