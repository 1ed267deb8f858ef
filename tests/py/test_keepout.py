"""Keep-out in the controller from Python: the closed loop past an obstacle (collision without,
s >= 1 on a fine grid with it), the QP with keep-out rows against quadprog with rows rebuilt
here from the Chebyshev operators, the rows' conservativeness, and the argument checks."""

import math

import numpy as np
import pytest
import quadprog

import mpc3_c
from mpc3_c import Polytope, scale_factor

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
DOCKING = dict(horizon=10.0, u_min=-0.01, u_max=0.01, u_softness=0.01, v_min=-0.02, v_max=0.02,
               v_softness=0.1)
CHASER = Polytope.box(0.05)
OBSTACLE = Polytope.box(0.1)


def quat_z(deg):
    a = math.radians(deg) / 2
    return np.array([math.cos(a), 0.0, 0.0, math.sin(a)])


def closed_loop(ctl, obstacle_at, goal, steps, keepout=True, obstacle_q=IDENTITY, chaser_q=IDENTITY):
    """Zero-order hold on the double integrator (exact), s at 10 points per 0.5 s step."""
    x = np.zeros(3)
    v = np.zeros(3)
    min_s, rows = math.inf, 0
    for _ in range(steps):
        if keepout:
            r = ctl.step(x, v, goal, obstacle_poses=[(obstacle_at, obstacle_q)], chaser_attitude=chaser_q)
        else:
            r = ctl.step(x, v, goal)
        assert r.ok, r.status
        rows = max(rows, r.keepout_rows)
        for t in np.linspace(0, 0.5, 10, endpoint=False):
            p = x + v * t + 0.5 * r.control * t * t
            min_s = min(min_s, scale_factor(CHASER, (p, chaser_q), OBSTACLE, (obstacle_at, obstacle_q)).s)
        x = x + 0.5 * v + 0.125 * r.control
        v = v + 0.5 * r.control
    return min_s, float(np.linalg.norm(x - goal)), rows


@pytest.mark.parametrize("obstacle_at,goal,deg", [
    ((0.3, 0.32, 0.0), (0.6, 0.6, 0.0), 0.0),
    ((0.3, 0.3, 0.03), (0.6, 0.5, 0.1), 0.0),
    ((0.3, 0.33, 0.02), (0.6, 0.6, 0.05), 15.0),
])
def test_straight_path_collides_and_keepout_avoids(obstacle_at, goal, deg):
    obstacle_at, goal = np.array(obstacle_at), np.array(goal)
    plain = mpc3_c.Controller(3, 3, **DOCKING)
    s_plain, err_plain, _ = closed_loop(plain, obstacle_at, goal, 800, keepout=False, obstacle_q=quat_z(deg))
    guarded = mpc3_c.Controller(3, 3, **DOCKING)
    guarded.set_keepout(CHASER, [OBSTACLE])
    s_guard, err_guard, rows = closed_loop(guarded, obstacle_at, goal, 800, obstacle_q=quat_z(deg),
                                           chaser_q=quat_z(-2 * deg / 3))
    print(f"obstacle {obstacle_at}: min s without {s_plain:.4f}, with {s_guard:.4f} "
          f"(rows <= {rows}, final error {err_guard:.2e} m)")
    assert s_plain < 1 and err_plain < 0.01
    assert s_guard >= 1.3  # s_thr = 1.5 less the softness allowance
    assert err_guard < 0.01 and rows > 0


def keepout_rows_reference(ctl, x, v, obstacle_at, threshold, softness):
    """The keep-out rows of ctl's last step as one-sided rows G chi <= h, rebuilt from the
    Chebyshev operators: g . (gamma_k alpha + h v0 (tau_k + 1) + x0 - r_o) + softness eps >= s_thr."""
    n, q = ctl.n, ctl.q
    ops = mpc3_c.operators(n)
    h = ctl.options.horizon / 2
    G, hv = [], []
    for row in ctl.keepout_rows():
        k, g = row["node"], row["gradient"]
        a = np.zeros(q * (n + 1) + 1)
        for ax in range(3):
            a[ax * (n + 1):(ax + 1) * (n + 1)] = g[ax] * ops["gamma"][k]
        a[-1] = softness
        offset = h * (ops["nodes"][k] + 1) * v[:3] + x[:3] - obstacle_at
        G.append(-a)
        hv.append(-(threshold - g @ offset))
    return np.array(G), np.array(hv)


