"""Bodies, ports and the camera cone.

Conventions: quaternions are (w, x, y, z), Hamilton, body to world, as in ``mpc3_c``; scipy's
``Rotation`` (built with ``scalar_first=True``) does the attitude algebra outside the integrator's
inner loop, where two small numpy functions (``matrix``, ``multiply``) keep the per-substep cost low.

The chaser's body frame: origin at the centre of mass, docking port at the centre of the +x face,
camera at the port looking along +x. A target port sits at the centre of one target face; its
docking axis is the face's outward normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .. import Polytope
from .scenario import Scenario

FACE_NORMALS = {
    "+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0),
}
BORESIGHT = np.array([1.0, 0.0, 0.0])  # camera axis and docking axis of the chaser, body frame


def matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of quaternions (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def rotation(q: np.ndarray) -> Rotation:
    return Rotation.from_quat(q, scalar_first=True)


def quaternion(r: Rotation) -> np.ndarray:
    """(w, x, y, z) with w >= 0, so that equal attitudes give equal quaternions."""
    q = r.as_quat(scalar_first=True)
    return -q if q[0] < 0 else q


def attitude_error(q: np.ndarray, q_ref: np.ndarray) -> float:
    """The angle [rad] of the rotation between two attitudes (numpy: it runs every substep)."""
    e = multiply(np.array([q_ref[0], -q_ref[1], -q_ref[2], -q_ref[3]]), q)
    return 2.0 * math.atan2(float(np.linalg.norm(e[1:])), abs(float(e[0])))


def box_about(half_extents: np.ndarray, centre: np.ndarray) -> Polytope:
    """The box |y_i| <= h_i expressed about an interior point ``centre`` (the scaling origin)."""
    h, c = np.asarray(half_extents, float), np.asarray(centre, float)
    return Polytope(np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float),
                    np.array([h[0] - c[0], h[0] + c[0], h[1] - c[1], h[1] + c[1], h[2] - c[2], h[2] + c[2]]))


def circumradius(p: Polytope) -> float:
    """Distance of the farthest vertex from the body origin (boxes: the corners)."""
    b = p.b  # the boxes here have faces +x, -x, +y, -y, +z, -z
    return float(math.sqrt(max(b[0], b[1]) ** 2 + max(b[2], b[3]) ** 2 + max(b[4], b[5]) ** 2))


@dataclass(frozen=True)
class Port:
    """A target docking port and the chaser poses that go with it."""

    face: str
    position: np.ndarray  # port point on the target face, world
    axis: np.ndarray  # outward face normal = docking axis, world
    attitude: np.ndarray  # the chaser's docked attitude (w, x, y, z)
    reach: float  # chaser port to centre of mass along the chaser's axis [m]

    def com_at(self, gap: float) -> np.ndarray:
        """The docked-attitude centre of mass with the ports ``gap`` apart along the axis."""
        return self.position + self.axis * (gap + self.reach)


class Geometry:
    """What a scenario's bodies mean in space: polytopes, radii, ports, camera."""

    def __init__(self, scenario: Scenario) -> None:
        c, t = scenario.chaser, scenario.target
        self.chaser_half = np.array(c.half_extents)
        self.sensor_offset = np.array(c.sensor_offset)
        self.port_body = np.array([c.half_extents[0], 0.0, 0.0])
        self.fov_half_angle = math.radians(c.fov_half_angle_deg)
        # The keep-out and the metrics scale the chaser about the sensor point: the MPC's position.
        self.chaser = box_about(self.chaser_half, self.sensor_offset)
        self.chaser_radius = circumradius(self.chaser)
        self.target = Polytope.box(np.array(t.half_extents))
        self.target_radius = circumradius(self.target)
        self.target_position = np.array(t.position)
        self.target_attitude = np.array(t.attitude)
        self.target_matrix = matrix(self.target_attitude)
        self.ports = {a.port: self._port(a.port, np.array(t.half_extents)) for a in scenario.agents}

    def _port(self, face: str, half: np.ndarray) -> Port:
        local = np.array(FACE_NORMALS[face])
        axis = self.target_matrix @ local
        position = self.target_position + self.target_matrix @ (local * half)
        # Docked: the chaser's +x (port, camera) looks down the axis, its +z along the target's z
        # (x for the +-z faces), so the roll is fixed too.
        up_local = np.array([1.0, 0.0, 0.0]) if face in ("+z", "-z") else np.array([0.0, 0.0, 1.0])
        ex, ez = -axis, self.target_matrix @ up_local
        attitude = quaternion(Rotation.from_matrix(np.column_stack([ex, np.cross(ez, ex), ez])))
        return Port(face, position, axis, attitude, float(self.port_body[0]))

    # ---- points of the chaser --------------------------------------------------------------
    def sensor_goal(self, com: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Where the sensor point is when the centre of mass is at ``com`` with attitude ``q``."""
        return com + matrix(q) @ self.sensor_offset

    def chaser_port(self, com: np.ndarray, R: np.ndarray) -> np.ndarray:
        return com + R @ self.port_body

    # ---- camera -------------------------------------------------------------------------
    def line_of_sight_angle(self, com: np.ndarray, R: np.ndarray, point: np.ndarray) -> float:
        """Angle [rad] between the boresight and the line from the camera to ``point``."""
        los = point - self.chaser_port(com, R)
        distance = float(np.linalg.norm(los))
        if distance == 0.0:
            return 0.0
        cosine = float(np.dot(R @ BORESIGHT, los)) / distance
        return math.acos(max(-1.0, min(1.0, cosine)))

    def in_fov(self, com: np.ndarray, R: np.ndarray, point: np.ndarray, fraction: float = 1.0) -> bool:
        """Whether ``point`` lies inside the camera cone of half-angle ``fraction`` x the FOV's."""
        return self.line_of_sight_angle(com, R, point) < fraction * self.fov_half_angle

    def pointing_attitude(self, com: np.ndarray, port: Port) -> np.ndarray:
        """The attitude whose boresight points from the camera at the port, with the docked roll
        (the smallest rotation away from the docked attitude that does it)."""
        # The camera sits on the boresight through the centre of mass, so pointing the boresight
        # from the centre of mass at the port points it from the camera too, whatever the turn.
        los = port.position - com
        if np.linalg.norm(los) == 0.0:
            return port.attitude
        turn, _ = Rotation.align_vectors([los], [matrix(port.attitude) @ BORESIGHT])
        return quaternion(turn * rotation(port.attitude))

    def port_errors(self, port: Port, com: np.ndarray, v: np.ndarray, q: np.ndarray,
                    omega: np.ndarray) -> dict:
        """Axial gap, lateral offset and closing speed of the chaser port at the target port,
        and the attitude error to the docked attitude."""
        R = matrix(q)
        rel = self.chaser_port(com, R) - port.position
        gap = float(rel @ port.axis)
        port_velocity = v + R @ np.cross(omega, self.port_body)
        return {
            "gap": gap,
            "lateral": float(np.linalg.norm(rel - gap * port.axis)),
            "speed": float(np.linalg.norm(port_velocity)),
            "attitude_deg": math.degrees(attitude_error(q, port.attitude)),
        }
