"""The keep-out scale factor through the C API and Python (mpc3_c.Polytope, mpc3_c.scale_factor):
s* against scipy's linprog (HiGHS) on random pose pairs of random polytopes, the gradients against
central finite differences, the degenerate cases, and argument checks (ValueError / TypeError
naming the argument, MPC3_INVALID_DATA / MPC3_NULL_ARGUMENT from C)."""

from __future__ import annotations

import math

import mpc3_c
import numpy as np
import pytest
from mpc3_c import Polytope, ScaleFactorResult, Status, _ffi, scale_factor

linprog = pytest.importorskip("scipy.optimize").linprog
ConvexHull = pytest.importorskip("scipy.spatial").ConvexHull

NUM_PAIRS = 2400  # >= 2,000 random pose pairs
S_TOL = 1e-9  # |s - s_linprog| (s is O(1) here: see _random_pair)
FD_TOL = 1e-6  # relative error of the gradients against central differences


# ---- random bodies and poses --------------------------------------------------------------------
def _unit(rng, n):
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _random_body(rng, kind):
    """(Polytope, raw A, raw b, a size) of one of: cube, box, random normals, hull of points."""
    while True:
        if kind == "cube":
            h = rng.uniform(0.2, 1.5)
            A = np.vstack([np.eye(3), -np.eye(3)])
            b = np.full(6, h)
            size = h
        elif kind == "box":
            h = rng.uniform(0.1, 1.5, 3)
            A = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
            b = np.repeat(h, 2)
            size = float(h.max())
        elif kind == "normals":  # 8-20 random half-spaces; unnormalised rows on purpose
            m = int(rng.integers(8, 21))
            A = _unit(rng, m) * rng.uniform(0.5, 3.0, (m, 1))
            b = rng.uniform(0.3, 1.5, m) * np.linalg.norm(A, axis=1)
            size = 1.5
        else:  # the hull of random points around the origin, 8-20 faces
            m = int(rng.integers(6, 12))
            P = _unit(rng, m) * rng.uniform(0.4, 1.5, (m, 1))
            try:
                body = Polytope.from_vertices(P)
            except ValueError:
                continue
            if not 8 <= body.num_faces <= 20:
                continue
            return body, body.A.copy(), body.b.copy(), float(np.linalg.norm(P, axis=1).max())
        try:
            return Polytope(A, b), A, b, size
        except ValueError:  # unbounded random normals: draw again
            continue


def _random_quaternion(rng):
    q = rng.standard_normal(4)
    return q / np.linalg.norm(q)


