"""mpc3 against independent references: numpy's Chebyshev integration, the continuous-time LQ
optimum (Hamiltonian matrix exponential, cross-checked by integrating the Riccati ODE with
scipy), quadprog and DAQP (PyPI) on random and controller QPs."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import chebyshev as npcheb

import mpc3_c

quadprog = pytest.importorskip("quadprog")
daqp = pytest.importorskip("daqp")
scipy_linalg = pytest.importorskip("scipy.linalg")
scipy_integrate = pytest.importorskip("scipy.integrate")
scipy_optimize = pytest.importorskip("scipy.optimize")


# ---- Chebyshev / ICC operators -------------------------------------------------------------
@pytest.mark.parametrize("n", range(1, 17))
def test_operators_match_numpy(n):
    ops = mpc3_c.operators(n)
    m = n + 1
    nodes = np.cos((np.arange(m) + 0.5) * np.pi / m)
    np.testing.assert_allclose(ops["nodes"], nodes, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ops["T"], npcheb.chebvander(nodes, n), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(ops["T_start"], (-1.0) ** np.arange(m))
    beta = np.empty((m, m))
    gamma = np.empty((m, m))
    for j in range(m):
        e = np.zeros(m)
        e[j] = 1
        beta[:, j] = npcheb.chebval(nodes, npcheb.chebint(e, m=1, lbnd=-1))
        gamma[:, j] = npcheb.chebval(nodes, npcheb.chebint(e, m=2, lbnd=-1))
    assert np.abs(ops["beta"] - beta).max() <= 1e-14
    assert np.abs(ops["gamma"] - gamma).max() <= 1e-14
    # Fejer's first rule integrates T_j exactly for j <= n
    for j in range(n + 1):
        exact = 0.0 if j % 2 else 2.0 / (1 - j * j)
        tj = np.cos(j * np.arccos(nodes))
        assert abs(ops["weights"] @ tj - exact) <= 1e-14


# ---- continuous-time LQ optimum ---------------------------------------------------------------
def lq_optimum(horizon, wu, wx, wv, x0, v0):
    """min int_0^T wu u^2 + wx x^2 + wv v^2 dt, x'' = u, free end: x0' P(0) x0 by the Hamiltonian
    matrix exponential, checked against the Riccati ODE integrated backwards."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Qm = np.diag([wx, wv])
    Z = np.block([[A, -B @ B.T / wu], [-Qm, -A.T]])
    Phi = scipy_linalg.expm(Z * horizon)
    P0 = -np.linalg.solve(Phi[2:, 2:], Phi[2:, :2])
    s = np.array([x0, v0])

    def riccati(t, p):
        P = p.reshape(2, 2)
        return -(A.T @ P + P @ A - P @ B @ B.T @ P / wu + Qm).ravel()  # dP/dt

    sol = scipy_integrate.solve_ivp(riccati, (horizon, 0.0), np.zeros(4), rtol=1e-12, atol=1e-14)
    P0_ode = sol.y[:, -1].reshape(2, 2)
    assert np.abs(P0 - P0_ode).max() < 1e-8
    return float(s @ P0 @ s)


def true_cost(n, horizon, alpha, x0, v0):
    """The exact cost integral of a plan (alpha), whatever quadrature planned it."""
    exact = mpc3_c.Controller(n, 1, horizon=horizon, quadrature="exact")
    qp = exact.qp([x0], [v0], [0.0])
    a = np.append(alpha.ravel(), 0.0)
    return 0.5 * a @ qp.H @ a + qp.f @ a + qp.constant