def test_keepout_qp_agrees_with_quadprog_and_rows_are_conservative():
    from test_reference import expand_soft_rows

    rng = np.random.default_rng(7)
    checked = 0
    worst = 0.0
    for n, q in [(3, 3), (5, 3), (8, 6), (4, 6)]:
        ctl = mpc3_c.Controller(n, q, **DOCKING)
        ctl.set_keepout(CHASER, [OBSTACLE], softness=0.2)
        obstacle_at = np.array([0.3, 0.32, 0.0])
        x, v = np.zeros(q), np.zeros(q)
        goal = np.zeros(q)
        goal[:3] = [0.6, 0.6, 0.0]
        for step in range(300):
            qp = ctl.qp(x, v, goal)
            r = ctl.step(x, v, goal, obstacle_poses=[(obstacle_at, IDENTITY)])
            assert r.ok
            if r.keepout_rows and step % 5 == 0:
                G0, h0 = expand_soft_rows(qp)
                G1, h1 = keepout_rows_reference(ctl, x, v, obstacle_at, 1.5, 0.2)
                G, hh = np.vstack([G0, G1]), np.concatenate([h0, h1])
                ref = quadprog.solve_qp(qp.H, -qp.f, -G.T.copy(), -hh, 0)[0]
                chi = np.append(r.alpha.ravel(), r.slack)
                obj = 0.5 * chi @ qp.H @ chi + qp.f @ chi
                obj_ref = 0.5 * ref @ qp.H @ ref + qp.f @ ref
                assert (G @ chi - hh).max() <= 1e-9 * (1 + np.abs(hh).max())
                rel = abs(obj - obj_ref) / max(1.0, abs(obj_ref))
                worst = max(worst, rel)
                assert rel <= 1e-8, (n, q, step, obj, obj_ref)
                # conservative: s at the node of the final plan >= g . d >= s_thr - softness slack
                for row in ctl.keepout_rows():
                    t = (ctl.options.horizon / 2) * (mpc3_c.operators(n)["nodes"][row["node"]] + 1)
                    p = ctl.evaluate(t)[0][:3]
                    d = p - obstacle_at
                    s = scale_factor(CHASER, (p, IDENTITY), OBSTACLE, (obstacle_at, IDENTITY)).s
                    assert s >= row["gradient"] @ d - 1e-9
                    assert row["gradient"] @ d >= 1.5 - 0.2 * r.slack - 1e-9
                checked += 1
            x = x + 0.5 * v + 0.125 * r.control
            v = v + 0.5 * r.control
            if q > 3:
                x[3:] += 0.001 * rng.standard_normal(q - 3)
    print(f"{checked} keep-out QPs: worst relative objective difference to quadprog {worst:.2e}")
    assert checked >= 20


def test_disabled_keepout_is_the_plain_step():
    a = mpc3_c.Controller(3, 3, **DOCKING)
    b = mpc3_c.Controller(3, 3, **DOCKING)
    a.set_keepout(CHASER, [OBSTACLE], enabled=False)
    x, v, goal = np.zeros(3), np.zeros(3), np.array([0.6, 0.6, 0.0])
    for _ in range(50):
        ra = a.step(x, v, goal, obstacle_poses=[], chaser_attitude=IDENTITY)
        rb = b.step(x, v, goal)
        assert np.array_equal(ra.alpha, rb.alpha) and ra.keepout_rows == 0
        x = x + 0.5 * v + 0.125 * rb.control
        v = v + 0.5 * rb.control


