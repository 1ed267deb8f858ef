"""Worst inputs through Python and the C API (docs/robustness.md, the rows marked test_robustness):
the fallback control, large finite inputs, a cost that is not strictly convex, read-only and
non-contiguous arrays, NULL pointers and foreign handles in C, the iteration cap, the keep-out
capacity, a state error that overflows. Each test states the status or exception, what the object
is afterwards, and the control the caller gets."""

import math

import numpy as np
import pytest

import mpc3_c
from mpc3_c import Controller, Options, Polytope, QpSolver, Status
from mpc3_c import _ffi


def _size(*wanted):
    sizes = set(mpc3_c.supported_sizes())
    for s in wanted:
        if s in sizes:
            return s
    pytest.skip(f"none of the sizes {wanted} is compiled")


def _nodes_violation(ctl, r, opts):
    """Worst excess over the hard limits at the nodes and t0, relative to the limit."""
    n = ctl.n
    times = ctl.options.horizon / 2 * (mpc3_c.operators(n)["nodes"] + 1)
    _, vel, ctl_u = ctl.evaluate(times)
    worst = -math.inf
    u_lim, v_lim = opts["u_max"], opts.get("v_max", math.inf)
    worst = max(worst, float(np.max(np.abs(ctl_u))) / u_lim - 1, float(np.max(np.abs(r.control))) / u_lim - 1)
    if math.isfinite(v_lim):
        worst = max(worst, float(np.max(np.abs(vel))) / v_lim - 1)
    return worst


# ---- the fallback control ------------------------------------------------------------------
def test_fallback_previous_plan_continues_the_plan_then_zero():
    n, q = _size((3, 1), (8, 1), (3, 3))
    opts = dict(horizon=4.0, control_period=1.0, u_min=-0.3, u_max=0.3, v_min=-0.5, v_max=0.5)
    ctl = Controller(n, q, fallback="previous_plan", **opts)
    x, slow, fast, t = np.full(q, 2.0), np.full(q, 0.1), np.full(q, 2.0), np.zeros(q)
    r = ctl.step(x, slow, t)
    assert r.ok and r.source == "plan" and r.plan_age == 0
    # the plan's mean control over [k, k+1] s, from its velocity
    _, vel, _ = ctl.evaluate(np.arange(5.0))
    for k in range(1, 5):
        r = ctl.step(x, fast, t)  # |v| = 2 cannot be brought under 0.5 by the first node
        assert r.status is Status.INFEASIBLE and r.plan_age == k
        assert np.isnan(r.alpha).all() and math.isnan(r.slack)
        if k < 4:
            assert r.source == "previous_plan"
            np.testing.assert_allclose(r.control, np.clip(vel[k + 1] - vel[k], -0.3, 0.3), atol=1e-14)
        else:  # [4, 5] s is past the 4 s horizon
            assert r.source == "zero"
            np.testing.assert_array_equal(r.control, np.zeros(q))
    # the plan was kept through the failures and is replaced by the next success
    _, vel_after, _ = ctl.evaluate(np.arange(5.0))
    np.testing.assert_array_equal(vel, vel_after)
    r = ctl.step(x, slow, t)
    assert r.ok and r.source == "plan" and r.plan_age == 0


def test_fallback_zero_is_the_default_and_counted():
    n, q = _size((3, 1), (8, 1), (3, 3))
    ctl = Controller(n, q, horizon=4.0, control_period=1.0, u_min=-0.3, u_max=0.3, v_min=-0.5, v_max=0.5)
    assert ctl.options.fallback == "zero"
    x, fast, t = np.full(q, 2.0), np.full(q, 2.0), np.zeros(q)
    assert ctl.step(x, np.zeros(q), t).ok
    for k in (1, 2):
        r = ctl.step(x, fast, t)
        assert r.status is Status.INFEASIBLE and r.source == "zero" and r.plan_age == k
        np.testing.assert_array_equal(r.control, np.zeros(q))


