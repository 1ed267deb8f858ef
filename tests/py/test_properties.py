"""Property-based tests (hypothesis) of the Python API (issue 11, item 7).

Each test states one property of mpc3_c that must hold for every input its strategy draws;
hypothesis looks for an input that breaks it and shrinks it to a small one. The example-based
tests (test_api.py, test_robustness.py) fix the cases of docs/robustness.md; these draw states,
targets, weights and limits over many magnitudes (1e-12 ... 1e12, and states of 1e50 ... 1e300),
bad arguments after random histories, and random call sequences.

Runs are reproducible and bounded: derandomize=True (a fixed seed), no example database, no
deadline, a fixed number of examples per test (the numbers at @examples).

Where a property found a defect of the library, the case is reproduced by a test at the end of
the file (FINDING 1-4). Findings 1, 2 and 4 (false INFEASIBLE claims) are fixed (active_set.hpp,
farkas), finding 3 (a warm step 1.26e-9 outside a hard limit) by the certificate's compensated
row check; all four are regression tests now.

Only sizes that the default build and the reduced grid of a quick local build both have are used,
so that MPC3_LIBRARY may point at either.
"""

from __future__ import annotations

import functools
import math
import operator
import os
import re
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

import mpc3_c
from mpc3_c import Controller, DiscreteMpc, Polytope, QpSolver, Status

INF = math.inf

# (n, q) and (p, q): in the default build (n 3..12, q 1, 2, 3, 6; p 5..40, q 1, 3, 6) and in a
# reduced one (n 3, 8; q 1, 3; p 5, q 1).
SIZES = [s for s in ((3, 1), (3, 3), (8, 1), (8, 3)) if s in set(mpc3_c.supported_sizes())]
DISCRETE_SIZES = [s for s in ((5, 1),) if s in set(mpc3_c.supported_discrete_sizes())]
if not SIZES:
    pytest.skip("none of the sizes (3|8, 1|3) is compiled into this libmpc3_c",
                allow_module_level=True)


# MPC3_PROPERTY_SCALE=k runs k times as many examples (a longer search; the default is CI's).
SCALE = int(os.environ.get("MPC3_PROPERTY_SCALE", "1"))


def examples(n):
    """Reproducible, bounded hypothesis settings with n examples (times SCALE)."""
    return settings(derandomize=True, database=None, deadline=None, max_examples=n * SCALE,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# ---- strategies -------------------------------------------------------------------------------
# Built once: hypothesis validates a strategy the first time it draws from it, and building them
# per draw spent most of the run in that validation. A magnitude is one draw, 10^t for a float t.
def _magnitudes(low, high):
    """Positive floats 10^t, t in [low, high]."""
    return st.floats(float(low), float(high)).map(lambda t: 10.0**t)


def _huge(t):
    """10^t up to t = 13, then t in (13, 17] stretched over 10^50 ... 10^301."""
    return 10.0**t if t <= 13 else 10.0 ** (50.0 + (t - 13.0) * 62.75)


MAGNITUDE = _magnitudes(-12, 13)  # 1e-12 ... 1e13
MAGNITUDE_OR_HUGE = st.floats(-12.0, 17.0).map(_huge)  # and 1e50 ... 1e301, one time in seven
HORIZON = _magnitudes(-3, 3)  # 1e-3 ... 1e3 s
_SIGN = st.sampled_from([1.0, -1.0, 1.0, -1.0, 0.0])  # 0 one time in five
SIGNED = st.builds(operator.mul, _SIGN, MAGNITUDE)
SIGNED_OR_HUGE = st.builds(operator.mul, _SIGN, MAGNITUDE_OR_HUGE)
GAP = st.one_of(st.just(0.0), st.just(INF), MAGNITUDE)  # a distance to a bound: 0, any, none

# One axis' (min, max): none, symmetric, one-sided at any value (0 included), an interval (which
# may exclude 0), or exactly zero.
LIMIT_PAIR = st.one_of(
    st.just((-INF, INF)),
    MAGNITUDE.map(lambda size: (-size, size)),
    SIGNED.map(lambda b: (-INF, b)),
    SIGNED.map(lambda b: (b, INF)),
    st.tuples(SIGNED, SIGNED).map(lambda pair: tuple(sorted(pair))),
    st.just((0.0, 0.0)),
)
BAD_NUMBER = st.sampled_from([math.nan, INF, -INF])


@functools.lru_cache(maxsize=None)
def vectors(q, elements):
    """float64 arrays of q entries drawn from elements."""
    return st.lists(elements, min_size=q, max_size=q).map(lambda xs: np.array(xs, dtype=float))


@functools.lru_cache(maxsize=None)
def limits(q):
    """(min, max) arrays of q axes."""
    return st.lists(LIMIT_PAIR, min_size=q, max_size=q).map(
        lambda pairs: (np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])))


@functools.lru_cache(maxsize=None)
def states(q, huge=True):
    """(position, velocity, target_position, target_velocity); target_velocity is None (zero)
    half the time. huge=True: entries up to 1e301."""
    entry = SIGNED_OR_HUGE if huge else SIGNED
    return st.tuples(vectors(q, entry), vectors(q, entry), vectors(q, entry),
                     st.one_of(st.none(), vectors(q, SIGNED)))


@functools.lru_cache(maxsize=None)
def zero_or(strategy):
    """0 half the time, else strategy."""
    return st.one_of(st.just(0.0), strategy)


QUADRATURES = st.sampled_from(["exact", "fejer"])
UNITS = st.sampled_from(["physical", "tau"])
CONSTRAINT_POINTS = st.sampled_from(["flown", "nodes_and_start", "nodes"])
APPLIED_CONTROLS = st.sampled_from(["sample_mean", "start"])
FALLBACKS = st.sampled_from(["zero", "previous_plan"])
PERIOD_FRACTION = st.one_of(st.just(0.0), st.floats(0.01, 1.0))  # of the horizon; 0: none
MAX_ITERATIONS = st.one_of(st.just(1000), st.integers(1, 6))  # the default, or a cap that bites