def _rot(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _exp(phi):
    """SO(3) exponential (Rodrigues)."""
    t = np.linalg.norm(phi)
    K = np.array([[0, -phi[2], phi[1]], [phi[2], 0, -phi[0]], [-phi[1], phi[0], 0]])
    if t < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + math.sin(t) / t * K + (1 - math.cos(t)) / t**2 * K @ K


KINDS = ("cube", "box", "normals", "hull")


def _random_pair(rng):
    """Two bodies and poses at a random distance: about half separated, half overlapping."""
    kc, kt = KINDS[rng.integers(4)], KINDS[rng.integers(4)]
    chaser, Ac, bc, size_c = _random_body(rng, kc)
    target, At, bt, size_t = _random_body(rng, kt)
    rc = rng.uniform(-5, 5, 3)
    rt = rc + _unit(rng, 1)[0] * rng.uniform(0.05, 2.5) * (size_c + size_t)
    qc, qt = _random_quaternion(rng), _random_quaternion(rng)
    return (chaser, Ac, bc, rc, qc), (target, At, bt, rt, qt), (kc, kt)


def _linprog_s(Ac, bc, rc, Rc, At, bt, rt, Rt):
    """min s s.t. A_i R_i'(p - r_i) <= s b_i in x = [p; s], with the raw (unnormalised) rows."""
    G = []
    h = []
    for A, b, r, R in ((Ac, bc, rc, Rc), (At, bt, rt, Rt)):
        N = A @ R.T
        G.append(np.hstack([N, -b[:, None]]))
        h.append(N @ r)
    res = linprog(
        c=[0, 0, 0, 1],
        A_ub=np.vstack(G),
        b_ub=np.concatenate(h),
        bounds=[(None, None)] * 4,
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    assert res.status == 0, res.message
    return float(res.x[3])


# ---- s* against linprog --------------------------------------------------------------------------
def test_scale_factor_matches_linprog():
    rng = np.random.default_rng(20240603)
    worst = 0.0
    separated = overlapping = 0
    kinds = set()
    for i in range(NUM_PAIRS):
        (chaser, Ac, bc, rc, qc), (target, At, bt, rt, qt), kk = _random_pair(rng)
        kinds.add(kk)
        Rc, Rt = _rot(qc), _rot(qt)
        # Alternate the quaternion and the rotation-matrix entry points.
        pose_c = (rc, qc) if i % 2 == 0 else (rc, Rc)
        pose_t = (rt, qt) if i % 3 != 0 else (rt, Rt)
        r = scale_factor(chaser, pose_c, target, pose_t)
        assert r.status is Status.OPTIMAL, (i, r)
        s_ref = _linprog_s(Ac, bc, rc, Rc, At, bt, rt, Rt)
        err = abs(r.s - s_ref)
        worst = max(worst, err)
        assert err <= S_TOL, (i, kk, r.s, s_ref)
        separated += r.s > 1
        overlapping += r.s < 1
        # The witness is feasible at s*, and z is a dual certificate.
        p = r.witness
        assert np.all(chaser.A @ Rc.T @ (p - rc) <= r.s * chaser.b + 1e-9)
        assert np.all(target.A @ Rt.T @ (p - rt) <= r.s * target.b + 1e-9)
        assert np.all(r.z_chaser >= -1e-12) and np.all(r.z_target >= -1e-12)
        assert abs(r.z_chaser @ chaser.b + r.z_target @ target.b - 1) <= 1e-9
        np.testing.assert_allclose(Rc @ chaser.A.T @ r.z_chaser, -Rt @ target.A.T @ r.z_target,
                                   atol=1e-9)
        np.testing.assert_allclose(r.grad_r_chaser, -r.grad_r_target, atol=0)
    print(f"\nscale factor vs linprog: {NUM_PAIRS} pairs, {separated} separated, "
          f"{overlapping} overlapping, worst |s - s_linprog| = {worst:.3g}")
    assert separated >= NUM_PAIRS // 4 and overlapping >= NUM_PAIRS // 4
    assert len(kinds) == 16  # every combination of body kinds occurred


# ---- gradients against central differences --------------------------------------------------------
def _support(r):
    zc, zt = r.z_chaser, r.z_target
    m = max(zc.max(initial=0), zt.max(initial=0))
    return (tuple(np.flatnonzero(zc > 1e-7 * m)), tuple(np.flatnonzero(zt > 1e-7 * m)))


def test_gradients_match_central_differences():
    rng = np.random.default_rng(7)
    h = 1e-6
    checked = skipped = 0
    worst_r = worst_phi = 0.0
    for _ in range(150):
        (chaser, _, _, rc, qc), (target, _, _, rt, qt), _ = _random_pair(rng)
        Rc, Rt = _rot(qc), _rot(qt)
        base = scale_factor(chaser, (rc, Rc), target, (rt, Rt))
        assert base.ok
        if base.flags:  # a degenerate point (tested separately)
            skipped += 1
            continue
        sup = _support(base)

        def s_at(drc=np.zeros(3), drt=np.zeros(3), phic=np.zeros(3), phit=np.zeros(3)):
            r = scale_factor(chaser, (rc + drc, Rc @ _exp(phic)), target, (rt + drt, Rt @ _exp(phit)))
            assert r.ok
            return r

        grads = {"drc": base.grad_r_chaser, "drt": base.grad_r_target,
                 "phic": base.grad_phi_chaser, "phit": base.grad_phi_target}
        fd = {}
        switch = False
        for name in grads:
            col = np.zeros(3)
            for k in range(3):
                e = np.zeros(3)
                e[k] = h
                rp, rm = s_at(**{name: e}), s_at(**{name: -e})
                if _support(rp) != sup or _support(rm) != sup:
                    switch = True  # the difference straddles a facet switch
                col[k] = (rp.s - rm.s) / (2 * h)
            fd[name] = col
        if switch:
            skipped += 1
            continue
        checked += 1
        for name, g in grads.items():
            scale = max(np.linalg.norm(fd[name]), np.linalg.norm(base.grad_r_chaser) * 1e-3)
            rel = np.linalg.norm(g - fd[name]) / scale
            if name.startswith("dr"):
                worst_r = max(worst_r, rel)
            else:
                worst_phi = max(worst_phi, rel)
            assert rel <= FD_TOL, (name, g, fd[name])
    print(f"\ngradients vs central differences: {checked} pairs checked ({skipped} skipped at "
          f"facet switches or degenerate points), worst relative error ds/dr {worst_r:.3g}, "
          f"ds/dphi {worst_phi:.3g}")
    assert checked >= 100


# ---- degenerate cases ------------------------------------------------------------------------
def test_coincident_origins():
    c, t = Polytope.box(1.0), Polytope.box([0.5, 1, 2])
    r = scale_factor(c, ([1, 2, 3], [1, 0, 0, 0]), t, ([1, 2, 3], _rot(_random_quaternion(np.random.default_rng(1)))))
    assert r.ok and r.s == 0 and r.flags & ScaleFactorResult.COINCIDENT
    assert not r.grad_r_chaser.any() and not r.grad_phi_chaser.any()


def test_parallel_faces_contact_set_centre():
    # Two aligned cubes side by side: the contact set is a square, p* its centre, ds/dphi symmetric.
    c, t = Polytope.box(1.0), Polytope.box(1.0)
    r = scale_factor(c, ([0, 0, 0], [1, 0, 0, 0]), t, ([3, 0.5, 0], [1, 0, 0, 0]))
    assert r.ok and r.flags & ScaleFactorResult.CONTACT_SET
    assert abs(r.s - 1.5) <= 1e-12
    np.testing.assert_allclose(r.grad_r_chaser, [-0.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(r.witness, [1.5, 0.25, 0], atol=1e-9)


def test_edge_of_minkowski_difference_averages_gradients():
    # The centre line along the diagonal of two aligned cubes in the x-y plane: the average of the
    # two facets' gradients, which is also the central difference.
    c, t = Polytope.box(1.0), Polytope.box(1.0)
    pose = ([0, 0, 0], [1, 0, 0, 0])
    r = scale_factor(c, pose, t, ([3, 3, 0], [1, 0, 0, 0]))
    assert r.ok and r.flags & ScaleFactorResult.DUAL_SET
    assert abs(r.s - 1.5) <= 1e-12
    np.testing.assert_allclose(r.grad_r_chaser, [-0.25, -0.25, 0], atol=1e-12)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        sp = scale_factor(c, (e, [1, 0, 0, 0]), t, ([3, 3, 0], [1, 0, 0, 0])).s
        sm = scale_factor(c, (-e, [1, 0, 0, 0]), t, ([3, 3, 0], [1, 0, 0, 0])).s
        assert abs((sp - sm) / (2 * h) - r.grad_r_chaser[k]) <= 1e-8


def test_quaternion_and_rotation_entry_points_agree():
    rng = np.random.default_rng(3)
    (c, _, _, rc, qc), (t, _, _, rt, qt), _ = _random_pair(rng)
    a = scale_factor(c, (rc, qc), t, (rt, qt))
    b = scale_factor(c, (rc, _rot(qc)), t, (rt, _rot(qt)))
    assert abs(a.s - b.s) <= 1e-14 * max(1, a.s)
    np.testing.assert_allclose(a.grad_phi_chaser, b.grad_phi_chaser, rtol=1e-9, atol=1e-13)


# ---- polytopes -------------------------------------------------------------------------------
def test_polytope_normalises_rows():
    p = Polytope([[2, 0, 0], [-1, 0, 0], [0, 3, 0], [0, -1, 0], [0, 0, 1], [0, 0, -4]],
                 [2, 1, 3, 1, 1, 4])
    np.testing.assert_allclose(np.linalg.norm(p.A, axis=1), 1)
    np.testing.assert_allclose(p.b, 1)
    assert p.num_faces == 6 and not p.A.flags.writeable


def test_from_vertices_cube_merges_facets():
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-2, 2) for z in (-0.5, 0.5)], float)
    p = Polytope.from_vertices(corners)
    assert p.num_faces == 6
    assert sorted(np.round(p.b, 12)) == [0.5, 0.5, 1, 1, 2, 2]
    q = Polytope.from_vertices(corners + 10, origin=[10, 10, 10])
    np.testing.assert_allclose(sorted(q.b), sorted(p.b), atol=1e-12)


# ---- argument checks ------------------------------------------------------------------------------
CUBE_A = np.vstack([np.eye(3), -np.eye(3)])
CUBE_B = np.ones(6)
POSE = ([0, 0, 0], [1, 0, 0, 0])


@pytest.mark.parametrize(
    "A, b, exc, name",
    [
        (CUBE_A[:3], CUBE_B[:3], ValueError, "A"),  # too few faces
        (np.vstack([CUBE_A] * 6), np.ones(36), ValueError, "A"),  # too many faces
        (CUBE_A[:, :2], CUBE_B, ValueError, "A"),
        (np.where(np.eye(6, 3) == 1, np.nan, CUBE_A), CUBE_B, ValueError, "A"),
        (CUBE_A, np.ones(5), ValueError, "b"),
        (CUBE_A, [1, 1, 1, 1, 1, np.inf], ValueError, "b"),
        (CUBE_A, [1, 1, 1, 0, 1, 1], ValueError, "b"),
        (CUBE_A, [1, 1, 1, -1, 1, 1], ValueError, "b"),
        (np.vstack([CUBE_A[:5], [0, 0, 0]]), CUBE_B, ValueError, "A"),
        (CUBE_A[:5], CUBE_B[:5], ValueError, "A"),  # open towards -z: unbounded
        (np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0.0]]), np.ones(4), ValueError, "A"),
        ("abc", CUBE_B, TypeError, "A"),
        (CUBE_A.astype(complex), CUBE_B, TypeError, "A"),
        (CUBE_A, ["x"] * 6, TypeError, "b"),
    ],
)
def test_polytope_rejects(A, b, exc, name):
    with pytest.raises(exc, match=rf"^{name}\b"):
        Polytope(A, b)