def test_fallback_option_is_checked():
    with pytest.raises(ValueError, match="fallback"):
        Options(fallback="hold")
    with pytest.raises(TypeError, match="fallback"):
        Options(fallback=1)
    with pytest.raises(ValueError, match="control_period"):  # nothing to shift the plan by
        Options(fallback="previous_plan")
    assert Options.library_default().fallback == "zero"
    ffi, lib = _ffi.load()
    raw = ffi.new("mpc3_options *")
    lib.mpc3_options_default(raw)
    raw.fallback = 2
    out = ffi.new("mpc3_controller **")
    n, q = _size((3, 1), (8, 1), (3, 3))
    assert lib.mpc3_controller_create(n, q, raw, out) == lib.MPC3_INVALID_DATA
    raw.fallback = lib.MPC3_FALLBACK_PREVIOUS_PLAN  # with control_period 0
    assert lib.mpc3_controller_create(n, q, raw, out) == lib.MPC3_INVALID_DATA


# ---- large finite inputs -----------------------------------------------------------------
@pytest.mark.parametrize("size", [(3, 3), (8, 3), (3, 1), (8, 1)])
def test_large_errors_are_solved_or_failed_never_wrong(size):
    """The issue's cases at the API: |u| <= 1e-3 hard against position errors up to 1e300."""
    n, q = size
    if size not in set(mpc3_c.supported_sizes()):
        pytest.skip(f"{size} not compiled")
    opts = dict(horizon=10.0, u_min=-1e-3, u_max=1e-3, v_min=-1.0, v_max=1.0, v_softness=0.1)
    ctl = Controller(n, q, **opts)
    rng = np.random.default_rng(n * 10 + q)
    direction = rng.uniform(-1, 1, q)
    solved = []
    for e in range(-12, 301, 8):
        r = ctl.step(10.0 ** e * direction, np.zeros(q), np.zeros(q))
        assert r.status is not Status.INVALID_DATA
        if r.ok:
            assert _nodes_violation(ctl, r, opts) <= 1e-9, f"1e{e}: a hard limit broken"
            solved.append(e)
        else:
            np.testing.assert_array_equal(r.control, np.zeros(q))
    assert solved and max(solved) >= 300  # saturated plans are exact at any size


def test_a_state_error_that_overflows_is_invalid_data():
    """x - x_target = 1e308 - (-1e308) is not a double: the library rejects it, nothing changes."""
    n, q = _size((3, 1), (3, 3), (8, 1))
    ctl = Controller(n, q, horizon=2.0, u_min=-1.0, u_max=1.0)
    with pytest.raises(ValueError, match="rejected"):
        ctl.step(np.full(q, 1e308), np.zeros(q), np.full(q, -1e308))
    assert ctl.step(np.ones(q), np.zeros(q), np.zeros(q)).ok


# ---- the cost -----------------------------------------------------------------------------
def test_a_cost_that_is_not_strictly_convex_is_refused():
    """Wu = Wx = Wv = 0 leaves H = 0 (only the slack is weighted): configure refuses it and the
    controller keeps its options."""
    n, q = _size((3, 1), (3, 3), (8, 1))
    with pytest.raises(ValueError, match="rejected"):
        Controller(n, q, control_weight=0.0, position_weight=0.0, velocity_weight=0.0)
    ctl = Controller(n, q, horizon=2.0)
    before = ctl.step(np.ones(q), np.zeros(q), np.zeros(q))
    with pytest.raises(ValueError, match="rejected"):
        ctl.configure(control_weight=0.0, position_weight=0.0, velocity_weight=0.0)
    assert ctl.options.control_weight == 1.0
    after = Controller(n, q, horizon=2.0).step(np.ones(q), np.zeros(q), np.zeros(q))
    np.testing.assert_array_equal(before.control, after.control)


# ---- arrays -----------------------------------------------------------------------------------
def test_read_only_and_non_contiguous_inputs_are_read_not_written():
    n, q = _size((3, 3), (8, 3))
    a, b = Controller(n, q, horizon=2.0), Controller(n, q, horizon=2.0)
    x = np.array([1.0, -2.0, 0.5])
    ro = x.copy()
    ro.flags.writeable = False
    strided = np.zeros((q, 2))[:, 0]
    strided[:] = x
    fortran = np.asfortranarray(np.vstack([x, x]))[0]
    for arg in (ro, strided, fortran, x[::-1][::-1]):
        r1, r2 = a.step(arg, np.zeros(q), np.zeros(q)), b.step(x, np.zeros(q), np.zeros(q))
        np.testing.assert_array_equal(r1.control, r2.control)
    np.testing.assert_array_equal(ro, x)
    qp = QpSolver(2, 1)
    H = np.eye(2)
    H.flags.writeable = False
    assert qp.setup(H, np.ones((1, 2))) is Status.OPTIMAL
    f = np.array([-1.0, -1.0])
    f.flags.writeable = False
    assert qp.solve(f, [-np.inf], [1.0]).ok