@st.composite
def options_for(draw, q, hard=False, weights=MAGNITUDE):
    """Controller options for q axes: weights, slack weight and softness from `weights`, limits
    from LIMIT_PAIR, every enumerated option, the iteration cap, a control period (0, or up to
    the horizon) and the fallback. hard=True: every limit hard."""
    horizon = draw(HORIZON)
    period = draw(PERIOD_FRACTION) * horizon
    u_min, u_max = draw(limits(q))
    v_min, v_max = draw(limits(q))
    return dict(
        horizon=horizon,
        control_weight=draw(weights),  # > 0: the cost is strictly convex
        position_weight=draw(zero_or(weights)),
        velocity_weight=draw(zero_or(weights)),
        slack_weight=draw(weights),
        u_min=u_min, u_max=u_max, v_min=v_min, v_max=v_max,
        u_softness=0.0 if hard else draw(zero_or(weights)),
        v_softness=0.0 if hard else draw(zero_or(weights)),
        quadrature=draw(QUADRATURES),
        units=draw(UNITS),
        constraint_points=draw(CONSTRAINT_POINTS),
        applied_control=draw(APPLIED_CONTROLS),
        max_iterations=draw(MAX_ITERATIONS),
        control_period=period,
        fallback=draw(FALLBACKS) if period > 0 else "zero",
    )


@st.composite
def problems(draw, hard=False, weights=MAGNITUDE):
    """(n, q, options): a compiled size and options_for it."""
    n, q = draw(st.sampled_from(SIZES))
    return n, q, draw(options_for(q, hard, weights))


# ---- helpers ----------------------------------------------------------------------------------
def bits(value):
    """The bytes of a float or an array: equal bits, not just equal values (-0.0 != 0.0)."""
    if isinstance(value, np.ndarray):
        return value.dtype.str, value.shape, value.tobytes()
    return struct.pack("<d", value)


def assert_same_step(a, b):
    """Two StepResults bitwise equal, field by field."""
    assert a.status is b.status
    assert (a.iterations, a.source, a.plan_age) == (b.iterations, b.source, b.plan_age)
    assert (a.keepout_rows, a.keepout_dropped) == (b.keepout_rows, b.keepout_dropped)
    assert bits(a.control) == bits(b.control), (a.control, b.control)
    assert bits(a.alpha) == bits(b.alpha)
    assert bits(a.slack) == bits(b.slack)


def plan_of(ctl):
    """(position, velocity, control) of the plan at 5 times, and its cost; None without a plan."""
    try:
        return ctl.evaluate(np.linspace(0.0, ctl.options.horizon, 5)), ctl.plan_cost()
    except RuntimeError:
        return None


def assert_same_plan(a, b):
    """The plans of two controllers bitwise equal (or neither has one)."""
    plan_a, plan_b = plan_of(a), plan_of(b)
    assert (plan_a is None) == (plan_b is None)
    if plan_a is not None:
        for x, y in zip(plan_a[0], plan_b[0]):
            assert bits(x) == bits(y)
        assert bits(plan_a[1]) == bits(plan_b[1])


def assert_same_qp(a, b):
    """Two QpData bitwise equal."""
    for x, y in zip(a, b):
        assert bits(x) == bits(y)


def names(message, word):
    """Whether the message names word as a whole identifier ("position" is not named by
    "target_position")."""
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])", message) is not None


def finite_size(a):
    """Per entry: |a| where finite, 0 for +-inf."""
    return np.where(np.isfinite(a), np.abs(a), 0.0)


def tolerance(lo, hi, plan, data):
    """How far a value may lie outside [lo, hi] (per axis), in the user's units:

      1e-9 * L        L the limit's larger finite bound (docs/robustness.md: "no kOptimal plan
                      breaks a hard limit by more than 1e-9 of it"; the solver's feasibility
                      tolerance is relative to that bound, active_set.hpp),
    + 1e-12 * plan    the rounding of the value from the plan (about 4500 eps of its size),
    + 1e-300 + 2^-1040 * data   a limit of exactly 0 is held to subnormal rounding of the data
                      the solver sees (active_set.hpp, tolerance()), which are scaled by a power
                      of two near their size when that exceeds 1e77 (block_qp.hpp, scaling.hpp).
    """
    return (1e-9 * np.maximum(finite_size(lo), finite_size(hi)) + 1e-12 * plan + 1e-300
            + np.ldexp(data, -1040))


def outside(values, lo, hi, tol, what):
    """Messages for the axes (columns) of values that lie outside [lo - tol, hi + tol] (none for
    no values)."""
    if len(values) == 0:
        return []
    excess = np.max(np.maximum(lo - values, values - hi), axis=0)
    return [f"{what}, axis {a}: {values[:, a]} outside [{lo[a]}, {hi[a]}] by {excess[a]:.3g} > "
            f"tolerance {tol[a]:.3g}" for a in range(values.shape[1]) if excess[a] > tol[a]]


def hard_limit_violations(ctl, result, options, state):
    """Where an optimal plan breaks a hard limit by more than tolerance(), in the user's units, at
    the points the problem constrains: the control and the velocity at the plan's n+1 nodes, and
    with constraint_points="nodes_and_start" or "flown" the applied control (the step's result)
    and, with a control period, the velocity at its end; "flown" with the sample mean not the
    velocity at the nodes within (0, control_period), where a hold flies a linear velocity, not
    the plan's. The rounding scale of a value from the plan (h = horizon / 2, |T_k| <= 1 and
    |beta_k| <= 2 on [-1, 1]): sum |alpha| / h^2 for a control, |v0| + 2 sum |alpha| / h for a
    velocity."""
    x, v, xt, vt = state
    h = options["horizon"] / 2
    alpha = np.abs(result.alpha).sum(axis=1)
    data = max(np.max(np.abs(x - xt)) / h**2, np.max(np.abs(v)) / h,
               0.0 if vt is None else np.max(np.abs(vt)) / h)  # the step's data, control units
    u_tol = tolerance(options["u_min"], options["u_max"], alpha / h**2, data)
    v_tol = tolerance(options["v_min"], options["v_max"], np.abs(v) + 2 * alpha / h, data * h)
    ts = options["control_period"]
    flown_mean = (options["constraint_points"] == "flown" and ts > 0
                  and options["applied_control"] == "sample_mean")
    _, velocity, control = ctl.evaluate(ctl.node_times)
    if flown_mean:
        velocity = velocity[ctl.node_times >= ts]
    start = options["constraint_points"] in ("nodes_and_start", "flown")
    broken = []
    if options["u_softness"] == 0:
        broken += outside(control, options["u_min"], options["u_max"], u_tol,
                          "control at the nodes")
        if start:
            broken += outside(result.control[None, :], options["u_min"], options["u_max"], u_tol,
                              "applied control")
    if options["v_softness"] == 0:
        broken += outside(velocity, options["v_min"], options["v_max"], v_tol,
                          "velocity at the nodes")
        if start and options["control_period"] > 0:
            at_period = ctl.evaluate(options["control_period"])[1][None, :]
            broken += outside(at_period, options["v_min"], options["v_max"], v_tol,
                              "velocity at the end of the control period")
    return broken