def test_keepout_arguments_are_checked():
    ctl = mpc3_c.Controller(3, 3, **DOCKING)
    assert ctl.keepout_capacity == 8
    with pytest.raises(TypeError, match="chaser"):
        ctl.set_keepout("cube", [OBSTACLE])
    with pytest.raises(TypeError, match=r"obstacles\[1\]"):
        ctl.set_keepout(CHASER, [OBSTACLE, 3])
    with pytest.raises(ValueError, match="obstacles"):
        ctl.set_keepout(CHASER, [OBSTACLE] * 5)
    with pytest.raises(ValueError, match="threshold"):
        ctl.set_keepout(CHASER, [OBSTACLE], threshold=0.0)
    with pytest.raises(ValueError, match="threshold"):
        ctl.set_keepout(CHASER, [OBSTACLE], threshold=math.nan)
    with pytest.raises(ValueError, match="softness"):
        ctl.set_keepout(CHASER, [OBSTACLE], softness=-1.0)
    with pytest.raises(ValueError, match="passes"):
        ctl.set_keepout(CHASER, [OBSTACLE], passes=0)
    with pytest.raises(ValueError, match="activation_radius"):
        ctl.set_keepout(CHASER, [OBSTACLE], activation_radius=-1.0)
    with pytest.raises(ValueError, match="q >= 3"):
        mpc3_c.Controller(3, 2).set_keepout(CHASER, [OBSTACLE])
    assert mpc3_c.Controller(3, 2).keepout_capacity == 0

    ctl.set_keepout(CHASER, [OBSTACLE])
    x, v, goal = np.zeros(3), np.zeros(3), np.array([0.6, 0.6, 0.0])
    pose = (np.array([0.3, 0.32, 0.0]), IDENTITY)
    with pytest.raises(ValueError, match="obstacle_poses"):
        ctl.step(x, v, goal, obstacle_poses=[pose, pose])
    with pytest.raises(ValueError, match=r"obstacle_poses\[0\] quaternion"):
        ctl.step(x, v, goal, obstacle_poses=[(pose[0], [2.0, 0, 0, 0])])
    with pytest.raises(ValueError, match=r"obstacle_poses\[0\] position"):
        ctl.step(x, v, goal, obstacle_poses=[([np.nan, 0, 0], IDENTITY)])
    with pytest.raises(TypeError, match=r"obstacle_poses\[0\]"):
        ctl.step(x, v, goal, obstacle_poses=[pose[0]])
    with pytest.raises(ValueError, match="chaser_attitude"):
        ctl.step(x, v, goal, obstacle_poses=[pose], chaser_attitude=[1.0, 1.0, 0, 0])
    # the failed calls changed nothing: the next step equals a fresh controller's
    fresh = mpc3_c.Controller(3, 3, **DOCKING)
    fresh.set_keepout(CHASER, [OBSTACLE])
    r1 = ctl.step(x, v, goal, obstacle_poses=[pose])
    r2 = fresh.step(x, v, goal, obstacle_poses=[pose])
    assert np.array_equal(r1.alpha, r2.alpha) and r1.iterations == r2.iterations