def test_exact_cost_matches_continuous_lq_optimum():
    horizon, x0, v0 = 2.5, 1.0, 0.0
    ref = lq_optimum(horizon, 1.0, 1.0, 0.0, x0, v0)
    print(f"\ncontinuous LQ optimum (dt = {horizon}, x0 = 1, Wu = Wx = 1, Wv = 0): {ref:.15f}")
    print("  n   exact: cost - optimum    fejer (paper): true cost - optimum   fejer QP value")
    errors = {}
    for n in range(3, 13):
        row = [f"{n:3d}"]
        for quad in ("exact", "fejer"):
            if (n, 1) not in mpc3_c.supported_sizes():
                row.append("   (not compiled)")
                continue
            c = mpc3_c.Controller(n, 1, horizon=horizon, quadrature=quad)
            r = c.step([x0], [v0], [0.0])
            assert r.ok
            cost = true_cost(n, horizon, r.alpha, x0, v0)
            errors[(n, quad)] = cost - ref
            row.append(f"{cost - ref:+.3e}")
            if quad == "fejer":
                row.append(f"{c.plan_cost():.12f}")
            else:
                assert abs(c.plan_cost() - cost) < 1e-12  # plan_cost is the exact integral here
        print("   ".join(row))
    assert abs(errors[(8, "exact")]) <= 1e-9
    # the optimum over a subspace can only be above the continuous optimum
    assert all(e >= -1e-12 for e in errors.values())
    # Fejer converges, but only algebraically: still far from round-off at n = 10
    assert abs(errors[(10, "fejer")]) < abs(errors[(3, "fejer")])
    assert abs(errors[(10, "fejer")]) > 1e3 * abs(errors[(10, "exact")])


# ---- QP solver against quadprog and DAQP -----------------------------------------------------
BIG = 1e30  # DAQP's infinity


def feasible(A, lo, hi):
    """Feasibility of lo <= A x <= hi by HiGHS (scipy's linprog): the arbiter of infeasibility,
    since quadprog can report "inconsistent" on degenerate feasible problems."""
    if A.shape[0] == 0:
        return True
    eq = lo == hi
    G = np.vstack([A[~eq & np.isfinite(hi)], -A[~eq & np.isfinite(lo)]])
    h = np.concatenate([hi[~eq & np.isfinite(hi)], -lo[~eq & np.isfinite(lo)]])
    res = scipy_optimize.linprog(
        np.zeros(A.shape[1]), A_ub=G if G.size else None, b_ub=h if G.size else None,
        A_eq=A[eq] if eq.any() else None, b_eq=lo[eq] if eq.any() else None,
        bounds=[(None, None)] * A.shape[1], method="highs")
    assert res.status in (0, 2), res.message
    return res.status == 0


def bound_scale(lo, hi):
    """1 + the largest finite bound: what primal residuals are relative to."""
    return 1 + np.abs(np.concatenate([lo[np.isfinite(lo)], hi[np.isfinite(hi)], [0.0]])).max()


def within_bounds(A, lo, hi, x):
    """lo <= A x <= hi to 1e-9 of bound_scale."""
    if A.shape[0] == 0:
        return True
    ax = A @ x
    return max((ax - hi).max(), (lo - ax).max()) <= 1e-9 * bound_scale(lo, hi)


def reference_solutions(H, f, A, lo, hi):
    """(x_quadprog or None if it reports infeasible, (x_daqp, exitflag))."""
    eq = lo == hi
    C = [A[eq]]
    b = [lo[eq]]
    up = ~eq & np.isfinite(hi)
    dn = ~eq & np.isfinite(lo)
    C += [-A[up], A[dn]]
    b += [-hi[up], lo[dn]]
    C = np.vstack(C)
    b = np.concatenate(b)
    try:
        xq = quadprog.solve_qp(H, -f, C.T.copy(), b, int(eq.sum()))[0] if C.size else np.linalg.solve(H, -f)
    except ValueError:
        xq = None
    sense = np.where(eq, 5, 0).astype(np.int32)
    xd, _, flag, _ = daqp.solve(
        H, f, A, np.where(np.isfinite(hi), hi, BIG), np.where(np.isfinite(lo), lo, -BIG), sense,
        primal_tol=1e-11,
    )
    return xq, (np.asarray(xd), flag)


def kkt_residual(H, f, A, lo, hi, x, lam):
    """Stationarity relative to 1 + |f|, primal feasibility and complementarity relative to
    1 + |b| (the largest finite bound)."""
    r = np.abs(H @ x + f + A.T @ lam).max() / (1 + np.abs(f).max())
    if A.shape[0]:
        scale = bound_scale(lo, hi)
        ax = A @ x
        res = [(ax - hi).max(), (lo - ax).max()]
        act_hi = lam > 0
        act_lo = lam < 0
        if act_hi.any():
            res.append((np.abs(ax - hi)[act_hi] * np.minimum(1, lam[act_hi] * 1e6)).max())
        if act_lo.any():
            res.append((np.abs(ax - lo)[act_lo] * np.minimum(1, -lam[act_lo] * 1e6)).max())
        r = max(r, max(res) / scale)
    return r