def test_box_and_vertices_reject():
    with pytest.raises(ValueError, match=r"^half_extents\b"):
        Polytope.box([1, 0, 1])
    with pytest.raises(ValueError, match=r"^half_extents\b"):
        Polytope.box([1, 1])
    with pytest.raises(ValueError, match=r"^half_extents\b"):
        Polytope.box(np.nan)
    with pytest.raises(ValueError, match=r"^points\b"):
        Polytope.from_vertices(np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"^points\b"):  # origin outside the hull
        Polytope.from_vertices(np.array([[x, y, z] for x in (1, 2) for y in (1, 2) for z in (1, 2)], float))
    with pytest.raises(ValueError, match=r"^points\b"):  # flat: no 3-D hull
        Polytope.from_vertices([[1, 0, 0], [0, 1, 0], [-1, -1, 0], [1, 1, 0]])
    with pytest.raises(ValueError, match=r"^points\b"):  # too many faces
        rng = np.random.default_rng(0)
        Polytope.from_vertices(_unit(rng, 200))


@pytest.mark.parametrize(
    "pose, exc",
    [
        (([0, 0, 0], [1, 0, 0, 0.01]), ValueError),  # not a unit quaternion
        (([0, 0, 0], [0, 0, 0, 0]), ValueError),
        (([0, 0, np.nan], [1, 0, 0, 0]), ValueError),
        (([0, 0], [1, 0, 0, 0]), ValueError),
        (([0, 0, 0], [1, 0, np.inf, 0]), ValueError),
        (([0, 0, 0], [1, 0, 0]), ValueError),
        (([0, 0, 0], 2 * np.eye(3)), ValueError),  # not orthonormal
        (([0, 0, 0], np.diag([1.0, 1, -1])), ValueError),  # a reflection
        (([0, 0, 0], np.eye(4)), ValueError),
        (np.zeros(7), TypeError),
        ("pose", TypeError),
        (([0, 0, 0],), TypeError),
        ((["a", 0, 0], [1, 0, 0, 0]), TypeError),
    ],
)
@pytest.mark.parametrize("which", ["pose_c", "pose_t"])
def test_scale_factor_rejects_poses(pose, exc, which):
    c = Polytope.box(1.0)
    args = dict(pose_c=POSE, pose_t=([3, 0, 0], [1, 0, 0, 0]))
    args[which] = pose
    with pytest.raises(exc, match=rf"^{which}\b"):
        scale_factor(c, args["pose_c"], c, args["pose_t"])