# ---- the step: optimal within the hard limits, or a reported failure --------------------------
@examples(300)
@given(problems(), st.data())
def test_a_step_is_optimal_within_its_hard_limits_or_a_reported_failure(problem, data):
    """For finite states, targets, weights and limits of any magnitude, Controller() and step never
    raise. Its iterations are at most the cap, and equal to it for ITERATION_LIMIT. A step is
    either OPTIMAL, with finite control, plan and slack and every hard limit held
    (hard_limit_violations), or a solver failure: alpha and slack NaN, the plan kept, plan_age
    counting the failures since the last plan, and the fallback control -- zero, or the previous
    plan continued (its control k periods on, clamped to [u_min, u_max])."""
    n, q, options = problem
    ctl = Controller(n, q, **options)
    age, plan = 0, None
    for _ in range(data.draw(st.integers(1, 3), label="steps")):
        state = data.draw(states(q), label="state")
        r = ctl.step(*state)
        note(repr(r))
        assert 0 <= r.iterations <= options["max_iterations"]
        if r.status is Status.ITERATION_LIMIT:
            assert r.iterations == options["max_iterations"]
        if r.status is Status.OPTIMAL:
            assert np.isfinite(r.control).all() and np.isfinite(r.alpha).all()
            assert math.isfinite(r.slack)
            assert (r.source, r.plan_age) == ("plan", 0)
            assert hard_limit_violations(ctl, r, options, state) == []
            age, plan = 0, ctl.evaluate(ctl.node_times)
            continue
        assert r.status.is_solver_failure, r.status
        assert np.isnan(r.alpha).all() and math.isnan(r.slack)
        age += 1
        assert r.plan_age == age
        if plan is not None:  # the plan is kept through a failure
            assert all(bits(x) == bits(y) for x, y in zip(plan, ctl.evaluate(ctl.node_times)))
        if r.source == "zero":
            assert bits(r.control) == bits(np.zeros(q))
            continue
        assert r.source == "previous_plan" and options["fallback"] == "previous_plan"
        assert plan is not None
        ts = options["control_period"]
        assert age * ts + ts <= options["horizon"]  # as the library forms it
        if options["applied_control"] == "sample_mean":
            (_, v0, _), (_, v1, _) = ctl.evaluate(age * ts), ctl.evaluate(age * ts + ts)
            expected, scale = (v1 - v0) / ts, (np.abs(v0) + np.abs(v1)) / ts
        else:
            expected = ctl.evaluate(age * ts)[2]
            scale = np.abs(expected)
        clamped = np.clip(expected, options["u_min"], options["u_max"])
        assert np.all(np.abs(r.control - clamped) <= 1e-12 * scale + 1e-300)
        assert np.all(options["u_min"] <= r.control) and np.all(r.control <= options["u_max"])


@st.composite
def feasible_problems(draw):
    """(n, q, options, state) with hard limits that the plan alpha = 0 (u = 0, v = v0 throughout)
    satisfies exactly: u_min <= 0 <= u_max and v_min <= v0 <= v_max on every axis, each bound at
    any distance, at none (inf), or on the point itself (0)."""
    n, q, options = draw(problems(hard=True))
    x, v, xt, vt = draw(states(q))
    options["u_min"] = -draw(vectors(q, GAP))
    options["u_max"] = draw(vectors(q, GAP))
    options["v_min"] = v - draw(vectors(q, GAP))
    options["v_max"] = v + draw(vectors(q, GAP))
    return n, q, options, (x, v, xt, vt)


@examples(200)
@given(feasible_problems())
def test_a_feasible_hard_problem_is_never_reported_infeasible(case):
    """INFEASIBLE claims that the hard limits cannot all hold (mpc3.h: a dual ray was found).
    Where alpha = 0 holds them all, a step may be OPTIMAL or another failure, never INFEASIBLE."""
    n, q, options, state = case
    r = Controller(n, q, **options).step(*state)
    assert r.status is not Status.INFEASIBLE


@st.composite
def soft_problems(draw):
    """(n, q, options) with every limit soft; weights, slack weight and softness of any size
    (FINDING 2, fixed: tiny softness against a tiny control weight was INFEASIBLE)."""
    n, q = draw(st.sampled_from(SIZES))
    options = draw(options_for(q))
    options["u_softness"] = draw(MAGNITUDE)
    options["v_softness"] = draw(MAGNITUDE)
    return n, q, options


@examples(200)
@given(soft_problems(), st.data())
def test_all_soft_limits_are_never_infeasible(problem, data):
    """With every limit soft any plan is feasible with a large enough slack (docs/robustness.md:
    "all limits soft (always feasible): never kInfeasible"): a step is OPTIMAL or another failure,
    never INFEASIBLE -- for states of any magnitude."""
    n, q, options = problem
    ctl = Controller(n, q, **options)
    for _ in range(data.draw(st.integers(1, 2), label="steps")):
        assert ctl.step(*data.draw(states(q), label="state")).status is not Status.INFEASIBLE