# ---- the C API: NULL pointers, foreign handles --------------------------------------------
def test_c_null_pointers_are_refused_and_change_nothing():
    ffi, lib = _ffi.load()
    n, q = _size((3, 3), (3, 1), (8, 1))
    opts = ffi.new("mpc3_options *")
    lib.mpc3_options_default(opts)
    out = ffi.new("mpc3_controller **")
    N = ffi.NULL
    assert lib.mpc3_controller_create(n, q, N, out) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_create(n, q, opts, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_create(n, q, opts, out) == lib.MPC3_OPTIMAL
    c = ffi.gc(out[0], lib.mpc3_controller_destroy)
    x = ffi.new("double[]", [1.0] * q)
    z = ffi.new("double[]", q)
    u = ffi.new("double[]", q)
    it = ffi.new("int *")
    info = ffi.new("mpc3_step_info *")
    step = lib.mpc3_controller_step
    for j in range(q):
        u[j] = 7.0  # a refused call writes no control
    for args in ((N, x, z, z, N, u, it), (c, N, z, z, N, u, it), (c, x, N, z, N, u, it),
                 (c, x, z, N, N, u, it), (c, x, z, z, N, N, it)):
        assert step(*args) == lib.MPC3_NULL_ARGUMENT
    assert list(u) == [7.0] * q
    assert lib.mpc3_controller_configure(N, opts) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_configure(c, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_plan(c, N, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_plan_cost(c, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_step_info(c, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_step_info(N, info) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_io(N) == N
    assert lib.mpc3_controller_step_io(N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_step_io(c) == lib.MPC3_NULL_ARGUMENT  # no step block yet
    assert lib.mpc3_controller_qp(c, N, z, z, N, N, N, N, N, N, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_num_variables(N) == 0 and lib.mpc3_controller_num_rows(N) == 0
    lib.mpc3_controller_reset(N)
    lib.mpc3_controller_destroy(N)
    assert lib.mpc3_qp_create(2, 1, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_qp_solve(N, x, x, x, u, N, N) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_qp_max_iterations(N) == 0
    lib.mpc3_qp_destroy(N)
    lib.mpc3_discrete_destroy(N)
    # nothing of the above changed the controller: its first step is a fresh one's
    assert step(c, x, z, z, N, u, it) == lib.MPC3_OPTIMAL
    fresh = Controller(n, q)
    np.testing.assert_array_equal(np.frombuffer(ffi.buffer(u), dtype=np.float64),
                                  fresh.step(np.ones(q), np.zeros(q), np.zeros(q)).control)


def test_c_foreign_handles_are_refused():
    """A handle of another kind (through a cast) is refused with MPC3_INVALID_DATA, 0 from the
    getters; destroy leaves it alone, so it still works afterwards."""
    ffi, lib = _ffi.load()
    n, q = _size((3, 3), (3, 1), (8, 1))
    opts = ffi.new("mpc3_options *")
    lib.mpc3_options_default(opts)
    out = ffi.new("mpc3_controller **")
    assert lib.mpc3_controller_create(n, q, opts, out) == lib.MPC3_OPTIMAL
    c = ffi.gc(out[0], lib.mpc3_controller_destroy)
    qout = ffi.new("mpc3_qp **")
    assert lib.mpc3_qp_create(2, 1, qout) == lib.MPC3_OPTIMAL
    qp = ffi.gc(qout[0], lib.mpc3_qp_destroy)
    as_qp = ffi.cast("mpc3_qp *", c)
    as_ctl = ffi.cast("mpc3_controller *", qp)
    as_disc = ffi.cast("mpc3_discrete *", c)
    H = ffi.new("double[4]", [1, 0, 0, 1])
    A = ffi.new("double[2]", [1, 1])
    assert lib.mpc3_qp_setup(as_qp, H, A) == lib.MPC3_INVALID_DATA
    assert lib.mpc3_qp_max_iterations(as_qp) == 0
    assert lib.mpc3_qp_set_max_iterations(as_qp, 5) == lib.MPC3_INVALID_DATA
    x = ffi.new("double[]", [1.0] * q)
    z = ffi.new("double[]", q)
    u = ffi.new("double[]", [7.0] * q)
    assert lib.mpc3_controller_step(as_ctl, x, z, z, ffi.NULL, u, ffi.NULL) == lib.MPC3_INVALID_DATA
    assert list(u) == [7.0] * q  # no control written
    assert lib.mpc3_controller_configure(as_ctl, opts) == lib.MPC3_INVALID_DATA
    assert lib.mpc3_controller_num_variables(as_ctl) == 0
    assert lib.mpc3_controller_io(as_ctl) == ffi.NULL
    assert lib.mpc3_controller_step_io(as_ctl) == lib.MPC3_INVALID_DATA
    assert lib.mpc3_discrete_step(as_disc, x, z, z, ffi.NULL, u, ffi.NULL) == lib.MPC3_INVALID_DATA
    lib.mpc3_controller_reset(as_ctl)
    lib.mpc3_qp_destroy(as_qp)  # refused: not a QP
    lib.mpc3_controller_destroy(as_ctl)  # refused: not a controller
    lib.mpc3_discrete_destroy(as_disc)
    # both objects are intact
    assert lib.mpc3_controller_step(c, x, z, z, ffi.NULL, u, ffi.NULL) == lib.MPC3_OPTIMAL
    assert lib.mpc3_qp_setup(qp, H, A) == lib.MPC3_OPTIMAL


def test_closed_handles_in_python_raise():
    n, q = _size((3, 3), (3, 1), (8, 1))
    c = Controller(n, q)
    c.close()
    for call in (lambda: c.step(np.ones(q), np.zeros(q), np.zeros(q)), c.reset,
                 lambda: c.configure(horizon=2.0), lambda: c.evaluate(0.0), lambda: c.num_rows):
        with pytest.raises(RuntimeError, match="closed"):
            call()


# ---- the iteration cap and the keep-out capacity ---------------------------------------
def test_the_iteration_cap_is_a_status_with_the_fallback():
    n, q = _size((8, 3), (3, 3))
    opts = dict(horizon=10.0, control_period=1.0, u_min=-1e-3, u_max=1e-3, v_min=-1.0, v_max=1.0)
    ctl = Controller(n, q, fallback="previous_plan", max_iterations=2, **opts)
    r = ctl.step(np.full(q, 1e-4), np.zeros(q), np.zeros(q))  # nothing active: 0 changes
    assert r.ok and r.iterations <= 2
    far = np.array([5.0, -7.0, 3.0])[:q]
    r = ctl.step(far, np.zeros(q), np.zeros(q))  # saturates every axis: many changes
    assert r.status is Status.ITERATION_LIMIT and r.iterations == 2
    assert r.source == "previous_plan" and r.plan_age == 1
    assert np.all(np.abs(r.control) <= 1e-3)
    ctl.configure(max_iterations=1000)
    assert ctl.step(far, np.zeros(q), np.zeros(q)).ok


def test_keepout_capacity_exhausted_is_counted_not_failed():
    """More nodes want a keep-out row than there is room for (2(n+1) rows): the step is still
    solved with the rows of the smallest s, the rest counted in keepout_dropped (fewer than all
    4(n+1) nodes: those far enough give no row)."""
    n, q = _size((3, 3), (8, 3))
    ctl = Controller(n, q, horizon=10.0, u_min=-0.01, u_max=0.01, u_softness=0.01,
                     v_min=-0.02, v_max=0.02, v_softness=0.1)
    chaser, box = Polytope.box(0.05), Polytope.box(0.1)
    ctl.set_keepout(chaser, [box] * 4, passes=1)
    ident = np.array([1.0, 0, 0, 0])
    # four obstacles around the chaser, all closer than s_thr: every node of each wants a row
    poses = [(np.array(p, float), ident) for p in ([0.2, 0, 0], [-0.2, 0, 0], [0, 0.2, 0], [0, -0.2, 0])]
    r = ctl.step(np.zeros(3), np.zeros(3), np.array([1.0, 1.0, 0.0]), obstacle_poses=poses)
    assert r.ok
    assert r.keepout_rows == ctl.keepout_capacity == 2 * (n + 1)
    assert r.keepout_dropped > 0
