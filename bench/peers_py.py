"""The contenders of the Python benchmark (host_py.py), each behind one interface:

    c = Contender(...)        # set-up (not timed): factorisations, workspaces
    u, iters, ok = c.step(x, v, xt)   # timed: state -> QP data -> solve -> applied control

Every step() does the whole work a user's control loop does with that tool in Python: it maps the
state to the QP data the tool needs (numpy), calls the solver, and extracts the applied control.
Warm starts are on wherever the tool has them. Tolerances: the active-set solvers (mpc3, DAQP,
quadprog) solve to their defaults (near machine precision); OSQP (eps_abs = eps_rel = EPS) and
TinyMPC (abs_pri_tol = abs_dua_tol = EPS) are first-order methods with an absolute/relative
tolerance, set tighter than their defaults (1e-3) because the controls here are of order 1e-2.
"""

from __future__ import annotations

import abc

import numpy as np
import scipy.sparse as sp

import task

EPS = 1e-5  # OSQP eps_abs/eps_rel and TinyMPC abs_pri_tol/abs_dua_tol
OSQP_MAX_ITER = 4000
# OSQP's settings, Python and generated code alike: warm start, no polishing (the generated code
# has none), rho adapted every 25 iterations (OSQP's iteration-based rule; its default interval
# is set from the set-up time, which generated code cannot measure).
OSQP_SETTINGS = dict(verbose=False, eps_abs=EPS, eps_rel=EPS, warm_starting=True, polishing=False,
                     max_iter=OSQP_MAX_ITER, adaptive_rho=True, adaptive_rho_interval=25)
TINY_MAX_ITER = 1000
RHO_TINY = 100.0


class Contender(abc.ABC):
    """One solver on the task's closed loop; every contender implements step()."""
    name = "?"
    family = "?"   # "mpc3", "discrete" (the conventional MPC) or "icc" (peer on mpc3's QP)
    qp_size = ""   # variables x rows as the tool sees them

    @abc.abstractmethod
    def step(self, x, v, xt):  # -> (u (q,), iterations, ok)
        """One control step from the state (x, v) towards xt."""


# ---- mpc3 ---------------------------------------------------------------------------------------
class Mpc3Controller(Contender):
    family = "mpc3"

    def __init__(self, n, q, horizon):
        import mpc3_c
        self.name = f"mpc3 Controller<{n},{q}>"
        self.c = mpc3_c.Controller(n, q, **task.mpc3_options(horizon))
        self.qp_size = f"{self.c.num_variables}x{self.c.num_rows}"

    def step(self, x, v, xt):
        r = self.c.step(x, v, xt)
        return r.control, r.iterations, r.ok


class Mpc3Discrete(Contender):
    family = "discrete"

    def __init__(self, p, q):
        import mpc3_c
        self.name = "mpc3 DiscreteMpc"
        self.c = mpc3_c.DiscreteMpc(p, q, **task.mpc3_options(p * task.TS))
        self.qp_size = f"{p * q + 1}x{2 * p * q}"

    @staticmethod
    def available(p, q):
        import mpc3_c
        return (p, q) in mpc3_c.supported_discrete_sizes()

    def step(self, x, v, xt):
        r = self.c.step(x, v, xt)
        return r.control, r.iterations, r.ok


# ---- generic peers on a dense QP with two-sided soft rows ---------------------------------------
class DaqpDense(Contender):
    """DAQP's Python Model (workspace reused, its hot start) on the one-sided form of the QP."""

    def __init__(self, qp, family, name):
        import daqp
        self.qp, self.family, self.name = qp, family, name
        G = qp.one_sided()
        self.m = G.shape[0]
        lo, hi = qp.bounds(np.zeros(qp.q))
        self.d = daqp.Model()
        self.d.setup(qp.H, np.zeros(qp.nv), np.ascontiguousarray(G), np.r_[hi, -lo],
                     np.full(self.m, -1e30), np.zeros(self.m, dtype=np.intc))
        self.qp_size = f"{qp.nv}x{self.m}"

    def step(self, x, v, xt):
        lo, hi = self.qp.bounds(v)
        self.d.update(f=self.qp.f(x, v, xt), bupper=np.r_[hi, -lo])
        y, _, flag, info = self.d.solve()
        return self.qp.control(y), int(info["iterations"]), flag > 0