@examples(100)
@given(st.data())
def test_a_discrete_step_is_optimal_within_its_hard_limits_or_a_reported_failure(data):
    """The discrete baseline (DiscreteMpc): a step never raises for finite input; it is OPTIMAL
    with every sample's control and the velocity after it within the hard limits (tolerance() with
    the plan's size), or a solver failure with control zero."""
    if not DISCRETE_SIZES:
        pytest.skip("no discrete size (5, 1) compiled")
    p, q = data.draw(st.sampled_from(DISCRETE_SIZES))
    options = data.draw(options_for(q))
    options["fallback"] = "zero"
    mpc = DiscreteMpc(p, q, **options)
    for _ in range(data.draw(st.integers(1, 2))):
        x, v, xt, vt = data.draw(states(q))
        r = mpc.step(x, v, xt, vt)
        if not r.ok:
            assert r.status.is_solver_failure and bits(r.control) == bits(np.zeros(q))
            continue
        u = r.controls.T  # (p, q)
        assert np.isfinite(u).all() and bits(r.control) == bits(u[0])
        dt = options["horizon"] / p
        velocity = v + dt * np.cumsum(u, axis=0)
        data_size = max(np.max(np.abs(x - xt)) / dt**2, np.max(np.abs(v)) / dt,
                        0.0 if vt is None else np.max(np.abs(vt)) / dt)
        plan = np.abs(u).sum(axis=0)
        u_min, u_max, v_min, v_max = (options[k] for k in ("u_min", "u_max", "v_min", "v_max"))
        broken = []
        if options["u_softness"] == 0:
            broken += outside(u, u_min, u_max, tolerance(u_min, u_max, plan, data_size), "control")
        if options["v_softness"] == 0:
            v_tol = tolerance(v_min, v_max, np.abs(v) + dt * plan, data_size * dt)
            broken += outside(velocity, v_min, v_max, v_tol, "velocity")
        assert broken == []


# ---- bad arguments: an exception naming the argument, and nothing changed ----------------------
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
CHASER, OBSTACLE = Polytope.box(0.05), Polytope.box(0.1)
STEP_ARGUMENTS = ("position", "velocity", "target_position", "target_velocity")


@functools.lru_cache(maxsize=None)
def bad_vectors(q, nan_only=False):
    """(value, exception) for an argument of q entries: NaN or +-inf (NaN only, where +-inf means
    "no limit") at any entry, as an array or as a list; a wrong length, 2-D, empty, a string or
    a non-real dtype."""
    def non_finite(args, as_list):
        good, index, bad = args
        good = good.copy()
        good[index] = bad
        return (list(good) if as_list else good), ValueError

    entry = st.tuples(vectors(q, SIGNED), st.integers(0, q - 1),
                      st.just(math.nan) if nan_only else BAD_NUMBER)
    return st.one_of(
        entry.map(lambda a: non_finite(a, False)),
        entry.map(lambda a: non_finite(a, True)),
        st.sampled_from([q + 1, q + 2] + ([q - 1] if q > 1 else [])).map(
            lambda k: (np.ones(k), ValueError)),
        st.just((np.ones((q, 1)), ValueError)),
        st.just((np.ones((1, q, 1)), ValueError)),
        st.just((np.zeros(0), ValueError)),
        st.just((np.ones(q, dtype=complex), TypeError)),
        st.just((np.ones(q, dtype=bool), TypeError)),
        st.just((["1.0"] * q, TypeError)),
        st.just(("1.0", TypeError)),
        st.just(([None] * q, TypeError)),
    )


# (option, its bad value from (options, q), exception); None: a cost that is not strictly convex,
# which the library refuses (MPC3_INVALID_DATA) without naming a field.
BAD_OPTIONS = st.sampled_from([
    ("control_weight", lambda o, q: -1.0, ValueError),
    ("position_weight", lambda o, q: math.nan, ValueError),
    ("velocity_weight", lambda o, q: INF, ValueError),
    ("u_softness", lambda o, q: -1e-9, ValueError),
    ("v_softness", lambda o, q: math.nan, ValueError),
    ("horizon", lambda o, q: 0.0, ValueError),
    ("horizon", lambda o, q: -o["horizon"], ValueError),
    ("horizon", lambda o, q: INF, ValueError),
    ("slack_weight", lambda o, q: 0.0, ValueError),
    ("control_period", lambda o, q: -1.0, ValueError),
    ("control_period", lambda o, q: 2 * o["horizon"], ValueError),  # longer than the horizon
    ("quadrature", lambda o, q: "gauss", ValueError),
    ("units", lambda o, q: 1, TypeError),
    ("max_iterations", lambda o, q: 0, ValueError),
    ("max_iterations", lambda o, q: 2.5, TypeError),
    ("warm_start", lambda o, q: "yes", TypeError),
    ("u_min", lambda o, q: [0.0] * (q + 1), ValueError),
    ("bogus", lambda o, q: 1.0, TypeError),
    (None, lambda o, q: dict(control_weight=0.0, position_weight=0.0, velocity_weight=0.0),
     ValueError),
])
# (name in the message, obstacle_poses, other keywords, exception) of a keep-out step.
BAD_KEEPOUT_STEPS = st.sampled_from([
    ("obstacle_poses[0] position", [([np.nan, 0.0, 0.0], IDENTITY)], {}, ValueError),
    ("obstacle_poses[0] quaternion", [(np.zeros(3), [2.0, 0.0, 0.0, 0.0])], {}, ValueError),
    ("obstacle_poses[0] quaternion", [(np.zeros(3), np.full(4, np.nan))], {}, ValueError),
    ("obstacle_poses", [(np.zeros(3), IDENTITY)] * 2, {}, ValueError),
    ("obstacle_poses[0]", [np.zeros(3)], {}, TypeError),
    ("chaser_attitude", [(np.zeros(3), IDENTITY)], {"chaser_attitude": [1.0, 1.0, 0.0, 0.0]},
     ValueError),
    ("obstacle_paths[0]", [(np.zeros(3), IDENTITY)], {"obstacle_paths": [np.zeros((2, 3))]},
     ValueError),
    ("obstacle_paths", [(np.zeros(3), IDENTITY)], {"obstacle_paths": [None, None]}, ValueError),
])
# (name in the message, set_keepout keywords, exception).
BAD_SET_KEEPOUT = st.sampled_from([
    ("threshold", {"threshold": 0.0}, ValueError),
    ("threshold", {"threshold": math.nan}, ValueError),
    ("softness", {"softness": -1.0}, ValueError),
    ("passes", {"passes": 0}, ValueError),
    ("activation_radius", {"activation_radius": -1.0}, ValueError),
    ("lp_iterations", {"lp_iterations": 0}, ValueError),
    ("obstacles[0]", {"obstacles": ["box"]}, TypeError),
    ("obstacles", {"obstacles": [OBSTACLE] * 64}, ValueError),
    ("chaser", {"chaser": "box"}, TypeError),
])
CALLS = st.sampled_from(["step", "qp", "set_limits", "configure"])
CALLS_WITH_KEEPOUT = st.sampled_from(["step", "qp", "set_limits", "configure", "keep-out step",
                                      "set_keepout"])