def test_c_api_keepout_null_and_range_arguments():
    """The C functions themselves: NULL pointers and out-of-range counts change nothing."""
    from mpc3_c import _ffi

    ffi, lib = _ffi.load()
    opts = ffi.new("mpc3_options*")
    lib.mpc3_options_default(opts)
    out = ffi.new("mpc3_controller**")
    assert lib.mpc3_controller_create(3, 3, opts, out) == lib.MPC3_OPTIMAL
    c = ffi.gc(out[0], lib.mpc3_controller_destroy)
    ko = ffi.new("mpc3_keepout_options*")
    lib.mpc3_keepout_options_default(ko)
    assert ko.enabled == 0 and ko.threshold == 1.5 and ko.passes == 2 and ko.from_previous_plan == 1
    ko.enabled = 1
    box = ffi.new("mpc3_polytope*")
    assert lib.mpc3_polytope_box(ffi.new("double[3]", [0.1, 0.1, 0.1]), box) == lib.MPC3_OPTIMAL
    assert lib.mpc3_controller_set_keepout(ffi.NULL, ko, box, box, 1) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_set_keepout(c, ffi.NULL, box, box, 1) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_set_keepout(c, ko, ffi.NULL, box, 1) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_set_keepout(c, ko, box, ffi.NULL, 1) == lib.MPC3_NULL_ARGUMENT
    assert lib.mpc3_controller_set_keepout(c, ko, box, box, -1) == lib.MPC3_INVALID_DATA
    assert lib.mpc3_controller_set_keepout(c, ko, box, box, lib.MPC3_MAX_OBSTACLES + 1) == lib.MPC3_INVALID_DATA
    bad = ffi.new("mpc3_polytope*")  # zero faces
    assert lib.mpc3_controller_set_keepout(c, ko, bad, box, 1) == lib.MPC3_INVALID_DATA
    assert lib.mpc3_controller_set_keepout(c, ko, box, box, 1) == lib.MPC3_OPTIMAL
    x = ffi.new("double[3]", [0.0, 0.0, 0.0])
    goal = ffi.new("double[3]", [0.6, 0.6, 0.0])
    u = ffi.new("double[3]")
    pose = ffi.new("double[7]", [0.3, 0.32, 0.0, 1.0, 0.0, 0.0, 0.0])
    info = ffi.new("mpc3_step_info*")
    step = lib.mpc3_controller_step_keepout
    N = ffi.NULL
    assert step(c, x, x, goal, N, N, N, N, u, info) == lib.MPC3_NULL_ARGUMENT
    assert step(c, N, x, goal, N, N, pose, N, u, info) == lib.MPC3_NULL_ARGUMENT
    assert step(c, x, x, goal, N, ffi.new("double[4]", [2.0, 0, 0, 0]), pose, N, u, info) == lib.MPC3_INVALID_DATA
    path = ffi.new("double[12]", [0.3] * 12)  # n = 3: four nodes
    path[5] = math.nan
    assert step(c, x, x, goal, N, N, pose, path, u, info) == lib.MPC3_INVALID_DATA
    path[5] = 0.3
    assert step(c, x, x, goal, N, N, pose, path, u, info) == lib.MPC3_OPTIMAL
    assert step(c, x, x, goal, N, N, pose, N, u, N) == lib.MPC3_OPTIMAL
    assert lib.mpc3_controller_keepout_row(c, -1, ffi.NULL, ffi.NULL, ffi.NULL, ffi.NULL) == lib.MPC3_INVALID_DATA
    assert lib.mpc3_controller_keepout_capacity(c) == 8
    # q < 3 cannot enable keep-out, but may set it disabled
    assert lib.mpc3_controller_create(3, 2, opts, out) == lib.MPC3_OPTIMAL
    c2 = ffi.gc(out[0], lib.mpc3_controller_destroy)
    assert lib.mpc3_controller_set_keepout(c2, ko, box, box, 1) == lib.MPC3_UNSUPPORTED_SIZE
    ko.enabled = 0
    assert lib.mpc3_controller_set_keepout(c2, ko, box, box, 1) == lib.MPC3_OPTIMAL
    assert lib.mpc3_controller_keepout_capacity(c2) == 0


def test_obstacle_paths_are_checked_and_a_static_path_is_the_static_step():
    ctl = mpc3_c.Controller(3, 3, **DOCKING)
    twin = mpc3_c.Controller(3, 3, **DOCKING)
    ctl.set_keepout(CHASER, [OBSTACLE])
    twin.set_keepout(CHASER, [OBSTACLE])
    ops = mpc3_c.operators(3)
    np.testing.assert_allclose(ctl.node_times, DOCKING["horizon"] / 2 * (ops["nodes"] + 1), rtol=1e-14)
    x, v, goal = np.zeros(3), np.zeros(3), np.array([0.6, 0.6, 0.0])
    at = np.array([0.3, 0.32, 0.0])
    pose = (at, IDENTITY)
    with pytest.raises(ValueError, match="obstacle_paths"):
        ctl.step(x, v, goal, obstacle_poses=[pose], obstacle_paths=[None, None])
    with pytest.raises(ValueError, match=r"obstacle_paths\[0\]"):
        ctl.step(x, v, goal, obstacle_poses=[pose], obstacle_paths=[np.zeros((3, 3))])
    with pytest.raises(ValueError, match=r"obstacle_paths\[0\]"):
        ctl.step(x, v, goal, obstacle_poses=[pose], obstacle_paths=[np.full((4, 3), np.nan)])
    for k in range(200):  # a path that stays at the pose is the static obstacle, to the bit
        a = ctl.step(x, v, goal, obstacle_poses=[pose], obstacle_paths=[np.tile(at, (4, 1))])
        b = twin.step(x, v, goal, obstacle_poses=[pose], obstacle_paths=[None])
        assert np.array_equal(a.alpha, b.alpha) and a.keepout_rows == b.keepout_rows
        x, v = x + 0.5 * v + 0.125 * a.control, v + 0.5 * a.control


