"""The true plant: a 6-DoF rigid body with body-fixed thrusters, an attitude controller and noise.

State ``x`` (13,): centre of mass r and velocity v (world), attitude q (w, x, y, z, body to world),
body rate omega (body). Equations::

    m dv/dt = R F_body (+ m a_HCW),   dq/dt = q * (0, omega) / 2,   I domega/dt = tau - omega x I omega

with the Hill-Clohessy-Wiltshire terms for a target on a circular orbit (x radial, y along-track,
z cross-track, mean motion n): a_HCW = (3 n^2 x + 2 n v_y, -2 n v_x, -n^2 z); n = 0 is free space.

Each control period the MPC's world force is rotated into the body and clipped per thruster axis,
then held (zero-order hold, thrusters fire in the body frame, so the world force turns with the
body). The attitude PD runs at the substep rate with its torque held over a substep. Fixed-step
RK4; after each substep white noise is integrated into v and omega (Delta v = sigma sqrt(h) N(0,1)).
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import matrix, multiply
from .scenario import Scenario


def derivative(x: np.ndarray, force_body: np.ndarray, torque: np.ndarray, mass: float,
               inertia: np.ndarray, mean_motion: float) -> np.ndarray:
    """dx/dt, written out in scalars: this runs four times per substep."""
    _, _, rz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = x.tolist()
    fx, fy, fz = force_body.tolist()
    # a = R(q) F_body / m
    ax = ((1 - 2 * (qy * qy + qz * qz)) * fx + 2 * (qx * qy - qw * qz) * fy + 2 * (qx * qz + qw * qy) * fz) / mass
    ay = (2 * (qx * qy + qw * qz) * fx + (1 - 2 * (qx * qx + qz * qz)) * fy + 2 * (qy * qz - qw * qx) * fz) / mass
    az = (2 * (qx * qz - qw * qy) * fx + 2 * (qy * qz + qw * qx) * fy + (1 - 2 * (qx * qx + qy * qy)) * fz) / mass
    if mean_motion:
        n = mean_motion
        ax += 3 * n * n * x[0] + 2 * n * vy
        ay += -2 * n * vx
        az += -n * n * rz
    Ix, Iy, Iz = inertia.tolist()
    tx, ty, tz = torque.tolist()
    return np.array([
        vx, vy, vz, ax, ay, az,
        0.5 * (-qx * wx - qy * wy - qz * wz),
        0.5 * (qw * wx + qy * wz - qz * wy),
        0.5 * (qw * wy - qx * wz + qz * wx),
        0.5 * (qw * wz + qx * wy - qy * wx),
        (tx - (Iz - Iy) * wy * wz) / Ix,
        (ty - (Ix - Iz) * wz * wx) / Iy,
        (tz - (Iy - Ix) * wx * wy) / Iz,
    ])


def rk4(x: np.ndarray, h: float, force_body: np.ndarray, torque: np.ndarray, mass: float,
        inertia: np.ndarray, mean_motion: float) -> np.ndarray:
    """One classical Runge-Kutta step with the inputs held; the quaternion is renormalised."""
    k1 = derivative(x, force_body, torque, mass, inertia, mean_motion)
    k2 = derivative(x + 0.5 * h * k1, force_body, torque, mass, inertia, mean_motion)
    k3 = derivative(x + 0.5 * h * k2, force_body, torque, mass, inertia, mean_motion)
    k4 = derivative(x + h * k3, force_body, torque, mass, inertia, mean_motion)
    out = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    out[6:10] /= math.sqrt(float(out[6:10] @ out[6:10]))
    return out


def attitude_torque(q: np.ndarray, omega: np.ndarray, q_desired: np.ndarray, kp: float, kd: float,
                    torque_max: float) -> np.ndarray:
    """Quaternion-error PD, tau = -kp sign(e_w) e_vec - kd omega, clipped per axis, with the body
    error e = q_desired^-1 * q (the sign picks the shorter way round)."""
    conj = np.array([q_desired[0], -q_desired[1], -q_desired[2], -q_desired[3]])
    e = multiply(conj, q)
    sign = 1.0 if e[0] >= 0.0 else -1.0
    return np.clip(-kp * sign * e[1:] - kd * omega, -torque_max, torque_max)


def thruster_force(q: np.ndarray, force_world: np.ndarray, thrust_max: float) -> np.ndarray:
    """The body-frame force the thrusters deliver for a commanded world force (per-axis clip)."""
    return np.clip(matrix(q).T @ force_world, -thrust_max, thrust_max)


class Plant:
    """One chaser's true state, advanced one control period at a time."""

    def __init__(self, scenario: Scenario, agent_index: int, rng: np.random.Generator) -> None:
        a, d = scenario.agents[agent_index], scenario.dynamics
        self.x = np.concatenate([a.position, a.velocity, a.attitude, a.angular_velocity]).astype(float)
        self.mass = scenario.chaser.mass
        self.inertia = np.array(scenario.chaser.inertia)
        self.dyn = d
        self.h = scenario.controller.control_period / d.substeps
        self.rng = rng

    # views of the state
    @property
    def r(self) -> np.ndarray:
        return self.x[0:3]

    @property
    def v(self) -> np.ndarray:
        return self.x[3:6]

    @property
    def q(self) -> np.ndarray:
        return self.x[6:10]

    @property
    def omega(self) -> np.ndarray:
        return self.x[10:13]

    def substep(self, force_body: np.ndarray, q_desired: np.ndarray) -> np.ndarray:
        """Advance by one substep h with the thrusters held; returns the torque applied."""
        d = self.dyn
        torque = attitude_torque(self.q, self.omega, q_desired, d.attitude_kp, d.attitude_kd, d.torque_max)
        self.x = rk4(self.x, self.h, force_body, torque, self.mass, self.inertia, d.mean_motion)
        if d.velocity_noise or d.angular_velocity_noise:
            noise = self.rng.standard_normal(6) * math.sqrt(self.h)
            self.x[3:6] += d.velocity_noise * noise[:3]
            self.x[10:13] += d.angular_velocity_noise * noise[3:]
        return torque