LIMIT_NAMES = st.sampled_from(["u_min", "u_max", "v_min", "v_max"])
BAD_LIMITS = st.sampled_from(["bad vector", "min > max", "+inf min or -inf max"])
STEP_NAMES = st.sampled_from(STEP_ARGUMENTS)


@st.composite
def bad_calls(draw, q, options, keepout):
    """(description, call(ctl), exception, name or None): one call with one bad argument."""
    state = draw(states(q, huge=False))
    kind = draw(CALLS_WITH_KEEPOUT if keepout else CALLS)
    if kind in ("step", "qp"):
        name = draw(STEP_NAMES)
        value, exc = draw(bad_vectors(q))
        args = dict(zip(STEP_ARGUMENTS, state))
        args[name] = value
        poses = {"obstacle_poses": [(np.zeros(3), IDENTITY)]} if keepout and kind == "step" else {}
        return f"{kind} {name}={value!r}", lambda c: getattr(c, kind)(**args, **poses), exc, name
    if kind == "set_limits":
        name = draw(LIMIT_NAMES)
        how = draw(BAD_LIMITS)
        if how == "bad vector":
            value, exc = draw(bad_vectors(q, nan_only=True))
            kwargs = {name: value}
        elif how == "min > max":  # both given, crossed on one axis: the message names the min
            size = draw(MAGNITUDE)
            lo, hi = np.full(q, -size), np.full(q, size)
            lo[draw(st.integers(0, q - 1))] = 2 * size
            kwargs = {name[0] + "_min": lo, name[0] + "_max": hi}
            exc, name = ValueError, name[0] + "_min"
        else:
            kwargs = {name: np.full(q, INF if name.endswith("min") else -INF)}
            exc = ValueError
        return f"set_limits({kwargs!r})", lambda c: c.set_limits(**kwargs), exc, name
    if kind == "configure":
        name, make, exc = draw(BAD_OPTIONS)
        value = make(options, q)
        kwargs = value if name is None else {name: value}
        return f"configure({kwargs!r})", lambda c: c.configure(**kwargs), exc, name
    if kind == "keep-out step":
        name, poses, extra, exc = draw(BAD_KEEPOUT_STEPS)
        return (f"keep-out step {name}",
                lambda c: c.step(*state, obstacle_poses=poses, **extra), exc, name)
    name, kwargs, exc = draw(BAD_SET_KEEPOUT)
    arguments = dict(chaser=CHASER, obstacles=[OBSTACLE])
    arguments.update(kwargs)
    return f"set_keepout({kwargs!r})", lambda c: c.set_keepout(**arguments), exc, name


def keepout_rows(ctl):
    """The keep-out rows of the last step, bit for bit."""
    return [(r["obstacle"], r["node"], bits(r["s"]), bits(r["gradient"]))
            for r in ctl.keepout_rows()]


def valid_step(ctl, state, keepout, obstacle):
    """A step, with the obstacle's pose if keep-out is set."""
    if keepout:
        return ctl.step(*state, obstacle_poses=[(obstacle, IDENTITY)])
    return ctl.step(*state)


@examples(300)
@given(problems(), st.data())
def test_a_bad_call_raises_naming_the_argument_and_changes_nothing(problem, data):
    """After any history of steps (failed ones too), a call with one bad argument -- step or qp
    with a non-finite, misshapen or non-real state; set_limits with NaN, min > max, +inf min or
    -inf max; configure with a bad option; a keep-out step with a bad pose, attitude or path;
    set_keepout with a bad option -- raises ValueError or TypeError naming the argument, and
    leaves the controller as it was: a twin that never saw the call has the same options and
    gives bitwise the same next steps and plans."""
    n, q, options = problem
    keepout = q >= 3 and data.draw(st.booleans(), label="keep-out")
    ctl, twin = Controller(n, q, **options), Controller(n, q, **options)
    if keepout:
        for c in (ctl, twin):
            c.set_keepout(CHASER, [OBSTACLE])
    obstacle = data.draw(vectors(3, st.floats(-1.0, 1.0)), label="obstacle") if keepout else None
    for _ in range(data.draw(st.integers(0, 2), label="steps before")):
        state = data.draw(states(q), label="state")
        assert_same_step(valid_step(ctl, state, keepout, obstacle),
                         valid_step(twin, state, keepout, obstacle))
    what, call, exc, name = data.draw(bad_calls(q, options, keepout), label="bad call")
    with pytest.raises(exc) as info:
        call(ctl)
    if name is not None:
        assert names(str(info.value), name), f"{what}: {name!r} not named in {info.value}"
    assert ctl.options == twin.options
    for _ in range(2):
        state = data.draw(states(q), label="state after")
        assert_same_step(valid_step(ctl, state, keepout, obstacle),
                         valid_step(twin, state, keepout, obstacle))
        assert_same_plan(ctl, twin)
        if keepout:
            assert keepout_rows(ctl) == keepout_rows(twin)


# ---- determinism and set_limits ----------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def operations(q):
    """One call on a controller of q axes: a step, set_limits (complete pairs), reset, or
    configure with other options."""
    return st.one_of(
        states(q).map(lambda s: ("step", s)),
        states(q).map(lambda s: ("step", s)),
        st.tuples(limits(q), limits(q)).map(lambda l: ("set_limits", dict(
            u_min=l[0][0], u_max=l[0][1], v_min=l[1][0], v_max=l[1][1]))),
        st.just(("reset", None)),
        options_for(q).map(lambda o: ("configure", o)),
    )


def apply(ctl, operation):
    kind, argument = operation
    if kind == "step":
        return ctl.step(*argument)
    if kind == "set_limits":
        return ctl.set_limits(**argument)
    if kind == "configure":
        return ctl.configure(**argument)
    return ctl.reset()