def test_scale_factor_rejects_bodies():
    c = Polytope.box(1.0)
    with pytest.raises(TypeError, match=r"^chaser\b"):
        scale_factor((CUBE_A, CUBE_B), POSE, c, POSE)
    with pytest.raises(TypeError, match=r"^target\b"):
        scale_factor(c, POSE, None, POSE)


# ---- the C functions directly ---------------------------------------------------------------
def _c_call(A_c, b_c, n_c, pose_c, A_t, b_t, n_t, pose_t, out):
    ffi, lib = _ffi.load()

    def ptr(a):
        if a is None:
            return ffi.NULL
        return ffi.from_buffer("double[]", np.ascontiguousarray(a, dtype=np.float64))

    return lib.mpc3_scale_factor(ptr(A_c), ptr(b_c), n_c, ptr(pose_c), ptr(A_t), ptr(b_t), n_t,
                                 ptr(pose_t), out)


def test_c_api_status_codes():
    ffi, lib = _ffi.load()
    assert lib.MPC3_MAX_FACES == mpc3_c._keepout.MAX_FACES
    out = ffi.new("mpc3_scale_factor_result*")
    out.s = -7.0
    pose = np.array([0, 0, 0, 1, 0, 0, 0.0])
    far = np.array([3, 0, 0, 1, 0, 0, 0.0])
    good = (CUBE_A, CUBE_B, 6, pose, CUBE_A, CUBE_B, 6, far)
    assert _c_call(*good, out) == lib.MPC3_OPTIMAL and abs(out.s - 1.5) <= 1e-15 and out.status == 0
    out.s = -7.0
    bad = [
        (CUBE_A, CUBE_B, 3, pose, CUBE_A, CUBE_B, 6, far),  # faces out of range
        (CUBE_A, CUBE_B, 6, pose, CUBE_A, CUBE_B, 33, far),
        (CUBE_A, [1, 1, 1, 1, 1, 0], 6, pose, CUBE_A, CUBE_B, 6, far),  # b <= 0
        (CUBE_A, CUBE_B, 6, pose, CUBE_A, [1, 1, np.nan, 1, 1, 1], 6, far),  # NaN
        (CUBE_A, CUBE_B, 5, pose, CUBE_A, CUBE_B, 6, far),  # unbounded (no -z face)
        (CUBE_A, CUBE_B, 6, [0, 0, 0, 1, 0, 0, 0.01], CUBE_A, CUBE_B, 6, far),  # |q| != 1
        (CUBE_A, CUBE_B, 6, pose, CUBE_A, CUBE_B, 6, [np.inf, 0, 0, 1, 0, 0, 0]),
    ]
    for args in bad:
        assert _c_call(*args, out) == lib.MPC3_INVALID_DATA, args
        assert out.s == -7.0  # nothing changed
    for i in (0, 1, 3, 4, 5, 7):
        args = list(good)
        args[i] = None
        assert _c_call(*args, out) == lib.MPC3_NULL_ARGUMENT
    assert _c_call(*good, ffi.NULL) == lib.MPC3_NULL_ARGUMENT
    # The polytope helpers and the validated-polytope entry point.
    poly = ffi.new("mpc3_polytope*")
    assert lib.mpc3_polytope_box(ffi.from_buffer("double[]", np.array([1.0, 2, 3])), poly) == 0
    assert poly.num_faces == 6 and list(poly.offsets)[:6] == [1, 1, 2, 2, 3, 3]
    assert lib.mpc3_polytope_box(ffi.from_buffer("double[]", np.array([1.0, -2, 3])), poly) == \
        lib.MPC3_INVALID_DATA
    assert poly.offsets[2] == 2  # unchanged
    assert lib.mpc3_polytope_box(ffi.NULL, poly) == lib.MPC3_NULL_ARGUMENT
    pc = ffi.from_buffer("double[]", pose)
    pt = ffi.from_buffer("double[]", far)
    assert lib.mpc3_scale_factor_polytopes(poly, pc, poly, pt, out) == 0
    assert abs(out.s - 1.5) <= 1e-15
    assert lib.mpc3_scale_factor_polytopes(poly, pc, ffi.NULL, pt, out) == lib.MPC3_NULL_ARGUMENT
    rot = ffi.from_buffer("double[]", np.diag([1.0, 1, -1]).ravel())
    eye = ffi.from_buffer("double[]", np.eye(3).ravel())
    p0 = ffi.from_buffer("double[]", np.zeros(3))
    p1 = ffi.from_buffer("double[]", np.array([3.0, 0, 0]))
    A = ffi.from_buffer("double[]", CUBE_A.ravel())
    b = ffi.from_buffer("double[]", CUBE_B)
    assert lib.mpc3_scale_factor_rotation(A, b, 6, p0, eye, A, b, 6, p1, eye, out) == 0
    assert lib.mpc3_scale_factor_rotation(A, b, 6, p0, rot, A, b, 6, p1, eye, out) == \
        lib.MPC3_INVALID_DATA
    assert lib.mpc3_scale_factor_rotation(A, b, 6, p0, ffi.NULL, A, b, 6, p1, eye, out) == \
        lib.MPC3_NULL_ARGUMENT
