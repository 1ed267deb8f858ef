"""The one task every contender of the benchmark solves (bench/README.md), and the QPs that the
peers are given for it. Shared by the Python driver (host_py.py), the code generators
(setup_peers.py) and, through the constants written into the generated C, the native and M7
benchmarks (bench_host.cpp and m7/bench_m7.cpp implement the same scenario in C++).

The task: q independent double-integrator axes, control period TS = 0.5 s (zero-order hold),
  x += TS v + TS^2/2 u,   v += TS u + d,   d uniform in +-1e-4 m/s (a 32-bit LCG, seed 12345),
soft limits |u| <= 0.01 m/s^2 (softness 0.01) and |v| <= 0.02 m/s (softness 0.1), slack weight
1e4, weights Wu = Wx = 1, Wv = 0; start x = (1, -0.6, 0.3, 0.8, -0.4, 0.5)[:q] m, v = 0 but
v_1 = 0.01 m/s; target 0 until half-way, then +-0.5 m (alternating by axis); STEPS steps.

"Horizon p" means p control periods: the discrete MPCs use p samples of TS, mpc3's Controller
the same horizon time p * TS (its QP size depends on n and q only).

The discrete MPC (mpc3::DiscreteMpc's QP, condensed onto the controls, per axis):
  cost TS sum_{i=1..p} [Wu u_{i-1}^2 + Wx (x_i - xt)^2 + Wv (v_i - vt)^2] + 0.5 rho eps^2,
  rows  u_min - s_u eps <= u_i <= u_max + s_u eps,  v_min - s_v eps <= v_{i+1} <= v_max + s_v eps
(i = 0..p-1), one slack eps shared by all rows and axes. The sparse form (OSQP) keeps the states
as variables with the dynamics as equality rows; TinyMPC takes the same cost and dynamics but
hard limits and its own terminal cost (see peers_py.py)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

TS = 0.5
U_MAX = 0.01
U_SOFT = 0.01
V_MAX = 0.02
V_SOFT = 0.1
RHO = 1e4
WU, WX, WV = 1.0, 1.0, 0.0
NOISE = 1e-4
STEPS = 400
X0 = (1.0, -0.6, 0.3, 0.8, -0.4, 0.5)
INF = float("inf")


def mpc3_options(horizon: float) -> dict:
    """Keyword options of mpc3_c.Controller / DiscreteMpc for the task. Where the library has the
    option, the control period is given (the Controller then applies what a zero-order hold over
    it can deliver, DESIGN.md section 3), as a user with this 0.5 s loop would."""
    o = dict(horizon=horizon, u_min=-U_MAX, u_max=U_MAX, u_softness=U_SOFT, v_min=-V_MAX,
             v_max=V_MAX, v_softness=V_SOFT, slack_weight=RHO, control_weight=WU,
             position_weight=WX, velocity_weight=WV)
    try:
        import dataclasses
        import mpc3_c
        if "control_period" in {f.name for f in dataclasses.fields(mpc3_c.Options)}:
            o["control_period"] = TS
    except (ImportError, TypeError):
        pass
    return o


class Scenario:
    """Initial state, targets and the disturbance sequence (the same numbers as the C++ loops)."""

    def __init__(self, q: int, steps: int = STEPS):
        self.q, self.steps = q, steps
        self.x0 = np.array([X0[a % 6] for a in range(q)])
        self.v0 = np.zeros(q)
        if q > 1:
            self.v0[1] = 0.01
        self.targets = np.zeros((steps, q))
        late = np.array([0.5 if a % 2 == 0 else -0.5 for a in range(q)])
        self.targets[steps // 2 + 1:] = late  # C++: the target changes after step steps/2
        self.noise = np.zeros((steps, q))
        s = 12345
        for k in range(steps):
            for a in range(q):
                s = (s * 1664525 + 1013904223) & 0xFFFFFFFF
                self.noise[k, a] = ((s >> 8) / float(1 << 24) * 2 - 1) * NOISE

    @staticmethod
    def plant(x, v, u, d):
        return x + TS * v + 0.5 * TS * TS * u, v + TS * u + d


def closed_loop_metrics(xs, vs, us, targets):
    """Cost TS sum (Wu u^2 + Wx (x - xt)^2 + Wv v^2) of the applied controls and the states they
    were applied at, and the worst limit excess of u and of the velocity after each step."""
    cost = TS * float(np.sum(WU * us ** 2 + WX * (xs[:-1] - targets) ** 2 + WV * vs[:-1] ** 2))
    u_excess = max(0.0, float(np.max(np.abs(us))) - U_MAX)
    v_excess = max(0.0, float(np.max(np.abs(vs[1:]))) - V_MAX)
    return cost, u_excess, v_excess


# ---- the condensed discrete QP (DiscreteMpc's) ------------------------------------------------
class CondensedQp:
    """Variables [u axis 0 (p), ..., u axis q-1 (p), eps]; 0.5 y'Hy + (F z) ... per axis.
    Rows as two-sided C y - s eps <= hi, C y + s eps >= lo with hi/lo affine in v0."""

    def __init__(self, p: int, q: int):
        self.p, self.q = p, q
        ts = TS
        i = np.arange(1, p + 1)[:, None]
        j = np.arange(p)[None, :]
        sx = np.where(j < i, ts * ts * (i - j - 0.5), 0.0)
        sv = np.where(j < i, ts, 0.0)
        xz = np.stack([np.ones(p), np.arange(1, p + 1) * ts, np.zeros(p)], axis=1)  # (e, v0, vt)
        vz = np.tile([0.0, 1.0, -1.0], (p, 1))
        Ha = 2 * ts * (WU * np.eye(p) + WX * sx.T @ sx + WV * sv.T @ sv)
        self.Fa = 2 * ts * (WX * sx.T @ xz + WV * sv.T @ vz)  # f_a = Fa z_a
        Ca = np.vstack([np.eye(p), np.tril(np.full((p, p), ts))])
        nv = p * q + 1
        self.nv = nv
        self.H = np.zeros((nv, nv))
        self.C = np.zeros((2 * p * q, nv))  # alpha part only; slack column separate
        for a in range(q):
            self.H[a * p:(a + 1) * p, a * p:(a + 1) * p] = Ha
            self.C[a * 2 * p:(a + 1) * 2 * p, a * p:(a + 1) * p] = Ca
        self.H[-1, -1] = RHO
        self.soft = np.tile(np.r_[np.full(p, U_SOFT), np.full(p, V_SOFT)], q)
        self.hi0 = np.tile(np.r_[np.full(p, U_MAX), np.full(p, V_MAX)], q)
        self.lo0 = -self.hi0
        # f = Fe (x - xt) + Fv v and the bounds' shift Lv v, as matrices over all axes
        self.Fe, self.Fv = np.zeros((nv, q)), np.zeros((nv, q))
        self.Lv = np.zeros((2 * p * q, q))
        for a in range(q):
            self.Fe[a * p:(a + 1) * p, a] = self.Fa[:, 0]
            self.Fv[a * p:(a + 1) * p, a] = self.Fa[:, 1]
            self.Lv[a * 2 * p + p:(a + 1) * 2 * p, a] = -1.0  # v rows bound by v_max - v0

    def f(self, x, v, xt):
        """The linear term for the state (vt = 0)."""
        return self.Fe @ (x - xt) + self.Fv @ v

    def bounds(self, v):
        shift = self.Lv @ v
        return self.lo0 + shift, self.hi0 + shift

    def one_sided(self):
        """Every row as two one-sided rows G y <= g: [C, -s] y <= hi and [-C, -s] y <= -lo."""
        up = self.C.copy()
        up[:, -1] = -self.soft
        dn = -self.C.copy()
        dn[:, -1] = -self.soft
        return np.vstack([up, dn])

    def control(self, y):
        return y[0:self.p * self.q:self.p].copy()  # u_0 of every axis


# ---- the same ICC QP as mpc3's Controller (from the library) -----------------------------------
class IccQp:
    """The dense QP of mpc3_c.Controller (its ``qp()``), with f, lo, hi as affine maps of
    (x - xt, v) built once from the library (H and A are constant)."""

    def __init__(self, controller):
        q = controller.q
        self.q, self.n = q, controller.n
        zero = np.zeros(q)
        base = controller.qp(zero, zero, zero)
        self.H, self.A = base.H, base.A
        self.nv = self.H.shape[0]
        self.soft = -self.A[:, -1].copy()
        self.C = self.A.copy()
        self.C[:, -1] = 0
        self.lo0, self.hi0, self.f0 = base.lo, base.hi, base.f
        self.Fe = np.zeros((self.nv, q))
        self.Fv = np.zeros((self.nv, q))
        self.Lv = np.zeros((len(base.lo), q))
        for a in range(q):
            e = np.zeros(q)
            e[a] = 1.0
            d1 = controller.qp(e, zero, zero)
            d2 = controller.qp(zero, e, zero)
            self.Fe[:, a] = d1.f - base.f
            self.Fv[:, a] = d2.f - base.f
            lo_v = np.where(np.isfinite(d2.lo), d2.lo - np.where(np.isfinite(base.lo), base.lo, 0), 0)
            self.Lv[:, a] = lo_v
        # row n + 1 of each axis is the applied control (u(t0) = T(-1) alpha / h^2, or the mean
        # over the control period where the library has that option): the row of A that the
        # library puts after the node rows (IccTranscription's start / applied row).
        rb = len(base.lo) // q  # rows per axis (the library's layout; the applied row is n + 1)
        self.u_rows = [a * rb + self.n + 1 for a in range(q)]

    def f(self, x, v, xt):
        return self.f0 + self.Fe @ (x - xt) + self.Fv @ v

    def bounds(self, v):
        s = self.Lv @ v
        return self.lo0 + s, self.hi0 + s

    def one_sided(self):
        up = self.C.copy()
        up[:, -1] = -self.soft
        dn = -self.C.copy()
        dn[:, -1] = -self.soft
        return np.vstack([up, dn])

    def control(self, y):
        return self.C[self.u_rows] @ y


# ---- the sparse discrete QP (OSQP's usual MPC form) --------------------------------------------
class SparseQp:
    """Variables per axis [x_1, v_1, ..., x_p, v_p, u_0, ..., u_{p-1}], then eps. Equalities
    x_{i+1} = A x_i + B u_i (x_0 on the right-hand side), rows |u_i| <= u_max + s_u eps and
    |v_i| <= v_max + s_v eps (i = 1..p), each side its own row (the slack's sign differs)."""

    def __init__(self, p: int, q: int):
        self.p, self.q = p, q
        ts = TS
        nxa = 2 * p + p
        nv = nxa * q + 1
        self.nv, self.nxa = nv, nxa
        pdiag = np.zeros(nv)
        qlin_pos = []  # indices of position variables (for the linear term -2 TS Wx xt)
        rows, cols, vals = [], [], []
        lo, hi = [], []
        r = 0
        Ad = np.array([[1, ts], [0, 1.0]])
        Bd = np.array([0.5 * ts * ts, ts])
        self.eq_rows = []  # (row index, axis, component) of the first dynamics rows (x_0 terms)
        for a in range(q):
            o = a * nxa
            for i in range(p):
                pdiag[o + 2 * i] = 2 * ts * WX
                pdiag[o + 2 * i + 1] = 2 * ts * WV
                pdiag[o + 2 * p + i] = 2 * ts * WU
                qlin_pos.append(o + 2 * i)
            # dynamics: s_{i+1} - A s_i - B u_i = 0  (s_0 = x0: moved to the bounds)
            for i in range(p):
                for c in range(2):
                    rows.append(r); cols.append(o + 2 * i + c); vals.append(1.0)
                    if i > 0:
                        for k in range(2):
                            if Ad[c, k] != 0:
                                rows.append(r); cols.append(o + 2 * (i - 1) + k); vals.append(-Ad[c, k])
                    rows.append(r); cols.append(o + 2 * p + i); vals.append(-Bd[c])
                    if i == 0:
                        self.eq_rows.append((r, a, c))
                    lo.append(0.0); hi.append(0.0)
                    r += 1
        self.n_eq = r
        for a in range(q):
            o = a * nxa
            for i in range(p):
                for var, lim, soft in ((o + 2 * p + i, U_MAX, U_SOFT), (o + 2 * i + 1, V_MAX, V_SOFT)):
                    rows += [r, r]; cols += [var, nv - 1]; vals += [1.0, -soft]
                    lo.append(-INF); hi.append(lim); r += 1
                    rows += [r, r]; cols += [var, nv - 1]; vals += [1.0, soft]
                    lo.append(-lim); hi.append(INF); r += 1
        pdiag[-1] = RHO
        self.P = sp.diags(pdiag).tocsc()
        self.A = sp.csc_matrix((vals, (rows, cols)), shape=(r, nv))
        self.lo0 = np.array(lo)
        self.hi0 = np.array(hi)
        self.pos_idx = np.array(qlin_pos).reshape(q, p)
        self.u0_idx = np.array([a * nxa + 2 * p for a in range(q)])
        self.Fxt = np.zeros((nv, q))
        for a in range(q):
            self.Fxt[self.pos_idx[a], a] = -2 * TS * WX
        self.eq_idx = np.array([r for r, _, _ in self.eq_rows])
        self.Ex = np.zeros((len(self.eq_rows), q))
        self.Ev = np.zeros((len(self.eq_rows), q))
        for i, (_, a, c) in enumerate(self.eq_rows):
            self.Ex[i, a] = 1.0 if c == 0 else 0.0
            self.Ev[i, a] = TS if c == 0 else 1.0

    def f(self, x, v, xt):
        return self.Fxt @ xt

    def bounds(self, x, v):
        rhs = self.Ex @ x + self.Ev @ v  # A s_0 in the first dynamics rows
        lo, hi = self.lo0.copy(), self.hi0.copy()
        lo[self.eq_idx] = rhs
        hi[self.eq_idx] = rhs
        return lo, hi

    def control(self, y):
        return y[self.u0_idx].copy()


def tinympc_model(q: int):
    """A, B, Q, R of the task for TinyMPC (state [x_1, v_1, ..., x_q, v_q], cost 0.5 x'Qx + 0.5
    u'Ru per knot point, so Q = 2 TS diag(Wx, Wv), R = 2 TS Wu as in the condensed QP)."""
    Ad = np.array([[1, TS], [0, 1.0]])
    Bd = np.array([[0.5 * TS * TS], [TS]])
    A = np.kron(np.eye(q), Ad)
    B = np.kron(np.eye(q), Bd)
    Q = np.kron(np.eye(q), np.diag([2 * TS * WX, max(2 * TS * WV, 0.0)]))
    R = 2 * TS * WU * np.eye(q)
    return A, B, Q, R