@examples(150)
@given(problems(), problems(), st.data())
def test_the_same_calls_on_two_new_controllers_give_bitwise_the_same_results(problem, other, data):
    """Two controllers made with the same options and given the same sequence of calls (steps,
    set_limits, reset, configure) give bitwise the same results, plans and QPs, also while a third
    controller (other options, maybe another size) is stepped between their calls: no state is
    shared between controllers or kept from one call to the next outside the object."""
    n, q, options = problem
    a, b = Controller(n, q, **options), Controller(n, q, **options)
    n2, q2, options2 = other
    third = Controller(n2, q2, **options2)
    for operation in data.draw(st.lists(operations(q), min_size=1, max_size=6), label="calls"):
        result_a = apply(a, operation)
        third.step(*data.draw(states(q2), label="third"))
        result_b = apply(b, operation)
        if operation[0] == "step":
            assert_same_step(result_a, result_b)
            assert_same_plan(a, b)
        assert a.options == b.options
    state = data.draw(states(q, huge=False), label="qp state")
    assert_same_qp(a.qp(*state), b.qp(*state))


LIMIT_CHANGES = st.sampled_from(["keep", "both", "min", "max"])


def _beside(kept, gap, free, sign):
    """kept + sign * gap where kept is finite, else free (a new bound on the other side of a kept
    one, at that distance)."""
    with np.errstate(invalid="ignore"):  # inf - inf where kept is infinite, not used
        return np.where(np.isfinite(kept), kept + sign * gap, free)


@st.composite
def new_limits(draw, options, q):
    """set_limits keywords that are valid with the current limits: for each of u and v none
    (kept), both, or one side only (at a distance GAP from the kept side, inclusive)."""
    kwargs = {}
    for kind in ("u", "v"):
        lo, hi = options[f"{kind}_min"], options[f"{kind}_max"]
        how = draw(LIMIT_CHANGES)
        if how == "both":
            kwargs[f"{kind}_min"], kwargs[f"{kind}_max"] = draw(limits(q))
        elif how == "min":
            kwargs[f"{kind}_min"] = _beside(hi, draw(vectors(q, GAP)), draw(vectors(q, SIGNED)), -1)
        elif how == "max":
            kwargs[f"{kind}_max"] = _beside(lo, draw(vectors(q, GAP)), draw(vectors(q, SIGNED)), +1)
    return kwargs


@examples(200)
@given(problems(), st.data())
def test_set_limits_is_a_controller_made_with_those_limits(problem, data):
    """After any history, set_limits (None keeps a limit) leaves the controller with the options
    and the QP of a new controller made with those limits, bitwise; after reset() (set_limits
    keeps the warm start, a new controller has none) its next step solves the same, bitwise. The
    fallback control and plan_age are not compared: they depend on the history's plan."""
    n, q, options = problem
    ctl = Controller(n, q, **options)
    for _ in range(data.draw(st.integers(0, 2), label="steps before")):
        ctl.step(*data.draw(states(q), label="state"))
    kwargs = data.draw(new_limits(options, q), label="set_limits")
    ctl.set_limits(**kwargs)
    fresh = Controller(n, q, **dict(options, **kwargs))
    assert ctl.options == fresh.options
    state = data.draw(states(q), label="state after")
    assert_same_qp(ctl.qp(*state), fresh.qp(*state))
    ctl.reset()
    a, b = ctl.step(*state), fresh.step(*state)
    assert (a.status, a.iterations) == (b.status, b.iterations)
    assert bits(a.alpha) == bits(b.alpha) and bits(a.slack) == bits(b.slack)
    if a.ok:
        assert bits(a.control) == bits(b.control)


# ---- invariances -------------------------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def lattice(q):
    """Three arrays k * 2^e (|k| <= 2^40, integers, one e in -80..40 for all): sums and
    differences of such numbers are exact, so (x + c) - (x_target + c) == x - x_target bit for
    bit."""
    integers = vectors(q, st.integers(-2**40, 2**40).map(float))
    return st.tuples(st.integers(-80, 40), integers, integers, integers).map(
        lambda t: tuple(np.ldexp(k, t[0]) for k in t[1:]))


@examples(150)
@given(problems(), st.data())
def test_a_step_depends_on_position_and_target_only_through_their_difference(problem, data):
    """Without keep-out the problem depends on the position and the target position only through
    x - x_target (the cost of mpc3.h's options, the rows on u and v): moving both by the same c
    (where the difference is the same double) gives bitwise the same steps, plan velocities and
    controls, and QP."""
    n, q, options = problem
    x, xt, c = data.draw(lattice(q), label="position, target, offset")
    _, v, _, vt = data.draw(states(q), label="velocities")
    assert bits((x + c) - (xt + c)) == bits(x - xt)
    here, there = Controller(n, q, **options), Controller(n, q, **options)
    assert_same_qp(here.qp(x, v, xt, vt), there.qp(x + c, v, xt + c, vt))
    for k in range(2):
        a, b = here.step(x, v, xt, vt), there.step(x + c, v, xt + c, vt)
        assert_same_step(a, b)
        if a.ok:
            times = here.node_times
            for p, q_ in zip(here.evaluate(times)[1:], there.evaluate(times)[1:]):
                assert bits(p) == bits(q_)
        v = -0.5 * v  # a second step from another state, warm started


@examples(150)
@given(problems(), st.integers(-100, 100), st.data())
def test_every_length_times_a_power_of_two_scales_the_plan_exactly(problem, e, data):
    """Positions, velocities, targets and limits scaled by 2^e: the QP's linear term and bounds
    scale by 2^e and its Hessian not, so its solution scales by 2^e, exactly (a power of two
    changes no rounding: scaling.hpp, whose scaling of large data relies on it). The steps have
    the same status and iterations, control, alpha and slack times 2^e bit for bit. Kept from
    under- and overflow: no limit of exactly 0 (its row is polished to subnormal values, which do
    not scale exactly) and data below 1e77 (above, the library scales the data itself, by another
    power of two in each problem)."""
    n, q, options = problem
    for name in ("u_min", "u_max", "v_min", "v_max"):  # a bound of 0 moved outwards
        away = data.draw(vectors(q, MAGNITUDE), label=f"{name} instead of 0")
        options[name] = np.where(options[name] == 0, -away if name.endswith("min") else away,
                                 options[name])
    s = math.ldexp(1.0, e)
    scaled = dict(options, **{k: options[k] * s for k in ("u_min", "u_max", "v_min", "v_max")})
    a, b = Controller(n, q, **options), Controller(n, q, **scaled)
    for _ in range(data.draw(st.integers(1, 2), label="steps")):
        x, v, xt, vt = data.draw(states(q, huge=False), label="state")
        vt = np.zeros(q) if vt is None else vt
        ra, rb = a.step(x, v, xt, vt), b.step(x * s, v * s, xt * s, vt * s)
        assert (ra.status, ra.iterations, ra.source, ra.plan_age) == (rb.status, rb.iterations,
                                                                     rb.source, rb.plan_age)
        assert bits(ra.control * s) == bits(rb.control)
        assert bits(ra.alpha * s) == bits(rb.alpha)
        assert bits(ra.slack * s) == bits(rb.slack)


