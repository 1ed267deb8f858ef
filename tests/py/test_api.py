"""Behaviour of the Python layer (mpc3_c): argument checks, conversions, error reporting, object
life cycle. Numerical correctness of the controller is tested elsewhere."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys

import mpc3_c
import numpy as np
import pytest
from mpc3_c import Controller, DiscreteMpc, Options, QpSolver, Status, _ffi
from mpc3_c._options import check_call


# ---- fixtures ---------------------------------------------------------------------------------
def _pick_size():
    sizes = mpc3_c.supported_sizes()
    assert sizes, "the library has no compiled controller sizes"
    for preferred in [(3, 3), (4, 3), (3, 2), (5, 3)]:
        if preferred in sizes:
            return preferred
    multi = [s for s in sizes if s[1] >= 2]
    return min(multi or sizes, key=lambda s: (s[0] * s[1], s))


N, Q = _pick_size()

# A feasible problem: some limits, initial state away from the target.
OPTS = dict(horizon=2.0, u_min=-0.3, u_max=0.3, u_softness=0.01, v_min=-0.5, v_max=0.5, v_softness=0.1)


def _state(q=Q, scale=1.0):
    position = scale * np.linspace(1.0, -0.5, q)
    velocity = scale * np.linspace(0.0, 0.125, q)
    target = np.zeros(q)
    return position, velocity, target


@pytest.fixture
def ctl():
    with Controller(N, Q, **OPTS) as controller:
        yield controller


def _same_step(a, b):
    assert a.status == b.status
    assert a.iterations == b.iterations
    np.testing.assert_array_equal(a.control, b.control)
    np.testing.assert_array_equal(a.alpha, b.alpha)
    assert a.slack == b.slack or (math.isnan(a.slack) and math.isnan(b.slack))


def _raises(exc, *names):
    """pytest.raises whose message must mention every name (as a whole word)."""

    class _Ctx:
        def __enter__(self):
            self.ctx = pytest.raises(exc)
            self.info = self.ctx.__enter__()
            return self.info

        def __exit__(self, *args):
            handled = self.ctx.__exit__(*args)
            if handled:
                message = str(self.info.value)
                for name in names:
                    word = rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])"
                    assert re.search(word, message), f"{name!r} not named in {message!r}"
            return handled

    return _Ctx()


# ---- the library and its loading --------------------------------------------------------------
def test_status_mirrors_c_enum():
    _, lib = _ffi.load()
    for status in Status:
        assert getattr(lib, f"MPC3_{status.name}") == status.value
        assert status.describe()
    assert Status.OPTIMAL.ok and not Status.INFEASIBLE.ok
    assert Status.STALLED.is_solver_failure and not Status.INVALID_DATA.is_solver_failure


def test_cdef_is_the_marker_text_of_the_installed_header():
    import cffi

    text = mpc3_c.header_path().read_text()
    body = _ffi.cdef_text(text)
    assert "MPC3_API" not in body and "mpc3_controller_step" in body
    cffi.FFI().cdef(body)  # plain C, parses as it is


def test_library_override_by_environment(tmp_path):
    code = "import mpc3_c; print(mpc3_c.library_path()); print(len(mpc3_c.supported_sizes()))"
    env = dict(os.environ, MPC3_LIBRARY=str(mpc3_c.library_path()))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=tmp_path)
    assert out.stdout.split()[0] == str(mpc3_c.library_path())

    env["MPC3_LIBRARY"] = str(tmp_path / "no-such-libmpc3_c.so")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         cwd=tmp_path)
    assert out.returncode != 0
    assert "MPC3_LIBRARY" in out.stderr and "LibraryNotFoundError" in out.stderr


def test_a_header_whose_structs_differ_from_the_library_is_refused(tmp_path):
    # The library as built, and a header in which mpc3_step_info has grown by one int (what a
    # stale libmpc3_c.so against a newer mpc3.h looks like): loading must fail, naming the struct.
    text = mpc3_c.header_path().read_text()
    assert sizeof_of("mpc3_step_info") == _ffi.ffi().sizeof("mpc3_step_info")
    grown = text.replace("int plan_age;", "int plan_age;\n  int added_later;", 1)
    assert grown != text
    header = tmp_path / "mpc3.h"
    header.write_text(grown)
    code = "import mpc3_c; mpc3_c.supported_sizes()"
    env = dict(os.environ, MPC3_LIBRARY=str(mpc3_c.library_path()), MPC3_HEADER=str(header))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         cwd=tmp_path)
    assert out.returncode != 0
    assert "LibraryNotFoundError" in out.stderr and "sizeof(mpc3_step_info)" in out.stderr
    header.write_text(text)  # the same header as a file of its own loads
    subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                   cwd=tmp_path, check=True)


def sizeof_of(name):
    ffi, lib = _ffi.load()
    sizes = ffi.new("int[]", int(lib.MPC3_NUM_STRUCTS))
    assert lib.mpc3_struct_sizes(sizes, len(sizes)) == len(sizes) == len(_ffi._STRUCTS)
    return int(sizes[_ffi._STRUCTS.index(name)])


def test_check_call_maps_c_argument_errors_to_value_error():
    with _raises(ValueError, "MPC3_INVALID_DATA", "somewhere"):
        check_call(int(Status.INVALID_DATA), "somewhere")
    with _raises(ValueError, "MPC3_UNSUPPORTED_SIZE"):
        check_call(int(Status.UNSUPPORTED_SIZE), "x")
    for status in (Status.OPTIMAL, Status.INFEASIBLE, Status.ITERATION_LIMIT, Status.STALLED,
                   Status.NUMERICAL_FAILURE):
        assert check_call(int(status), "x") is status


# ---- options ----------------------------------------------------------------------------------
def test_python_defaults_equal_library_defaults():
    assert Options().as_dict() == Options.library_default().as_dict()


def test_paper_preset():
    paper = Options.paper()
    assert paper.quadrature == "fejer"
    assert paper.units == "tau"
    assert paper.constraint_points == "nodes"
    assert paper.applied_control == "start"
    assert Options.paper(horizon=3.0).horizon == 3.0
    with Controller(N, Q, paper) as c:
        assert c.options.quadrature == "fejer"
        assert c.step(*_state()).status in list(Status)


BAD_OPTIONS = [
    (dict(horizon=0.0), ValueError, "horizon"),
    (dict(horizon=-1.0), ValueError, "horizon"),
    (dict(horizon=math.nan), ValueError, "horizon"),
    (dict(horizon=math.inf), ValueError, "horizon"),
    (dict(horizon="1"), TypeError, "horizon"),
    (dict(control_weight=-1.0), ValueError, "control_weight"),
    (dict(position_weight=[1.0, -2.0]), ValueError, "position_weight"),
    (dict(velocity_weight=math.nan), ValueError, "velocity_weight"),
    (dict(control_weight=math.inf), ValueError, "control_weight"),
    (dict(u_softness=-0.1), ValueError, "u_softness"),
    (dict(v_softness=-1e-9), ValueError, "v_softness"),
    (dict(u_min=1.0, u_max=0.5), ValueError, "u_min"),
    (dict(v_min=0.2, v_max=-0.2), ValueError, "v_min"),
    (dict(u_min=math.nan), ValueError, "u_min"),
    (dict(v_max=math.nan), ValueError, "v_max"),
    (dict(u_min=math.inf), ValueError, "u_min"),
    (dict(slack_weight=0.0), ValueError, "slack_weight"),
    (dict(slack_weight=-5.0), ValueError, "slack_weight"),
    (dict(slack_linear_weight=-1.0), ValueError, "slack_linear_weight"),
    (dict(slack_linear_weight=math.nan), ValueError, "slack_linear_weight"),
    (dict(slack_linear_weight=math.inf), ValueError, "slack_linear_weight"),
    (dict(max_iterations=0), ValueError, "max_iterations"),
    (dict(max_iterations=-3), ValueError, "max_iterations"),
    (dict(max_iterations=2.5), TypeError, "max_iterations"),
    (dict(quadrature="gauss"), ValueError, "quadrature"),
    (dict(quadrature=1), TypeError, "quadrature"),
    (dict(units="si"), ValueError, "units"),
    (dict(constraint_points="everywhere"), ValueError, "constraint_points"),
    (dict(warm_start="yes"), TypeError, "warm_start"),
    (dict(u_max="big"), TypeError, "u_max"),
    (dict(u_max=[1 + 2j]), TypeError, "u_max"),
    (dict(control_weight=[[1.0]]), ValueError, "control_weight"),
    (dict(control_period=-0.5), ValueError, "control_period"),
    (dict(control_period=math.nan), ValueError, "control_period"),
    (dict(control_period=5.0), ValueError, "control_period"),  # longer than the horizon
    (dict(control_period="1"), TypeError, "control_period"),
    (dict(applied_control="mean"), ValueError, "applied_control"),
    (dict(applied_control=1), TypeError, "applied_control"),
]


@pytest.mark.parametrize("kwargs, exc, name", BAD_OPTIONS, ids=[str(b[0]) for b in BAD_OPTIONS])
def test_bad_options_raise_naming_the_field(kwargs, exc, name):
    with _raises(exc, name):
        Options(**kwargs)
    with _raises(exc, name):
        Controller(N, Q, **kwargs)


@pytest.mark.parametrize("kwargs, exc, name", BAD_OPTIONS, ids=[str(b[0]) for b in BAD_OPTIONS])
def test_bad_configure_changes_nothing(ctl, kwargs, exc, name):
    before = ctl.options
    with _raises(exc, name):
        ctl.configure(**kwargs)
    assert ctl.options == before
    fresh = Controller(N, Q, **OPTS)
    _same_step(ctl.step(*_state()), fresh.step(*_state()))


def test_unknown_option_name():
    with _raises(TypeError, "bogus", "horizon"):
        Controller(N, Q, bogus=1.0)
    with _raises(TypeError, "bogus"):
        Options().replace(bogus=1.0)
    with Controller(N, Q) as c, _raises(TypeError, "bogus"):
        c.configure(bogus=1.0)
    with _raises(TypeError, "options"):
        Controller(N, Q, {"horizon": 1.0})


def test_per_axis_options_need_q_entries():
    Controller(N, Q, u_max=[0.5] * Q, control_weight=np.ones(Q))  # fine
    with _raises(ValueError, "u_max", f"q={Q}"):
        Controller(N, Q, u_max=[0.5] * (Q + 1))
    if Q > 1:
        with _raises(ValueError, "position_weight"):
            Controller(N, Q, position_weight=[1.0] * (Q - 1))
        with _raises(ValueError, "u_min", "axis"):
            Controller(N, Q, u_min=[0.0] * (Q - 1) + [2.0], u_max=1.0)


def test_limits_may_be_infinite_and_per_axis():
    with Controller(N, Q, horizon=1.5, u_min=-np.inf, u_max=np.full(Q, np.inf),
                    v_min=[-1.0] * Q, v_max=np.inf) as c:
        assert c.step(*_state()).status is Status.OPTIMAL


def test_options_objects_and_keywords_combine():
    base = Options(horizon=3.0, u_max=0.4, u_min=-0.4)
    with Controller(N, Q, base, horizon=2.5) as c:
        assert c.options.horizon == 2.5 and c.options.u_max == 0.4
        c.configure(velocity_weight=0.5)  # keywords change the current options
        assert c.options.horizon == 2.5 and c.options.velocity_weight == 0.5
        c.configure(Options(horizon=1.0))  # an Options replaces them
        assert c.options.horizon == 1.0 and c.options.velocity_weight == 0.0
        copy = c.options
        copy.horizon = 9.0
        assert c.options.horizon == 1.0
    assert base.horizon == 3.0


# ---- sizes ------------------------------------------------------------------------------------
def test_supported_sizes_are_int_pairs():
    sizes = mpc3_c.supported_sizes()
    assert all(isinstance(n, int) and isinstance(q, int) for n, q in sizes)
    assert (N, Q) in sizes
    for n, q in sizes[:3]:
        with Controller(n, q) as c:
            assert (c.n, c.q) == (n, q)
            assert c.num_variables == q * (n + 1) + 1
            assert c.num_rows > 0


def test_unsupported_size_lists_the_compiled_ones():
    n, q = 97, 1
    assert (n, q) not in mpc3_c.supported_sizes()
    with _raises(ValueError, "n=97", "not compiled", f"(n={N}, q={Q})"):
        Controller(n, q)
    discrete = mpc3_c.supported_discrete_sizes()
    with _raises(ValueError, "p=9999", "not compiled"):
        DiscreteMpc(9999, 1)
    assert all(isinstance(p, int) and isinstance(q, int) for p, q in discrete)


@pytest.mark.parametrize("n, q, exc, name", [
    (3.0, 1, TypeError, "n"), ("3", 1, TypeError, "n"), (True, 1, TypeError, "n"),
    (3, 1.0, TypeError, "q"), (0, 1, ValueError, "n"), (3, 0, ValueError, "q"),
    (-2, 1, ValueError, "n"),
])
def test_bad_size_arguments(n, q, exc, name):
    with _raises(exc, name):
        Controller(n, q)


def test_numpy_integer_sizes_work():
    with Controller(np.int64(N), np.int32(Q)) as c:
        assert (c.n, c.q) == (N, Q) and type(c.n) is int


# ---- steps ------------------------------------------------------------------------------------
def test_step_result_layout(ctl):
    r = ctl.step(*_state())
    assert isinstance(r, mpc3_c.StepResult)
    assert r.status is Status.OPTIMAL and r.ok
    assert r.control.shape == (Q,) and r.control.dtype == np.float64
    assert r.alpha.shape == (Q, N + 1) and np.isfinite(r.alpha).all()
    assert isinstance(r.iterations, int) and r.iterations >= 0
    assert isinstance(r.slack, float) and math.isfinite(r.slack)
    status, control, iterations, alpha, slack, keepout_rows, keepout_dropped, source, age = r
    assert status is r.status  # a named tuple
    assert keepout_rows == 0 and keepout_dropped == 0  # no keep-out set
    assert source == "plan" and age == 0


STEP_ARGS = ["position", "velocity", "target_position", "target_velocity"]


def _args_with(name, value):
    p, v, t = _state()
    args = dict(position=p, velocity=v, target_position=t, target_velocity=np.zeros(Q))
    args[name] = value
    return args


@pytest.mark.parametrize("name", STEP_ARGS)
@pytest.mark.parametrize("bad, exc", [
    (lambda: np.zeros(Q + 1), ValueError),
    (lambda: np.zeros((Q, 1)), ValueError),
    (lambda: np.zeros(0), ValueError),
    (lambda: np.full(Q, np.nan), ValueError),
    (lambda: np.r_[np.zeros(Q - 1), np.inf], ValueError),
    (lambda: np.r_[np.zeros(Q - 1), -np.inf], ValueError),
    (lambda: ["a"] * Q, TypeError),
    (lambda: np.zeros(Q, dtype=complex), TypeError),
    (lambda: [None] * Q, TypeError),
    (lambda: np.zeros(Q, dtype=bool), TypeError),
], ids=["long", "2d", "empty", "nan", "inf", "-inf", "str", "complex", "none", "bool"])
def test_bad_step_input_raises_naming_the_argument(ctl, name, bad, exc):
    with _raises(exc, name):
        ctl.step(**_args_with(name, bad()))
    with _raises(exc, name):
        ctl.qp(**_args_with(name, bad()))


def test_failed_step_leaves_the_controller_as_it_was(ctl):
    p, v, t = _state()
    fresh = Controller(N, Q, **OPTS)
    _same_step(ctl.step(p, v, t), fresh.step(p, v, t))
    p2, v2 = p * 0.9, v + 0.01
    bad_p = p2.copy()
    bad_p[0] = np.nan
    for bad in (dict(position=bad_p, velocity=v2, target_position=t),
                dict(position=p2, velocity=v2[:-1], target_position=t),
                dict(position=p2, velocity=v2, target_position=t, target_velocity=[np.inf] * Q)):
        with pytest.raises(ValueError):
            ctl.step(**bad)
    with pytest.raises(ValueError):
        ctl.configure(horizon=-1.0)
    with pytest.raises(TypeError):
        ctl.configure(nonsense=3)
    _same_step(ctl.step(p2, v2, t), fresh.step(p2, v2, t))
    _same_step(ctl.step(p2 * 0.5, v2, t), fresh.step(p2 * 0.5, v2, t))


def test_float32_and_float64_give_the_same_answer(ctl):
    p, v, t = (a.astype(np.float32) for a in _state())
    other = Controller(N, Q, **OPTS)
    r32 = ctl.step(p, v, t, np.zeros(Q, dtype=np.float32))
    r64 = other.step(p.astype(np.float64), v.astype(np.float64), t.astype(np.float64))
    _same_step(r32, r64)


def test_lists_ints_and_strided_views_work(ctl):
    p, v, t = _state()
    other = Controller(N, Q, **OPTS)
    _same_step(ctl.step(list(p), tuple(v), [0] * Q), other.step(p, v, t))
    wide = np.zeros((Q, 3))
    wide[:, 1] = p  # a non-contiguous column
    _same_step(ctl.step(wide[:, 1], v, t), other.step(p, v, t))
    ints = Controller(N, Q, **OPTS)
    _same_step(ints.step([1] * Q, [0] * Q, [0] * Q),
               Controller(N, Q, **OPTS).step(np.ones(Q), np.zeros(Q), np.zeros(Q)))


def test_step_block_matches_the_pointer_api_bitwise():
    """Controller.step goes through the step block (mpc3_controller_step_io). The same loop
    through mpc3_controller_step and mpc3_controller_plan on a twin gives bitwise the same
    results: states from 1e-3 to 1e3, a target velocity given and then left out (the block must
    zero it again), lists, and a step that fails against impossible hard limits."""
    ffi, lib = _ffi.load()
    opts = dict(OPTS, velocity_weight=1.0)  # so that the target velocity matters
    block, twin = Controller(N, Q, **opts), Controller(N, Q, **opts)
    h = twin._h()
    u, it = ffi.new("double[]", Q), ffi.new("int *")
    alpha, slack = ffi.new("double[]", Q * (N + 1)), ffi.new("double *")
    impossible = dict(u_min=-1e-3, u_max=1e-3, v_min=-1e-2, v_max=1e-2, u_softness=0.0, v_softness=0.0)
    rng = np.random.default_rng(5)
    failed = []
    for k in range(40):
        if k in (20, 22):
            for c in (block, twin):
                c.configure(**(impossible if k == 20 else opts))
        p, t = rng.normal(size=Q) * 10 ** rng.uniform(-3, 3), rng.normal(size=Q)
        v = np.full(Q, 1.0) if k == 20 else rng.normal(size=Q) * 0.1
        tv = rng.normal(size=Q) * 0.01 if k % 3 == 0 else None
        r = block.step(list(p) if k % 5 == 0 else p, v, t, tv)
        args = [ffi.from_buffer("double[]", a) for a in (p, v, t)]
        code = lib.mpc3_controller_step(h, *args, ffi.NULL if tv is None else ffi.from_buffer("double[]", tv), u, it)
        assert r.status == Status(code) and r.iterations == it[0]
        np.testing.assert_array_equal(r.control, np.frombuffer(ffi.buffer(u), dtype=np.float64))
        if code == lib.MPC3_OPTIMAL:
            assert lib.mpc3_controller_plan(h, alpha, slack) == lib.MPC3_OPTIMAL
            np.testing.assert_array_equal(r.alpha.ravel(), np.frombuffer(ffi.buffer(alpha), dtype=np.float64))
            assert r.slack == slack[0] and r.source == "plan"
        else:
            failed.append(k)
            assert np.isnan(r.alpha).all() and math.isnan(r.slack) and r.source == "zero"
    assert 20 in failed and set(failed) <= {20, 21}


def test_exact_slack_penalty_is_one_more_row_and_keeps_the_limits():
    """slack_linear_weight mu adds mu s to the cost and the row s >= 0 (last, A = [0 ... 0, -1]
    in the soft-row convention, lo = 0); with it the soft limits that the quadratic penalty
    lets the controller exceed (here the control limit, at a tracking weight of 100) hold."""
    opts = dict(OPTS, position_weight=100.0)
    plain, exact = Controller(N, Q, **opts), Controller(N, Q, **opts, slack_linear_weight=1e4)
    assert exact.options.slack_linear_weight == 1e4
    assert exact.num_rows == plain.num_rows + 1
    qp, base = exact.qp(*_state()), plain.qp(*_state())
    assert qp.f[-1] == 1e4 and base.f[-1] == 0.0
    np.testing.assert_array_equal(qp.A[-1], np.r_[np.zeros(qp.A.shape[1] - 1), -1.0])
    assert qp.lo[-1] == 0.0 and qp.hi[-1] == math.inf
    np.testing.assert_array_equal(qp.A[:-1], base.A)
    a, b = plain.step(*_state()), exact.step(*_state())
    assert a.ok and b.ok
    assert a.slack > 1e-5 and np.abs(a.control).max() > 0.3 * (1 + 1e-6)  # over the soft limit
    assert b.slack == 0.0 and np.abs(b.control).max() <= 0.3 * (1 + 1e-12)
    exact.configure(slack_linear_weight=0.0)
    assert exact.num_rows == plain.num_rows
    _same_step(exact.step(*_state()), Controller(N, Q, **opts).step(*_state()))


def test_target_velocity_defaults_to_zero():
    a, b, c = (Controller(N, Q, **OPTS, velocity_weight=1.0) for _ in range(3))
    _same_step(a.step(*_state()), b.step(*_state(), target_velocity=np.zeros(Q)))
    moving = c.step(*_state(), target_velocity=np.full(Q, 0.1))
    assert not np.array_equal(moving.control, a.step(*_state()).control)  # it matters


def test_scalar_state_for_a_single_axis():
    sizes = [s for s in mpc3_c.supported_sizes() if s[1] == 1]
    if not sizes:
        pytest.skip("no q = 1 size compiled")
    n, _ = sizes[0]
    a, b = Controller(n, 1, horizon=2.0), Controller(n, 1, horizon=2.0)
    _same_step(a.step(1.0, np.float32(0.0), 0), b.step([1.0], [0.0], [0.0]))


def test_solver_failure_is_a_status_not_an_exception(ctl):
    # Hard limits that cannot hold: a large initial velocity, a tiny control, a small speed limit.
    p, v, t = _state()
    v = np.full(Q, 1.0)
    ctl.configure(u_min=-1e-3, u_max=1e-3, v_min=-1e-2, v_max=1e-2, u_softness=0.0, v_softness=0.0)
    r = ctl.step(p, v, t)
    assert r.status is not Status.OPTIMAL and r.status.is_solver_failure
    assert not r.ok
    assert r.control.shape == (Q,) and np.isnan(r.alpha).all() and math.isnan(r.slack)
    np.testing.assert_array_equal(r.control, np.zeros(Q))  # mpc3.h: zero on a solver failure
    # still usable
    ctl.configure(**OPTS)
    assert ctl.step(*_state()).status is Status.OPTIMAL


def test_reset_and_warm_start_give_consistent_results(ctl):
    cold = Controller(N, Q, Options(**OPTS, warm_start=False))
    for k in range(3):
        p, v, t = _state(scale=1.0 - 0.2 * k)
        rw, rc = ctl.step(p, v, t), cold.step(p, v, t)
        assert rw.status is rc.status is Status.OPTIMAL
        np.testing.assert_allclose(rw.control, rc.control, rtol=1e-7, atol=1e-9)
    ctl.reset()
    assert ctl.step(*_state()).status is Status.OPTIMAL


# ---- plan queries -----------------------------------------------------------------------------
def test_evaluate_before_a_plan_raises():
    with Controller(N, Q, **OPTS) as c:
        with pytest.raises(RuntimeError, match="step"):
            c.evaluate(0.0)
        with pytest.raises(RuntimeError, match="step"):
            c.plan_cost()


def test_evaluate_shapes_and_checks(ctl):
    ctl.step(*_state())
    p, v, u = ctl.evaluate(0.0)
    assert p.shape == v.shape == u.shape == (Q,)
    pos, vel, ctl_u = ctl.evaluate(np.linspace(0.0, 2.0, 7))
    assert pos.shape == vel.shape == ctl_u.shape == (7, Q)
    np.testing.assert_array_equal(pos[0], p)
    np.testing.assert_array_equal(ctl.evaluate([0.5])[0], ctl.evaluate(0.5)[0][None, :])
    for bad, exc in [(-0.1, ValueError), (2.5, ValueError), (np.nan, ValueError),
                     ("0", TypeError), (np.zeros((2, 2)), ValueError), (1j, TypeError)]:
        with _raises(exc, "t"):
            ctl.evaluate(bad)


def test_plan_cost_is_a_finite_float(ctl):
    ctl.step(*_state())
    cost = ctl.plan_cost()
    assert isinstance(cost, float) and math.isfinite(cost) and cost >= 0.0


def test_qp_layout(ctl):
    data = ctl.qp(*_state())
    nv, rows = ctl.num_variables, ctl.num_rows
    assert nv == Q * (N + 1) + 1
    assert data.H.shape == (nv, nv) and data.f.shape == (nv,)
    assert data.A.shape == (rows, nv) and data.lo.shape == data.hi.shape == (rows,)
    assert isinstance(data.constant, float)
    assert np.isfinite(data.H).all() and np.isfinite(data.f).all() and np.isfinite(data.A).all()
    assert not np.isnan(data.lo).any() and not np.isnan(data.hi).any()
    assert (data.lo <= data.hi).all()
    np.testing.assert_allclose(data.H, data.H.T, rtol=1e-12, atol=1e-12)
    # asking for the QP does not change what the next step does
    other = Controller(N, Q, **OPTS)
    _same_step(ctl.step(*_state()), other.step(*_state()))


def test_closed_objects_refuse_calls():
    c = Controller(N, Q)
    with c:
        c.step(*_state())
    assert c.closed
    with pytest.raises(RuntimeError, match="closed"):
        c.step(*_state())
    c.close()  # twice is fine
    q = QpSolver(2, 1)
    q.close()
    with pytest.raises(RuntimeError, match="closed"):
        q.setup(np.eye(2), np.ones((1, 2)))


def test_many_objects_are_freed():
    for _ in range(200):
        Controller(N, Q).step(*_state())


# ---- discrete baseline ------------------------------------------------------------------------
def _discrete_size():
    sizes = mpc3_c.supported_discrete_sizes()
    if not sizes:
        pytest.skip("no discrete sizes compiled")
    return next((s for s in sizes if s[1] == Q), sizes[0])


def test_discrete_step_and_checks():
    p_samples, q = _discrete_size()
    with DiscreteMpc(p_samples, q, **OPTS) as d:
        assert (d.p, d.q) == (p_samples, q)
        r = d.step(*_state(q))
        assert r.status is Status.OPTIMAL
        assert r.control.shape == (q,) and r.controls.shape == (q, p_samples)
        with _raises(ValueError, "velocity"):
            d.step(_state(q)[0], np.zeros(q + 1), np.zeros(q))
        with _raises(ValueError, "u_min"):
            d.configure(u_min=1.0, u_max=0.0)
        assert d.options.u_max == OPTS["u_max"]
        d.reset()
        other = DiscreteMpc(p_samples, q, **OPTS)
        r1, r2 = d.step(*_state(q)), other.step(*_state(q))
        np.testing.assert_array_equal(r1.control, r2.control)


# ---- QP solver --------------------------------------------------------------------------------
def test_qp_solver_limits_and_sizes():
    nv, rows = mpc3_c.max_qp_variables(), mpc3_c.max_qp_rows()
    assert nv > 0 and rows > 0
    with _raises(ValueError, "num_variables"):
        QpSolver(nv + 1, 1)
    with _raises(ValueError, "num_rows"):
        QpSolver(1, rows + 1)
    with _raises(ValueError, "num_variables"):
        QpSolver(0, 1)
    with _raises(TypeError, "num_rows"):
        QpSolver(2, 1.0)


def test_qp_solver_solves_and_reports_multipliers():
    s = QpSolver(2, 1)
    assert s.setup(np.eye(2), [[1.0, 0.0]]) is Status.OPTIMAL
    r = s.solve([-1.0, -1.0], [-np.inf], [0.5])  # x0 <= 0.5 binds
    assert r.status is Status.OPTIMAL and r.ok
    np.testing.assert_allclose(r.x, [0.5, 1.0], atol=1e-12)
    np.testing.assert_allclose(r.lam, [0.5], atol=1e-12)  # > 0 at an upper bound
    r = s.solve(np.array([-1.0, -1.0], dtype=np.float32), [-np.inf], [np.inf])
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=1e-12)
    assert isinstance(r.iterations, int)
    s.reset()
    s.max_iterations = 50
    assert s.max_iterations == 50


def test_qp_solver_failure_is_a_status():
    s = QpSolver(1, 2)
    s.setup([[1.0]], [[1.0], [1.0]])
    r = s.solve([0.0], [1.0, -np.inf], [np.inf, 0.0])  # x >= 1 and x <= 0
    assert r.status.is_solver_failure
    r = s.solve([0.0], [-np.inf, -np.inf], [np.inf, 0.0])  # usable afterwards
    assert r.status is Status.OPTIMAL


def test_qp_failed_setup_keeps_the_previous_problem():
    s = QpSolver(2, 1)
    s.setup(np.eye(2), [[1.0, 0.0]])
    before = s.solve([-1.0, -1.0], [-np.inf], [0.5])
    with _raises(ValueError, "H"):
        s.setup([[1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0]])
    after = s.solve([-1.0, -1.0], [-np.inf], [0.5])
    assert after.status is Status.OPTIMAL
    np.testing.assert_allclose(after.x, before.x, atol=1e-12)


def test_qp_without_rows():
    s = QpSolver(2, 0)
    s.setup(2.0 * np.eye(2), np.zeros((0, 2)))
    r = s.solve([2.0, -4.0], [], [])
    assert r.status is Status.OPTIMAL and r.lam.shape == (0,)
    np.testing.assert_allclose(r.x, [-1.0, 2.0], atol=1e-12)


@pytest.mark.parametrize("H, A, exc, name", [
    (np.eye(3), np.ones((1, 2)), ValueError, "H"),
    (np.eye(2), np.ones((2, 2)), ValueError, "A"),
    (np.eye(2), np.ones(2), ValueError, "A"),
    (np.array([[1.0, np.nan], [np.nan, 1.0]]), np.ones((1, 2)), ValueError, "H"),
    (np.array([[1.0, np.inf], [np.inf, 1.0]]), np.ones((1, 2)), ValueError, "H"),
    (np.eye(2), np.array([[np.nan, 1.0]]), ValueError, "A"),
    (np.array([[1.0, 0.5], [0.0, 1.0]]), np.ones((1, 2)), ValueError, "symmetric"),
    (np.array([[1.0, 0.0], [0.0, -1.0]]), np.ones((1, 2)), ValueError, "positive definite"),
    ([["a", "b"], ["c", "d"]], np.ones((1, 2)), TypeError, "H"),
])
def test_qp_setup_checks(H, A, exc, name):
    s = QpSolver(2, 1)
    with _raises(exc, name):
        s.setup(H, A)


@pytest.mark.parametrize("f, lo, hi, exc, name", [
    ([0.0], [0.0], [1.0], ValueError, "f"),
    ([np.nan, 0.0], [0.0], [1.0], ValueError, "f"),
    ([np.inf, 0.0], [0.0], [1.0], ValueError, "f"),
    ([0.0, 0.0], [np.nan], [1.0], ValueError, "lo"),
    ([0.0, 0.0], [0.0], [np.nan], ValueError, "hi"),
    ([0.0, 0.0], [0.0, 0.0], [1.0], ValueError, "lo"),
    ([0.0, 0.0], [2.0], [1.0], ValueError, "lo"),
    ([0.0, 0.0], [np.inf], [np.inf], ValueError, "lo"),
    ([0.0, 0.0], [-np.inf], [-np.inf], ValueError, "hi"),
    (["x", 0.0], [0.0], [1.0], TypeError, "f"),
])
def test_qp_solve_checks(f, lo, hi, exc, name):
    s = QpSolver(2, 1)
    with pytest.raises(RuntimeError, match="setup"):
        s.solve([0.0, 0.0], [0.0], [1.0])
    s.setup(np.eye(2), [[1.0, 1.0]])
    with _raises(exc, name):
        s.solve(f, lo, hi)
    assert s.solve([0.0, 0.0], [-np.inf], [np.inf]).status is Status.OPTIMAL


def test_qp_max_iterations_checks():
    s = QpSolver(2, 1)
    with _raises(ValueError, "max_iterations"):
        s.max_iterations = 0
    with _raises(TypeError, "max_iterations"):
        s.max_iterations = 2.0


# ---- operators --------------------------------------------------------------------------------
def test_operators_layout():
    ops = mpc3_c.operators(N)
    m = N + 1
    assert set(ops) == {"nodes", "T", "T_start", "beta", "gamma", "weights"}
    for key in ("nodes", "T_start", "weights"):
        assert ops[key].shape == (m,)
    for key in ("T", "beta", "gamma"):
        assert ops[key].shape == (m, m)
    assert all(np.isfinite(a).all() for a in ops.values())
    assert (np.diff(ops["nodes"]) < 0).all()  # descending Chebyshev-Gauss nodes
    np.testing.assert_allclose(ops["weights"].sum(), 2.0, rtol=1e-12)


@pytest.mark.parametrize("n, exc", [(0, ValueError), (17, ValueError), (-1, ValueError),
                                    (3.0, TypeError), ("3", TypeError)])
def test_operators_checks(n, exc):
    with _raises(exc, "n"):
        mpc3_c.operators(n)


def test_sample_mean_control_is_the_plans_mean_over_the_period():
    x, v, goal = np.array([1.0, -0.5, 0.2]), np.array([0.01, 0.0, -0.02]), np.zeros(3)
    with Controller(3, 3, horizon=10.0, control_period=1.0) as c:
        r = c.step(x, v, goal)
        _, v_end, _ = c.evaluate(1.0)
        np.testing.assert_allclose(r.control, (v_end - v) / 1.0, rtol=1e-12, atol=1e-15)
        t = np.linspace(0.0, 1.0, 2001)
        _, _, u = c.evaluate(t)
        mean = np.trapz(u, t, axis=0) if hasattr(np, "trapz") else np.trapezoid(u, t, axis=0)
        np.testing.assert_allclose(r.control, mean, rtol=1e-6, atol=1e-12)
        assert not np.allclose(r.control, u[0])  # not u(t0): the plan turns within the period
    with Controller(3, 3, horizon=10.0, control_period=1.0, applied_control="start") as c:
        r = c.step(x, v, goal)
        np.testing.assert_allclose(r.control, c.evaluate(0.0)[2], rtol=1e-12, atol=1e-15)


def test_flown_points_drop_only_the_velocity_limits_inside_the_first_period():
    """The default constraint points, "flown": with the sample mean the velocity rows of the nodes
    within (0, control_period) have infinite bounds, every other row is "nodes_and_start"'s;
    with u(t0) applied the two QPs are the same."""
    assert Options().constraint_points == "flown"
    n, ts = 8, 1.0
    state = (np.array([2.0]), np.array([0.1]), np.array([0.0]))
    for applied in ("sample_mean", "start"):
        opts = dict(horizon=10.0, control_period=ts, applied_control=applied, u_min=-0.3,
                    u_max=0.3, v_min=-0.5, v_max=0.4)
        with Controller(n, 1, constraint_points="flown", **opts) as a, \
                Controller(n, 1, constraint_points="nodes_and_start", **opts) as b:
            qa, qb = a.qp(*state), b.qp(*state)
            np.testing.assert_array_equal(qa.A, qb.A)
            # rows of the axis: control at the n + 1 nodes, the applied control, velocity at the
            # n + 1 nodes, velocity at t0 + Ts (icc_transcription.hpp)
            inside = np.zeros(len(qa.lo), dtype=bool)
            if applied == "sample_mean":
                inside[n + 2:2 * n + 3] = a.node_times < ts
            assert inside.sum() == (2 if applied == "sample_mean" else 0)  # 0.076 s, 0.670 s
            assert np.all(np.isinf(qa.lo[inside])) and np.all(np.isinf(qa.hi[inside]))
            assert np.all(np.isfinite(qb.lo[inside])) and np.all(np.isfinite(qb.hi[inside]))
            np.testing.assert_array_equal(qa.lo[~inside], qb.lo[~inside])
            np.testing.assert_array_equal(qa.hi[~inside], qb.hi[~inside])


# ---- set_limits: the bounds-only update ------------------------------------------------------
def test_set_limits_is_configure_with_those_limits():
    a, b = Controller(N, Q, **OPTS), Controller(N, Q, **OPTS)
    limits = dict(u_min=-0.2, u_max=np.linspace(0.1, 0.4, Q), v_min=-np.inf, v_max=0.3)
    a.set_limits(**limits)
    b.configure(**limits)
    assert a.options == b.options
    for scale in (0.5, 1.0, 3.0):
        a.reset(), b.reset()
        _same_step(a.step(*_state(scale=scale)), b.step(*_state(scale=scale)))
    a.set_limits(u_max=0.3)  # None keeps the others
    assert a.options.u_min == -0.2 and a.options.u_max == 0.3 and a.options.v_max == 0.3


def test_set_limits_refuses_bad_limits_and_changes_nothing():
    a, b = Controller(N, Q, **OPTS), Controller(N, Q, **OPTS)
    _same_step(a.step(*_state()), b.step(*_state()))
    for bad, names in [
        (dict(u_min=np.nan), ("u_min",)),
        (dict(v_min=0.6), ("v_min", "v_max")),
        (dict(u_max=-np.inf), ("u_max",)),
        (dict(v_min=[0.1] * (Q + 1)), ("v_min",)),
        (dict(u_min="x"), ("u_min",)),
    ]:
        with pytest.raises((ValueError, TypeError)) as info:
            a.set_limits(**bad)
        assert all(n in str(info.value) for n in names), info.value
    assert a.options == b.options
    _same_step(a.step(*_state()), b.step(*_state()))  # the warm start and the limits as they were


def test_limits_changed_every_step_hold_in_a_zero_order_hold_loop():
    ts = 0.5
    ctl = Controller(N, Q, horizon=6.0, control_period=ts, u_min=-0.3, u_max=0.3, v_min=-0.5,
                     v_max=0.5, u_softness=0.0, v_softness=0.0)
    rng = np.random.default_rng(4)
    x, v = np.linspace(2.0, -1.0, Q), np.zeros(Q)
    worst = -np.inf
    for _ in range(80):
        ulim = rng.uniform(0.1, 0.4, Q)
        vlim = np.maximum(np.abs(v) + 0.02, rng.uniform(0.2, 0.6, Q))
        ctl.set_limits(u_min=-ulim, u_max=ulim, v_min=-vlim, v_max=vlim)
        r = ctl.step(x, v, np.zeros(Q))
        assert r.status is Status.OPTIMAL
        x, v = x + ts * v + 0.5 * ts * ts * r.control, v + ts * r.control
        worst = max(worst, np.max(np.abs(r.control) / ulim - 1), np.max(np.abs(v) / vlim - 1))
    assert worst <= 1e-12
    assert np.linalg.norm(x) < 1e-2