def random_qp(rng, kind):
    nv = int(rng.integers(1, 80))
    m = int(rng.integers(0, 169))
    B = rng.standard_normal((nv, nv))
    H = B @ B.T + 0.1 * np.eye(nv)
    f = 3 * rng.standard_normal(nv)
    A = rng.standard_normal((m, nv))
    point = 0.3 * rng.standard_normal(nv)
    centre = A @ point  # a point inside every row's range
    lo = centre - 2 * rng.random(m)
    hi = centre + 2 * rng.random(m)
    k = rng.random(m)
    lo[k < 0.25] = -np.inf
    hi[(k >= 0.25) & (k < 0.45)] = np.inf
    if kind == "degenerate" and m >= 6:
        A[1] = A[0]
        A[2] = -3 * A[0]
        lo[1], hi[1] = lo[0], hi[0]
        lo[2], hi[2] = -3 * hi[0], -3 * lo[0]
        eqs = min(m // 3, nv // 2)
        lo[3:3 + eqs] = hi[3:3 + eqs] = centre[3:3 + eqs]  # equality rows
        lo[-2:] = -np.inf
        hi[-2:] = centre[-2:]  # through the point where the equality rows meet
    if kind == "infeasible" and m >= 2:
        A[1] = A[0]
        lo[0], hi[0], lo[1], hi[1] = 1.0, 2.0, -2.0, -1.0
    return H, f, A, lo, hi


def test_random_qps_agree_with_quadprog_and_daqp():
    rng = np.random.default_rng(2026)
    counts = {"optimal": 0, "infeasible": 0, "infeasible unproven": 0, "quadprog false infeasible": 0}
    worst_obj = worst_kkt = worst_daqp = 0.0
    for t in range(5000):
        kind = ("plain", "degenerate", "infeasible")[t % 3] if t % 10 else "infeasible"
        H, f, A, lo, hi = random_qp(rng, kind)
        solver = mpc3_c.QpSolver(H.shape[0], A.shape[0])
        solver.setup(H, A)
        r = solver.solve(f, lo, hi)
        xq, (xd, flag) = reference_solutions(H, f, A, lo, hi)
        # An optimum within the bounds is itself the proof of feasibility; HiGHS (85 % of this
        # test's time) decides the rest, so a wrong "optimal" outside the bounds still fails.
        proven = r.status is mpc3_c.Status.OPTIMAL and within_bounds(A, lo, hi, r.x)
        if not proven and not feasible(A, lo, hi):
            # Never optimal; proven infeasible (a Farkas combination of the bounds themselves,
            # active_set.hpp) or, where the dual ray is too inaccurate to prove it, a failure.
            assert r.status is not mpc3_c.Status.OPTIMAL and r.status.is_solver_failure, (
                f"QP {t}: HiGHS infeasible, mpc3 {r.status}")
            assert xq is None and flag < 0, f"QP {t}: quadprog {xq is None}, DAQP flag {flag}"
            counts["infeasible" if r.status is mpc3_c.Status.INFEASIBLE else "infeasible unproven"] += 1
            continue
        assert r.status is mpc3_c.Status.OPTIMAL, f"QP {t} ({kind}): {r.status}"
        counts["optimal"] += 1
        obj = 0.5 * r.x @ H @ r.x + f @ r.x
        if xq is None:  # quadprog gave up on a degenerate feasible problem: DAQP is the reference
            counts["quadprog false infeasible"] += 1
            assert flag > 0
            xq = xd
        obj_q = 0.5 * xq @ H @ xq + f @ xq
        rel = abs(obj - obj_q) / max(1.0, abs(obj_q))
        worst_obj = max(worst_obj, rel)
        worst_kkt = max(worst_kkt, kkt_residual(H, f, A, lo, hi, r.x, r.lam))
        if flag > 0:
            obj_d = 0.5 * xd @ H @ xd + f @ xd
            worst_daqp = max(worst_daqp, abs(obj - obj_d) / max(1.0, abs(obj_d)))
        assert rel <= 1e-9, f"QP {t}: objective {obj} vs quadprog {obj_q}"
    print(f"\n5000 random QPs (<= 79 variables, <= 168 rows): {counts}; worst relative objective "
          f"difference to quadprog {worst_obj:.1e}, to DAQP {worst_daqp:.1e}; worst KKT residual "
          f"{worst_kkt:.1e}")
    assert worst_kkt <= 1e-9
    assert worst_daqp <= 1e-8  # DAQP's own tolerances are looser than ours
    assert counts["infeasible"] > 500 and counts["optimal"] > 3000
    assert counts["infeasible unproven"] <= 8  # 7 of 1,977 here (numerical failures, never optimal)


def test_warm_start_gives_cold_solution_on_random_qps():
    rng = np.random.default_rng(7)
    for t in range(200):
        H, f, A, lo, hi = random_qp(rng, "plain" if t % 2 else "degenerate")
        warm = mpc3_c.QpSolver(H.shape[0], A.shape[0])
        cold = mpc3_c.QpSolver(H.shape[0], A.shape[0])
        warm.setup(H, A)
        cold.setup(H, A)
        for _ in range(8):
            f = f + 0.3 * rng.standard_normal(f.size)
            rw = warm.solve(f, lo, hi)
            cold.reset()
            rc = cold.solve(f, lo, hi)
            assert rw.status == rc.status
            if rw.ok:
                np.testing.assert_allclose(rw.x, rc.x, rtol=0, atol=1e-8)


# ---- controller QPs ----------------------------------------------------------------------------
def expand_soft_rows(qp):
    """The controller's rows as one-sided rows G chi <= h: a soft row r reads
    A_r chi - s_r eps <= hi_r and A_r chi + s_r eps >= lo_r (A's slack column holds -s_r)."""
    G, h = [], []
    for r in range(qp.A.shape[0]):
        if np.isfinite(qp.hi[r]):
            G.append(qp.A[r])
            h.append(qp.hi[r])
        if np.isfinite(qp.lo[r]):
            a = -qp.A[r].copy()
            a[-1] = qp.A[r][-1]
            G.append(a)
            h.append(-qp.lo[r])
    return np.array(G), np.array(h)


def random_options(rng, q):
    def axes(lo, hi):
        return rng.uniform(lo, hi, q)

    umax = axes(0.005, 0.05)
    vmax = axes(0.01, 0.1)
    return dict(
        horizon=float(rng.uniform(0.5, 20)),
        control_weight=axes(0.1, 10),
        position_weight=axes(0.1, 10),
        velocity_weight=axes(0, 5),
        u_min=-umax,
        u_max=umax,
        v_min=-vmax,
        v_max=vmax,
        u_softness=axes(0, 0.05) * (rng.random() < 0.7),
        v_softness=axes(0, 0.5) * (rng.random() < 0.8),
        slack_weight=float(10 ** rng.uniform(1, 5)),
        quadrature=str(rng.choice(["exact", "fejer"])),
        units=str(rng.choice(["physical", "tau"])),
        constraint_points=str(rng.choice(["flown", "nodes_and_start", "nodes"])),
        # the exact penalty (one more row, s >= 0) on a third of them
        slack_linear_weight=float(10 ** rng.uniform(-2, 4)) if rng.random() < 0.3 else 0.0,
    )


def test_controller_qps_agree_with_quadprog_and_daqp():
    rng = np.random.default_rng(3)
    sizes = [s for s in mpc3_c.supported_sizes()]
    done = infeasible = quadprog_off = 0
    worst_obj = worst_daqp = 0.0
    while done + infeasible < 1000:
        n, q = sizes[int(rng.integers(len(sizes)))]
        c = mpc3_c.Controller(n, q, **random_options(rng, q))
        opts = c.options
        for _ in range(5):
            x = rng.standard_normal(q)
            v = 0.05 * rng.standard_normal(q)
            # a hard velocity limit that v0 already breaks is a modelling error (its multipliers
            # reach 1e9 and no double solver agrees to 1e-9 then: see the test below); keep v0
            # inside hard limits, let soft ones be violated
            hard_v = np.asarray(opts.v_softness) * np.ones(q) == 0
            vmax = np.asarray(opts.v_max) * np.ones(q)
            v = np.where(hard_v, np.clip(v, -0.9 * vmax, 0.9 * vmax), v)
            xt = 0.2 * rng.standard_normal(q)
            vt = 0.01 * rng.standard_normal(q)
            qp = c.qp(x, v, xt, vt)
            r = c.step(x, v, xt, vt)
            G, h = expand_soft_rows(qp)
            try:
                xq = quadprog.solve_qp(qp.H, -qp.f, -G.T.copy(), -h, 0)[0]
            except ValueError:
                xq = None
            if xq is None and not feasible(G, np.full(h.size, -np.inf), h):
                assert r.status is mpc3_c.Status.INFEASIBLE
                infeasible += 1
                continue
            assert xq is not None, "quadprog failed on a feasible controller QP"
            assert r.ok, r.status
            chi = np.append(r.alpha.ravel(), r.slack)
            obj = 0.5 * chi @ qp.H @ chi + qp.f @ chi
            assert (G @ chi - h).max() <= 1e-9 * (1 + np.abs(h).max())
            # the reference optimum: the better of quadprog and DAQP (each feasible); quadprog
            # alone is off by up to ~2e-8 on a few of these QPs where DAQP and mpc3 agree
            refs = [0.5 * xq @ qp.H @ xq + qp.f @ xq]
            xd, _, flag, _ = daqp.solve(qp.H, qp.f, G, h, -BIG * np.ones(h.size), primal_tol=1e-11)
            if flag > 0 and (G @ xd - h).max() <= 1e-9 * (1 + np.abs(h).max()):
                obj_d = 0.5 * xd @ qp.H @ xd + qp.f @ xd
                refs.append(obj_d)
                worst_daqp = max(worst_daqp, abs(obj - obj_d) / max(1.0, abs(obj_d)))
            quadprog_off += abs(refs[0] - min(refs)) > 1e-9 * max(1.0, abs(min(refs)))
            rel = abs(obj - min(refs)) / max(1.0, abs(min(refs)))
            worst_obj = max(worst_obj, rel)
            assert rel <= 1e-9, (n, q, obj, refs)
            # plan_cost is the QP objective plus its constant, without the slack penalty
            cost = obj + qp.constant - 0.5 * qp.H[-1, -1] * r.slack**2 - qp.f[-1] * r.slack
            assert abs(c.plan_cost() - cost) <= 1e-9 * max(1.0, abs(cost))
            done += 1
    print(f"\n{done} controller QPs: worst relative objective difference to the better of quadprog "
          f"and DAQP {worst_obj:.1e} (to DAQP {worst_daqp:.1e}; quadprog above DAQP by > 1e-9 in "
          f"{quadprog_off}); {infeasible} infeasible agreed")
    assert worst_daqp <= 1e-8


def test_nearly_infeasible_hard_set_is_solved_to_its_conditioning():
    """v0 five times a hard velocity limit, soft control limits: feasible only through a huge
    slack, multipliers ~1e9. The answer must still be optimal and agree with quadprog as far as
    the conditioning allows (constraint error ~ eps * sum |lambda|)."""
    if (10, 2) not in mpc3_c.supported_sizes():
        pytest.skip("n=10, q=2 not compiled")
    opts = dict(horizon=13.65141038361021, control_weight=[4.69226003, 1.31258048],
                position_weight=[4.12457964, 0.29106399], velocity_weight=[0.72150666, 2.142727],
                u_min=[-0.01932518, -0.02189734], u_max=[0.01932518, 0.02189734],
                v_min=[-0.01132026, -0.03861665], v_max=[0.01132026, 0.03861665],
                u_softness=[0.00796913, 0.02744368], v_softness=0.0, slack_weight=10807.94455497884,
                quadrature="exact", units="tau", constraint_points="nodes")
    c = mpc3_c.Controller(10, 2, **opts)
    x, v = [-1.6518002934310132, -0.8178593240212917], [-0.05774419399029682, 0.04076608277154797]
    xt, vt = [-0.3025864417920791, 0.3041371796982195], [-0.008151857651342109, 0.0005466297887244898]
    qp = c.qp(x, v, xt, vt)
    r = c.step(x, v, xt, vt)
    assert r.ok, r.status
    G, h = expand_soft_rows(qp)
    xq = quadprog.solve_qp(qp.H, -qp.f, -G.T.copy(), -h, 0)[0]
    chi = np.append(r.alpha.ravel(), r.slack)
    obj = 0.5 * chi @ qp.H @ chi + qp.f @ chi
    obj_q = 0.5 * xq @ qp.H @ xq + qp.f @ xq
    assert obj > 1e10  # the slack pays for the impossible deceleration
    assert abs(obj - obj_q) <= 1e-7 * abs(obj_q)
    assert (G @ chi - h).max() <= 1e-6


def test_controller_warm_start_equals_cold_closed_loop():
    for n, q in [(3, 3), (8, 6), (5, 2)]:
        if (n, q) not in mpc3_c.supported_sizes():
            continue
        opts = dict(horizon=10.0, u_min=-0.01, u_max=0.01, u_softness=0.01, v_min=-0.02,
                    v_max=0.02, v_softness=0.1)
        warm = mpc3_c.Controller(n, q, **opts)
        cold = mpc3_c.Controller(n, q, warm_start=False, **opts)
        rng = np.random.default_rng(n * q)
        x = rng.uniform(-1, 1, q)
        v = np.zeros(q)
        iters = [0, 0]
        for k in range(300):
            rw = warm.step(x, v, np.zeros(q))
            rc = cold.step(x, v, np.zeros(q))
            assert rw.ok and rc.ok
            np.testing.assert_allclose(rw.control, rc.control, rtol=0, atol=1e-9)
            iters[0] += rw.iterations
            iters[1] += rc.iterations
            x = x + 0.5 * v + 0.125 * rw.control
            v = v + 0.5 * rw.control + 1e-4 * rng.standard_normal(q)
        assert iters[0] < iters[1]


def test_unconstrained_plan_is_minus_h_inverse_f():
    for n, q in [(3, 1), (6, 3), (10, 6)]:
        c = mpc3_c.Controller(n, q, horizon=4.0, velocity_weight=0.5)
        rng = np.random.default_rng(n)
        x, v, xt = rng.standard_normal((3, q))
        qp = c.qp(x, v, xt)
        r = c.step(x, v, xt)
        sol = -np.linalg.solve(qp.H, qp.f)
        np.testing.assert_allclose(np.append(r.alpha.ravel(), r.slack), sol, rtol=1e-10, atol=1e-12)
        pos, vel, ctl = c.evaluate(0.0)
        np.testing.assert_allclose(pos, x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(vel, v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ctl, r.control, rtol=0, atol=1e-12)
        # x'' = u: integrate the planned control and velocity independently (Gauss-Legendre)
        t, w = np.polynomial.legendre.leggauss(40)
        T = 3.1
        ts = 0.5 * T * (t + 1)
        _, vel_t, ctl_t = c.evaluate(ts)
        pos_T, vel_T, _ = c.evaluate(T)
        np.testing.assert_allclose(vel_T - v, 0.5 * T * w @ ctl_t, rtol=0, atol=1e-12)
        np.testing.assert_allclose(pos_T - x, 0.5 * T * w @ vel_t, rtol=0, atol=1e-12)


def test_fig3_sample_mean_agrees_with_the_discrete_mpc():
    """The paper's Fig. 3 loop (Ts = 0.5 s, p = 5, n = 3): holding the plan's mean over Ts makes
    MPC^3 apply what the discrete MPC applies (its first sample is the mean over Ts by
    construction), where the paper's u(t0) overshoots; the closed-loop costs follow."""
    ts, p, n = 0.5, 5, 3

    def loop(mpc):
        x, v, cost, first = 1.0, 0.0, 0.0, None
        for _ in range(40):
            u = float(mpc.step([x], [v], [0.0]).control[0])
            first = u if first is None else first
            cost += ts * (u * u + x * x)
            x, v = x + ts * v + 0.5 * ts * ts * u, v + ts * u
        return first, cost

    u_mean, c_mean = loop(mpc3_c.Controller(n, 1, horizon=p * ts, control_period=ts))
    u_start, c_start = loop(mpc3_c.Controller(n, 1, horizon=p * ts, control_period=ts,
                                              applied_control="start"))
    u_disc, c_disc = loop(mpc3_c.DiscreteMpc(p, 1, horizon=p * ts))
    print(f"Fig. 3 first control: sample mean {u_mean:+.4f}, u(t0) {u_start:+.4f}, discrete "
          f"{u_disc:+.4f}; costs {c_mean:.4f}, {c_start:.4f}, {c_disc:.4f}")
    assert abs(u_mean - u_disc) < 0.01 < abs(u_start - u_disc)
    assert abs(c_mean - c_disc) < 0.01 < abs(c_start - c_disc)