# ---- the dense QP solver -----------------------------------------------------------------------
@st.composite
def feasible_qps(draw):
    """(H, f, A, lo, hi, x0): H = M'M + d I (symmetric positive definite, condition up to about
    1e7), small integer rows A and an integer point x0 times 2^k, so that A x0 is exact, and
    bounds around A x0 at a GAP of 0 (the row active at x0, an equality where both are 0), any,
    or none: x0 holds every row exactly (rounded products would make rows that meet at x0
    inconsistent by an ulp)."""
    nv = draw(st.integers(1, 8))
    rows = draw(st.integers(0, 12))
    unit = st.floats(-1.0, 1.0)
    M = np.array(draw(st.lists(unit, min_size=nv * nv, max_size=nv * nv))).reshape(nv, nv)
    H = M.T @ M + draw(_magnitudes(-6, 0)) * np.eye(nv)
    H = (H + H.T) / 2
    scale = math.ldexp(1.0, draw(st.integers(-20, 20)))
    f = scale * np.array(draw(st.lists(unit, min_size=nv, max_size=nv)))
    A = np.array(draw(st.lists(st.integers(-3, 3), min_size=rows * nv, max_size=rows * nv)),
                 dtype=float).reshape(rows, nv)
    x0 = scale * np.array(draw(st.lists(st.integers(-8, 8), min_size=nv, max_size=nv)), dtype=float)
    centre = A @ x0
    lo = centre - scale * draw(vectors(rows, GAP)) if rows else np.zeros(0)
    hi = centre + scale * draw(vectors(rows, GAP)) if rows else np.zeros(0)
    return H, f, A, lo, hi, x0


@examples(200)
@given(feasible_qps())
def test_a_feasible_dense_qp_is_solved_within_its_bounds_and_kkt_or_failed(qp):
    """QpSolver on a QP that x0 makes feasible: never INFEASIBLE; OPTIMAL with every row within
    its bounds (1e-9 of the row's larger bound plus the rounding of A x at the solution's size),
    H x + f + A' lam = 0 to
    rounding, and each multiplier of the sign of its side (> 0 only at the upper bound, < 0 only
    at the lower, mpc3.h) and zero off its bounds."""
    H, f, A, lo, hi, x0 = qp
    solver = QpSolver(H.shape[0], A.shape[0])
    assert solver.setup(H, A) is Status.OPTIMAL
    r = solver.solve(f, lo, hi)
    assert r.status is not Status.INFEASIBLE
    if not r.ok:
        assert r.status.is_solver_failure
        return
    ax = A @ r.x
    rounding = 64 * np.finfo(float).eps * np.abs(A).sum(axis=1) * np.max(np.abs(r.x), initial=0.0)
    tol = 1e-9 * np.maximum(finite_size(lo), finite_size(hi)) + rounding + 1e-300
    assert np.all(ax >= lo - tol) and np.all(ax <= hi + tol), (ax, lo, hi)
    residual = H @ r.x + f + A.T @ r.lam
    size = np.abs(H) @ np.abs(r.x) + np.abs(f) + np.abs(A.T) @ np.abs(r.lam)
    assert np.all(np.abs(residual) <= 1e-9 * size.max() + 1e-300), residual
    assert np.all((r.lam <= 0) | (ax >= hi - tol)) and np.all((r.lam >= 0) | (ax <= lo + tol))


@st.composite
def bad_qp_calls(draw, nv, rows):
    """(call(solver), exception, name): setup or solve with one bad argument."""
    which = draw(st.sampled_from(["H", "A", "f", "lo", "hi", "lo > hi"] if rows else ["H", "f"]))
    H, A = np.eye(nv), np.ones((rows, nv))
    f, lo, hi = np.zeros(nv), -np.ones(rows), np.ones(rows)
    if which == "H":
        H, exc = draw(st.sampled_from([
            (np.full((nv, nv), np.nan), ValueError), (np.eye(nv + 1), ValueError),
            (-np.eye(nv), ValueError), (np.eye(nv).astype(complex), TypeError)]))
        return lambda s: s.setup(H, A), exc, "H"
    if which == "A":
        A, exc = draw(st.sampled_from([(np.full((rows, nv), INF), ValueError),
                                       (np.ones((rows + 1, nv)), ValueError)]))
        return lambda s: s.setup(H, A), exc, "A"
    if which == "lo > hi":
        i = draw(st.integers(0, rows - 1))
        lo[i], hi[i] = 1.0, -1.0
        return lambda s: s.solve(f, lo, hi), ValueError, "lo"
    value, exc = draw(bad_vectors(nv, False) if which == "f" else bad_vectors(rows, nan_only=True))
    arguments = dict(f=f, lo=lo, hi=hi)
    arguments[which] = value
    return lambda s: s.solve(**arguments), exc, which


@examples(150)
@given(feasible_qps(), st.data())
def test_a_bad_qp_call_raises_naming_the_argument_and_keeps_the_problem(qp, data):
    """After a solve, a setup or solve with one bad argument (NaN, inf where not a bound, a wrong
    shape, a non-real dtype, H not positive definite, lo > hi) raises naming it, and the solver
    keeps its problem and warm start: the next solve equals a twin's that never saw the call,
    bitwise."""
    H, f, A, lo, hi, _ = qp
    nv, rows = H.shape[0], A.shape[0]
    solver, twin = QpSolver(nv, rows), QpSolver(nv, rows)
    for s in (solver, twin):
        s.setup(H, A)
        s.solve(f, lo, hi)
    call, exc, name = data.draw(bad_qp_calls(nv, rows), label="bad call")
    with pytest.raises(exc) as info:
        call(solver)
    assert names(str(info.value), name), info.value
    g = f + data.draw(vectors(nv, st.floats(-1.0, 1.0)), label="new f")
    a, b = solver.solve(g, lo, hi), twin.solve(g, lo, hi)
    assert (a.status, a.iterations) == (b.status, b.iterations)
    assert bits(a.x) == bits(b.x) and bits(a.lam) == bits(b.lam)