class QuadprogDense(Contender):
    """quadprog (Goldfarb-Idnani, no warm start) with the Cholesky factor given once
    (factorized=True), on the one-sided form."""

    def __init__(self, qp, family, name):
        import quadprog
        self.solve_qp = quadprog.solve_qp
        self.qp, self.family, self.name = qp, family, name
        R = np.linalg.cholesky(qp.H).T  # H = R'R
        self.Rinv = np.linalg.inv(R)
        self.Ct = -qp.one_sided().T.copy()  # C'y >= b  <=>  G y <= g
        self.qp_size = f"{qp.nv}x{self.Ct.shape[1]}"

    def step(self, x, v, xt):
        lo, hi = self.qp.bounds(v)
        try:
            y, _, _, it, _, _ = self.solve_qp(self.Rinv, -self.qp.f(x, v, xt), self.Ct, -np.r_[hi, -lo], 0, True)
        except ValueError:
            return np.zeros(self.qp.q), 0, False
        return self.qp.control(y), int(it[0]), True


class OsqpDense(Contender):
    """OSQP on the one-sided form of a dense QP (mpc3's ICC QP), warm-started."""

    def __init__(self, qp, family, name):
        import osqp
        self.qp, self.family, self.name = qp, family, name
        G = sp.csc_matrix(qp.one_sided())
        self.m = G.shape[0]
        lo, hi = qp.bounds(np.zeros(qp.q))
        self.s = osqp.OSQP()
        self.s.setup(sp.csc_matrix(np.triu(qp.H)), np.zeros(qp.nv), G, np.full(self.m, -np.inf),
                     np.r_[hi, -lo], **OSQP_SETTINGS)
        self.qp_size = f"{qp.nv}x{self.m}"

    def step(self, x, v, xt):
        lo, hi = self.qp.bounds(v)
        self.s.update(q=self.qp.f(x, v, xt), u=np.r_[hi, -lo])
        r = self.s.solve()
        return self.qp.control(r.x), int(r.info.iter), r.info.status_val == 1


# ---- the conventional MPC's own forms -----------------------------------------------------------
class OsqpSparse(Contender):
    """OSQP on the sparse discrete MPC (states and controls as variables), warm-started."""
    family = "discrete"

    def __init__(self, p, q):
        import osqp
        self.name = "OSQP sparse"
        self.qp = task.SparseQp(p, q)
        self.s = osqp.OSQP()
        lo, hi = self.qp.bounds(np.zeros(q), np.zeros(q))
        self.s.setup(self.qp.P, np.zeros(self.qp.nv), self.qp.A, lo, hi, **OSQP_SETTINGS)
        self.qp_size = f"{self.qp.nv}x{self.qp.A.shape[0]}"

    def step(self, x, v, xt):
        lo, hi = self.qp.bounds(x, v)
        self.s.update(q=self.qp.f(x, v, xt), l=lo, u=hi)
        r = self.s.solve()
        return self.qp.control(r.x), int(r.info.iter), r.info.status_val == 1


class TinyMpc(Contender):
    """TinyMPC (ADMM on the Riccati-structured problem). Differences from the task, which it
    cannot express: hard limits (no slack), the velocity limit on every knot point, and its own
    terminal cost (the infinite-horizon LQR cost-to-go of Q + rho I, R + rho I). N = p + 1 knot
    points (p controls); the velocity limit is left off knot 0 (the measured state, as in the task),
    else a disturbed v0 beyond the limit makes every later solve infeasible. rho = RHO_TINY, the
    best of 0.1, 1, 10, 100, 1000 on this task (q = 3, p = 20: fewest steps at the iteration cap).
    Its solution is warm-started by construction (the workspace persists). Its C++ prints a line
    per solve on stdout: host_py.py points fd 1 at /dev/null while it runs."""
    family = "discrete"

    def __init__(self, p, q):
        import tinympc
        self.name = "TinyMPC"
        A, B, Q, R = task.tinympc_model(q)
        self.q, self.N = q, p + 1
        xmax = np.tile([1e17, task.V_MAX], q)[:, None].repeat(self.N, 1)
        xmax[:, 0] = 1e17
        self.m = tinympc.TinyMPC()
        self.m.setup(A, B, Q, R, self.N, rho=RHO_TINY, x_min=-xmax, x_max=xmax,
                     u_min=-task.U_MAX * np.ones(q), u_max=task.U_MAX * np.ones(q),
                     abs_pri_tol=EPS, abs_dua_tol=EPS, max_iter=TINY_MAX_ITER)
        self.state = np.zeros(2 * q)
        self.ref = np.zeros(2 * q)
        self.qp_size = f"{(2 * q) * self.N + q * p} vars"

    def step(self, x, v, xt):
        self.state[0::2], self.state[1::2] = x, v
        self.ref[0::2] = xt
        self.m.set_x0(self.state)
        self.m.set_x_ref(self.ref)
        out = self.m.solve()
        sol = self.m._solver.solution
        return np.array(out["controls"], dtype=float), int(sol.iter), bool(sol.solved)