def test_moving_obstacle_rows_hold_where_it_will_be():
    """An obstacle crossing the chaser's path at 12 mm/s: given its positions at the nodes' times,
    every row holds against the obstacle where it will be and s stays above 1 on a fine grid of
    the true motion."""
    ctl = mpc3_c.Controller(3, 3, control_period=0.5, **DOCKING)
    ctl.set_keepout(CHASER, [OBSTACLE], threshold=1.5)
    start, velocity = np.array([0.4, -0.45, 0.02]), np.array([0.0, 0.012, 0.0])
    x, v, goal = np.zeros(3), np.zeros(3), np.array([0.8, 0.0, 0.0])
    worst_gap, min_s, rows, sample_rows = np.inf, np.inf, 0, 0
    for k in range(300):
        t = 0.5 * k
        path = start + np.outer(t + ctl.node_times, velocity)
        r = ctl.step(x, v, goal, obstacle_poses=[(start + t * velocity, IDENTITY)], obstacle_paths=[path])
        assert r.ok
        for row in ctl.keepout_rows():
            if row["node"] == len(ctl.node_times):  # the sample point: where the hold is at t + Ts
                tk, at = 0.5, x + 0.5 * v + 0.125 * r.control
                sample_rows += 1
            else:
                tk = ctl.node_times[row["node"]]
                at = ctl.evaluate(tk)[0]
            d = at - (start + (t + tk) * velocity)
            s = scale_factor(CHASER, (at, IDENTITY), OBSTACLE, (start + (t + tk) * velocity, IDENTITY)).s
            worst_gap = min(worst_gap, s - row["gradient"] @ d)  # conservative: s >= g . d
            rows += 1
        for tj in np.linspace(0.0, 0.5, 10, endpoint=False):
            p = x + v * tj + 0.5 * r.control * tj * tj
            min_s = min(min_s, scale_factor(CHASER, (p, IDENTITY), OBSTACLE,
                                            (start + (t + tj) * velocity, IDENTITY)).s)
        x, v = x + 0.5 * v + 0.125 * r.control, v + 0.5 * r.control
    assert rows > 10 and sample_rows > 0 and worst_gap >= -1e-9
    assert min_s >= 1.2
    assert np.linalg.norm(x - goal) < 0.01


def test_keepout_step_fast_and_checked_paths_agree():
    """float64 arrays go to C as they are (the library checks them); lists go through the full
    checks first. Both give the same step, and a bad value in an array is still named."""
    a = mpc3_c.Controller(3, 3, **DOCKING)
    b = mpc3_c.Controller(3, 3, **DOCKING)
    for c in (a, b):
        c.set_keepout(CHASER, [OBSTACLE, OBSTACLE])
    at, other = np.array([0.3, 0.32, 0.0]), np.array([0.5, 0.1, 0.0])
    path = np.tile(other, (4, 1))
    x, v, goal = np.zeros(3), np.zeros(3), np.array([0.6, 0.6, 0.0])
    for _ in range(100):
        ra = a.step(x, v, goal, obstacle_poses=[(at, IDENTITY), (other, IDENTITY)],
                    chaser_attitude=IDENTITY, obstacle_paths=[None, path])
        rb = b.step(list(x), list(v), list(goal), obstacle_poses=[(list(at), [1, 0, 0, 0]), (tuple(other), [1, 0, 0, 0])],
                    chaser_attitude=[1, 0, 0, 0], obstacle_paths=[None, path.tolist()])
        assert np.array_equal(ra.alpha, rb.alpha) and ra.keepout_rows == rb.keepout_rows
        x, v = x + 0.5 * v + 0.125 * ra.control, v + 0.5 * ra.control
    with pytest.raises(ValueError, match=r"obstacle_poses\[1\] quaternion"):
        a.step(x, v, goal, obstacle_poses=[(at, IDENTITY), (other, np.array([2.0, 0, 0, 0]))])
    with pytest.raises(ValueError, match=r"obstacle_paths\[1\]"):
        a.step(x, v, goal, obstacle_poses=[(at, IDENTITY), (other, IDENTITY)],
               obstacle_paths=[None, np.full((4, 3), np.nan)])
    with pytest.raises(ValueError, match="chaser_attitude"):
        a.step(x, v, goal, obstacle_poses=[(at, IDENTITY), (other, IDENTITY)],
               chaser_attitude=np.array([0.5, 0.0, 0.0, 0.0]))
    ra = a.step(x, v, goal, obstacle_poses=[(at, IDENTITY), (other, IDENTITY)])
    rb = b.step(x, v, goal, obstacle_poses=[(at, IDENTITY), (other, IDENTITY)])
    assert np.array_equal(ra.alpha, rb.alpha)  # the failed calls changed nothing
