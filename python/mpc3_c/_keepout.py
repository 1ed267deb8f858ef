"""Keep-out geometry: convex polytopes and their minimum common scaling factor (DESIGN.md sec. 4).

A body is the convex polytope ``{y : A y <= b}`` in its own frame, with ``b > 0`` (the body origin,
the scaling centre, strictly inside) and bounded. A pose puts body point ``y`` at ``r + R y``.
The scale factor is the LP in ``x = [p; s]``::

    min s   s.t.   A_i R_i'(p - r_i) <= s b_i,   i = chaser, target

``s > 1``: separated, ``s < 1``: overlapping. See :func:`scale_factor` for the gradients.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Optional, Tuple

import numpy as np

from . import _ffi
from ._options import Status, check_call, to_status
from ._validate import as_bool, as_float_array, as_int, as_numeric_array, as_scalar

#: The face capacity of the library (``MPC3_MAX_FACES``) and the least face count.
MAX_FACES = 32
MIN_FACES = 4
QUATERNION_TOLERANCE = 1e-6  # | |q| - 1 | accepted (then normalised), as in the library
ROTATION_TOLERANCE = 1e-6  # max |R'R - I| accepted, as in the library


def _dbl(ffi: Any, array: np.ndarray) -> Any:
    if array.dtype != np.float64 or not array.flags.c_contiguous:
        raise AssertionError("internal error: a non-float64 or non-contiguous buffer")
    return ffi.from_buffer("double[]", array, require_writable=False)


def _max_faces() -> int:
    ffi, lib = _ffi.load()
    return int(lib.MPC3_MAX_FACES)


class Polytope:
    """A convex polytope ``A y <= b`` in a body frame, checked and stored with unit normals.

    Each row ``(a_j, b_j)`` is divided by ``|a_j|``: the set is unchanged and ``b_j`` is the
    distance of face ``j`` from the origin. The multipliers of :func:`scale_factor` refer to these
    normalised rows, in the given order. 4 to ``MAX_FACES`` (32) faces.
    """

    __slots__ = ("_A", "_b", "_c")

    def __init__(self, A: Any, b: Any) -> None:
        A_arr = as_numeric_array(A, "A")
        if A_arr.ndim != 2 or A_arr.shape[1] != 3:
            raise ValueError(f"A must have shape (faces, 3), got shape {A_arr.shape}")
        faces = A_arr.shape[0]
        limit = _max_faces()
        if not MIN_FACES <= faces <= limit:
            raise ValueError(
                f"A must have {MIN_FACES} to {limit} rows (faces), got {faces}"
            )
        A_arr = as_float_array(A_arr, "A", (faces, 3), shape_text="shape (faces, 3)")
        b_arr = as_float_array(b, "b", (faces,), shape_text=f"shape ({faces},), one per row of A")
        norms = np.linalg.norm(A_arr, axis=1)
        if (norms == 0).any():
            raise ValueError(f"A must have no zero rows, row {int(np.argmax(norms == 0))} is zero")
        if (b_arr <= 0).any():
            j = int(np.argmax(b_arr <= 0))
            raise ValueError(
                f"b must be > 0 (the body origin strictly inside), got {b_arr[j]:g} at index {j}"
            )
        ffi, lib = _ffi.load()
        out = ffi.new("mpc3_polytope*")
        code = lib.mpc3_polytope_from_halfspaces(_dbl(ffi, A_arr), _dbl(ffi, b_arr), faces, out)
        if to_status(code) is Status.INVALID_DATA:
            raise ValueError(
                "A, b: the polytope is unbounded or degenerate (the normals must positively "
                "span R^3)"
            )
        check_call(code, "Polytope")
        self._A = np.frombuffer(ffi.buffer(out.normals), dtype=np.float64)[: 3 * faces]
        self._A = self._A.reshape(faces, 3).copy()
        self._b = np.frombuffer(ffi.buffer(out.offsets), dtype=np.float64)[:faces].copy()
        self._A.setflags(write=False)
        self._b.setflags(write=False)
        self._c = out  # the validated C struct, handed to the library as it is

    @classmethod
    def box(cls, half_extents: Any) -> "Polytope":
        """The box ``|y_i| <= h_i``; faces +x, -x, +y, -y, +z, -z. A scalar gives a cube."""
        h = as_numeric_array(half_extents, "half_extents")
        if h.ndim == 0:
            h = np.full(3, float(h))
        h = as_float_array(h, "half_extents", (3,), shape_text="3 entries (or a scalar)")
        if (h <= 0).any():
            j = int(np.argmax(h <= 0))
            raise ValueError(f"half_extents must be > 0, got {h[j]:g} at index {j}")
        A = np.array(
            [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64
        )
        return cls(A, np.repeat(h, 2))

    @classmethod
    def from_vertices(cls, points: Any, origin: Any = None) -> "Polytope":
        """The convex hull of ``points`` (m x 3) through scipy.spatial.ConvexHull.

        The body origin (the scaling centre) must lie strictly inside the hull; by default the
        points are used as given (so the hull must contain 0). Coplanar hull facets are merged.
        """
        P = as_numeric_array(points, "points")
        if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 4:
            raise ValueError(f"points must have shape (m, 3) with m >= 4, got shape {P.shape}")
        P = as_float_array(P, "points", P.shape)
        if origin is not None:
            o = as_float_array(origin, "origin", (3,), shape_text="3 entries")
            P = np.ascontiguousarray(P - o)
        try:
            from scipy.spatial import ConvexHull  # lazily: scipy is needed only here
            from scipy.spatial import QhullError
        except ImportError as exc:  # pragma: no cover - scipy is installed where tests run
            raise ImportError("Polytope.from_vertices needs scipy (scipy.spatial.ConvexHull)") from exc
        try:
            hull = ConvexHull(P)
        except QhullError as exc:
            raise ValueError(f"points: no 3-D convex hull ({str(exc).splitlines()[0]})") from None
        # hull.equations: n.y + c <= 0 inside, |n| = 1; merge the triangulated coplanar facets.
        A_rows: list = []
        b_rows: list = []
        scale = float(np.max(np.abs(P))) or 1.0
        for n, c in zip(hull.equations[:, :3], -hull.equations[:, 3]):
            if any(np.dot(n, a) > 1 - 1e-12 and abs(c - bb) <= 1e-12 * scale for a, bb in zip(A_rows, b_rows)):
                continue
            A_rows.append(n)
            b_rows.append(c)
        b_arr = np.array(b_rows)
        if (b_arr <= 1e-12 * scale).any():
            raise ValueError("points: the body origin must lie strictly inside their convex hull")
        if len(A_rows) > _max_faces():
            raise ValueError(
                f"points: the hull has {len(A_rows)} faces, more than the {_max_faces()} supported"
            )
        return cls(np.array(A_rows), b_arr)

    @property
    def A(self) -> np.ndarray:
        """Unit normals, (faces, 3), read-only."""
        return self._A

    @property
    def b(self) -> np.ndarray:
        """Offsets (distances of the faces from the origin), (faces,), read-only."""
        return self._b

    @property
    def num_faces(self) -> int:
        return int(self._b.shape[0])

    def _c_struct(self) -> Any:
        """This polytope as a C mpc3_polytope* (the library's own normalised copy)."""
        return self._c

    def contains(self, y: Any, tol: float = 0.0) -> bool:
        """Whether body-frame point y satisfies A y <= b + tol."""
        yv = as_float_array(y, "y", (3,), shape_text="3 entries")
        return bool(np.all(self._A @ yv <= self._b + tol))

    def __reduce__(self) -> Any:  # pickles as its faces (the C struct is rebuilt)
        return (Polytope, (self._A.copy(), self._b.copy()))

    def __repr__(self) -> str:
        return f"Polytope(num_faces={self.num_faces})"


class ScaleFactorResult(NamedTuple):
    """The minimum common scaling factor and its gradients.

    ``s``: s* (NaN unless optimal); ``witness``: p*, world frame; ``grad_r_*``: ds/dr (world
    frame, ``grad_r_target = -grad_r_chaser``); ``grad_phi_*``: ds/dphi for ``R <- R Exp(phi)``,
    phi in that body's frame; ``z_*``: the multipliers of the (normalised) faces; ``flags``:
    ``COINCIDENT`` / ``DUAL_SET`` / ``CONTACT_SET`` bits (see ``mpc3.h``).
    """

    status: Status
    s: float
    witness: np.ndarray
    grad_r_chaser: np.ndarray
    grad_r_target: np.ndarray
    grad_phi_chaser: np.ndarray
    grad_phi_target: np.ndarray
    z_chaser: np.ndarray
    z_target: np.ndarray
    iterations: int
    flags: int

    COINCIDENT = 1
    DUAL_SET = 2
    CONTACT_SET = 4

    @property
    def ok(self) -> bool:
        return self.status is Status.OPTIMAL


def _pose(value: Any, name: str) -> Tuple[np.ndarray, np.ndarray, bool]:
    """(position (3,), quaternion (4,) or rotation (9,), is_quaternion) from a pose argument."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(
            f"{name} must be a pair (position, quaternion w-first) or (position, 3x3 rotation), "
            f"got {type(value).__name__}"
        )
    position = as_float_array(value[0], f"{name} position", (3,), shape_text="3 entries")
    att = as_numeric_array(value[1], f"{name} attitude")
    if att.shape == (4,):
        q = as_float_array(att, f"{name} quaternion", (4,))
        norm = float(np.linalg.norm(q))
        if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
            raise ValueError(
                f"{name} quaternion must have unit norm (within {QUATERNION_TOLERANCE:g}), "
                f"got norm {norm:.17g}"
            )
        return position, q, True
    if att.shape == (3, 3):
        R = as_float_array(att, f"{name} rotation", (3, 3))
        err = float(np.max(np.abs(R.T @ R - np.eye(3))))
        if not err <= ROTATION_TOLERANCE or not np.linalg.det(R) > 0:
            raise ValueError(
                f"{name} rotation must be a proper rotation matrix (orthonormal within "
                f"{ROTATION_TOLERANCE:g}, det > 0), got max |R'R - I| = {err:.3g}, "
                f"det = {np.linalg.det(R):.6g}"
            )
        return position, np.ascontiguousarray(R.reshape(9)), False
    raise ValueError(
        f"{name} attitude must be a quaternion (4,) w-first or a rotation matrix (3, 3), "
        f"got shape {att.shape}"
    )


_F64 = np.dtype(np.float64)


def _quaternion_pose_fast(value: Any) -> Optional[np.ndarray]:
    """The 7 doubles of a (position, quaternion) pair of float64 arrays of shapes (3,) and (4,),
    unchecked (the library checks finiteness and the unit norm); None for anything else."""
    if type(value) not in (tuple, list) or len(value) != 2:
        return None
    position, quaternion = value
    if not (type(position) is np.ndarray and type(quaternion) is np.ndarray and
            position.dtype == _F64 and quaternion.dtype == _F64 and
            position.shape == (3,) and quaternion.shape == (4,)):
        return None
    out = np.empty(7)
    out[:3] = position
    out[3:] = quaternion
    return out


_RESULT_OFFSETS: dict = {}


def _read_result(ffi: Any, out: Any, chaser_faces: int, target_faces: int) -> dict:
    """The arrays of an mpc3_scale_factor_result, read in one pass over its bytes."""
    if not _RESULT_OFFSETS:
        for field in ("p", "dr_c", "dr_t", "dphi_c", "dphi_t", "z_c", "z_t"):
            _RESULT_OFFSETS[field] = ffi.offsetof("mpc3_scale_factor_result", field)
    raw = ffi.buffer(out)
    counts = {"z_c": chaser_faces, "z_t": target_faces}
    return {f: np.frombuffer(raw, np.float64, counts.get(f, 3), off).copy()
            for f, off in _RESULT_OFFSETS.items()}


def scale_factor(chaser: Polytope, pose_c: Any, target: Polytope, pose_t: Any) -> ScaleFactorResult:
    """The minimum common scaling factor s* of two polytopes and its gradients.

    ``pose_c``, ``pose_t``: ``(position, quaternion)`` with a unit Hamilton quaternion (w, x, y, z),
    body to world, or ``(position, R)`` with a 3x3 rotation matrix. With the dual ``z >= 0``::

        ds/dr_c = -R_c A_c' z_c = -ds/dr_t
        ds/dphi_c = (A_c' z_c) x R_c'(p* - r_c)     for R_c <- R_c Exp(phi)

    Solver failures (iteration limit, numerical) are reported in ``status`` (``s`` is then NaN).
    """
    if not isinstance(chaser, Polytope):
        raise TypeError(f"chaser must be a Polytope, got {type(chaser).__name__}")
    if not isinstance(target, Polytope):
        raise TypeError(f"target must be a Polytope, got {type(target).__name__}")
    ffi, lib = _ffi.load()
    out = ffi.new("mpc3_scale_factor_result*")
    pc, pt = _quaternion_pose_fast(pose_c), _quaternion_pose_fast(pose_t)
    if pc is not None and pt is not None:  # the common case: straight to C, which checks
        code = lib.mpc3_scale_factor_polytopes(chaser._c, _dbl(ffi, pc), target._c, _dbl(ffi, pt), out)
        if code != lib.MPC3_INVALID_DATA:
            return _result(ffi, code, out, chaser, target)
    rc, att_c, quat_c = _pose(pose_c, "pose_c")
    rt, att_t, quat_t = _pose(pose_t, "pose_t")
    Ac, bc, At, bt = chaser._A, chaser._b, target._A, target._b
    Ac_p, bc_p = _dbl(ffi, np.ascontiguousarray(Ac)), _dbl(ffi, bc)
    At_p, bt_p = _dbl(ffi, np.ascontiguousarray(At)), _dbl(ffi, bt)
    if quat_c and quat_t:
        pc = np.concatenate([rc, att_c])
        pt = np.concatenate([rt, att_t])
        code = lib.mpc3_scale_factor(
            Ac_p, bc_p, chaser.num_faces, _dbl(ffi, pc), At_p, bt_p, target.num_faces,
            _dbl(ffi, pt), out,
        )
    else:
        Rc = att_c if not quat_c else _rotation(att_c)
        Rt = att_t if not quat_t else _rotation(att_t)
        code = lib.mpc3_scale_factor_rotation(
            Ac_p, bc_p, chaser.num_faces, _dbl(ffi, rc), _dbl(ffi, Rc), At_p, bt_p,
            target.num_faces, _dbl(ffi, rt), _dbl(ffi, Rt), out,
        )
    return _result(ffi, code, out, chaser, target)


def _result(ffi: Any, code: int, out: Any, chaser: Polytope, target: Polytope) -> ScaleFactorResult:
    status = check_call(code, "scale_factor")
    a = _read_result(ffi, out, chaser.num_faces, target.num_faces)
    return ScaleFactorResult(
        status=status,
        s=float(out.s),
        witness=a["p"],
        grad_r_chaser=a["dr_c"],
        grad_r_target=a["dr_t"],
        grad_phi_chaser=a["dphi_c"],
        grad_phi_target=a["dphi_t"],
        z_chaser=a["z_c"],
        z_target=a["z_t"],
        iterations=int(out.iterations),
        flags=int(out.flags),
    )


def _rotation(q: np.ndarray) -> np.ndarray:
    """Row-major 3x3 (flattened) rotation of a unit quaternion (w, x, y, z), as the library."""
    w, x, y, z = q / np.linalg.norm(q)
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return np.ascontiguousarray(R.reshape(9))


def unit_quaternion(value: Any, name: str) -> np.ndarray:
    """A unit quaternion (w, x, y, z) as float64 (4,), within QUATERNION_TOLERANCE of unit norm."""
    q = as_float_array(value, name, (4,), shape_text="4 entries (w, x, y, z)")
    norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise ValueError(
            f"{name} must have unit norm (within {QUATERNION_TOLERANCE:g}), got norm {norm:.17g}"
        )
    return np.ascontiguousarray(q)


def quaternion_pose(value: Any, name: str) -> np.ndarray:
    """(position, quaternion w-first) as the 7 doubles of the C API."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(
            f"{name} must be a pair (position, quaternion w-first), got {type(value).__name__}"
        )
    position = as_float_array(value[0], f"{name} position", (3,), shape_text="3 entries")
    return np.concatenate([position, unit_quaternion(value[1], f"{name} quaternion")])


def keepout_c_options(**kw: Any) -> Any:
    """Checked mpc3_keepout_options (the argument names of Controller.set_keepout)."""
    ffi, _ = _ffi.load()
    o = ffi.new("mpc3_keepout_options*")
    o.enabled = 1 if as_bool(kw["enabled"], "enabled") else 0
    o.threshold = as_scalar(kw["threshold"], "threshold", minimum=0.0, strict_minimum=True)
    o.activation_radius = as_scalar(kw["activation_radius"], "activation_radius", allow_inf=True,
                                    minimum=0.0)
    o.softness = as_scalar(kw["softness"], "softness", minimum=0.0)
    o.passes = as_int(kw["passes"], "passes", minimum=1)
    o.from_previous_plan = 1 if as_bool(kw["from_previous_plan"], "from_previous_plan") else 0
    o.lp_iterations = as_int(kw["lp_iterations"], "lp_iterations", minimum=1)
    return o