# ---- findings: defects the properties found (all four fixed) --------------------------------
def test_finding_1_v0_on_a_velocity_bound_in_tau_units_is_not_infeasible():
    """Fixed by the Farkas test's reach (a residual limits how far out a dual ray proves
    infeasibility). Found by test_a_feasible_hard_problem_is_never_reported_infeasible. The controller may
    only brake (u_max = 0) and the velocity is at its lower limit (v0 = v_min = 0.3): u = 0
    throughout holds every limit exactly, and with units="physical" the step is OPTIMAL. With
    units="tau" it is INFEASIBLE. In tau units the velocity rows' bounds are h v_min and h v0
    times the row scale, formed as fl(fl(h v_min) s) + fl(fl(-h s) v0) (block_qp.hpp, lo_ and
    shift_): for v_min = v0 that is an ulp away from 0 in general, and with the control unable to
    move the velocity the rounded problem is infeasible. Without the brake (u free) or without v0
    on the bound it is solved; 8 of 75 (horizon, v0, period) combinations fail."""
    options = dict(horizon=10.0, u_max=0.0, v_min=0.3)
    assert Controller(3, 1, units="physical", **options).step([1.0], [0.3], [0.0]).ok
    assert Controller(3, 1, units="tau", **options).step([1.0], [0.3], [0.0]).status \
        is not Status.INFEASIBLE
    # the velocity pinned at its limit of 10 and the control at 0: shifted bounds of an ulp,
    # whose size is the limit's, not the ulp's (farkas' reach)
    pinned = dict(horizon=10.0, position_weight=0.0, velocity_weight=0.0, u_min=0.0, u_max=0.0,
                  v_min=10.0, v_max=10.0, units="tau")
    assert Controller(3, 1, **pinned).step([1.0], [10.0], [1.0]).status is not Status.INFEASIBLE


def test_finding_2_soft_limits_with_a_small_softness_are_not_infeasible():
    """Fixed: a Farkas combination with weight on a soft row proves nothing (the shared slack
    relaxes them all). Found by test_all_soft_limits_are_never_infeasible (with weights and softness over
    1e-12 ... 1e12; it now draws them from 1e-3 ... 1e4). A single soft limit, v in [0, 0] with
    softness 1e-6, a control weight of 1e-12: any plan is feasible with slack |v0| / 1e-6, yet
    the step is INFEASIBLE (physical and tau units alike; with softness 1e-3 NUMERICAL_FAILURE,
    with 1 OPTIMAL; with control weight 1 and softness 1e-6 OPTIMAL). Presumably the slack
    column, small against the rows after the transformation by the Cholesky factor of the small
    control weight, is lost in rounding, and the dual ray then "proves" the soft rows infeasible. Both u and v in
    [0, 0] with softness 1e-12 and default weights fail the same way."""
    options = dict(horizon=1.0, control_weight=1e-12, position_weight=0.0, v_min=0.0, v_max=0.0,
                   v_softness=1e-6, control_period=1.0)
    assert Controller(3, 1, **options).step([0.0], [1.0], [0.0]).status is not Status.INFEASIBLE
    both = dict(horizon=1.0, u_min=0.0, u_max=0.0, v_min=0.0, v_max=0.0, u_softness=1e-12,
                v_softness=1e-12)
    assert Controller(3, 1, **both).step([1.0], [1.0], [0.0]).status is not Status.INFEASIBLE


def test_finding_3_a_warm_started_plan_keeps_the_documented_1e_9():
    """Fixed: where only the rounding bound of a row's product separates it from the row's own
    tolerance, the certificate forms the product again, compensated, and that decides. Found by the
    checks of the first property over more random steps (2 of 36,000). docs/robustness.md: "No
    kOptimal plan breaks a hard limit by more than 1e-9 of it at any magnitude". Here the second,
    warm-started step had been certified with 0 iterations (the first step's working set as it
    was) and the control at a node 1.26e-9 of the limit above u_max = -5.98e-10: the rounding
    bound of that row (sqrt(N + 1) times the largest |w_j|) had covered it. The state is huge
    (-3.3e200), so the data are scaled by 2^-667 inside (block_qp.hpp). Now the row enters (2
    iterations) and the plan is within 1.4e-14 of the limit; cold, within 1.3e-14."""
    options = dict(horizon=84.24893396270787, control_weight=6.006271150755757,
                   position_weight=472261754188.4173, velocity_weight=32001127.37858289,
                   u_min=-6.235751831169622e-10, u_max=-5.976553690749325e-10,
                   control_period=52.38379176447013, quadrature="fejer")
    ctl = Controller(8, 1, **options)
    assert ctl.step([-3.5990347264597752e-09], [-6.164656364819056e+200], [0.0]).ok
    r = ctl.step([-3.312691006319063e+200], [-859471406783.7498], [-7.930939103873712e-12])
    assert r.ok
    control = ctl.evaluate(ctl.node_times)[2][:, 0]
    assert np.max(control) - options["u_max"] <= 1e-9 * abs(options["u_min"])
    assert np.min(control) - options["u_min"] >= -1e-9 * abs(options["u_min"])


def test_finding_4_redundant_equality_rows_with_a_zero_bound_are_not_infeasible():
    """Fixed: a dependent equality is infeasible only if the Farkas test proves it. Found by test_a_feasible_dense_qp_is_solved_within_its_bounds_and_kkt_or_failed (with 10
    times its examples). Four equality rows on three variables, the third the difference of the
    second and the fourth, all consistent: x = (1, 1, 1) holds each exactly, and x is the
    minimiser. QpSolver reports INFEASIBLE (0 iterations), in 18 of the 24 orders of the rows,
    for H = I and H = 1e-6 I alike. With x = (1, 2, 3) and the bounds A x (none of them 0) it is
    OPTIMAL: a row whose bounds are 0 has no size, so its tolerance is the rounding alone, and the
    rounding residue of the dependent row seems to be taken for a proof of infeasibility."""
    A = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, -1.0, 2.0], [0.0, 1.0, -1.0]])
    b = np.array([1.0, 0.0, 0.0, 0.0])
    solver = QpSolver(3, 4)
    solver.setup(np.eye(3), A)
    assert solver.solve(np.zeros(3), b, b).status is not Status.INFEASIBLE
