"""Sampled references for the controllers: pose, its derivatives, attitude and body rates.

A :class:`Reference` holds every quantity the controllers read at each control step,
sampled on the simulation's time grid, so the compiled loop never calls back into
Python. Attitude references given as ZYX Euler angles (roll, pitch, yaw) are turned
into a quaternion, the desired body rates ω_d = E(Θ)·Θ̇ (seed Eq A.2.1) and their
derivative ω̇_d.

Row layout of :meth:`Reference.as_array` (the loop's contract)::

    [0:3] p_d (m)  [3:6] v_d (m/s)  [6:9] a_d (m/s²)  [9:13] q_d (w, x, y, z)
    [13:16] ω_d (rad/s, desired body frame)  [16:19] ω̇_d (rad/s²)
    [19:22] body-frame force command (N, FULLY_ACT manual mode only)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from studio.arrays import readonly
from studio.trajectory.qlq import QuarticLinearQuartic

Vec = NDArray[np.float64]

ROW_SIZE = 22
"""Columns of :meth:`Reference.as_array`."""


def euler_to_quat(euler: Vec) -> Vec:
    """(N, 4) quaternions (w, x, y, z) of (N, 3) ZYX Euler angles (roll, pitch, yaw)."""
    half = 0.5 * np.asarray(euler, dtype=float)
    cr, cp, cy = np.cos(half).T
    sr, sp, sy = np.sin(half).T
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=1)


def euler_rates_to_body(euler: Vec, rates: Vec, accels: Vec) -> tuple[Vec, Vec]:
    """Body rates ω and ω̇ (N, 3) from ZYX angles Θ, Θ̇, Θ̈ (N, 3) (seed Eq A.2.1)."""
    phi, theta, _ = np.asarray(euler, dtype=float).T
    dphi, dtheta, dpsi = np.asarray(rates, dtype=float).T
    ddphi, ddtheta, ddpsi = np.asarray(accels, dtype=float).T
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    w = np.stack([dphi - st * dpsi,
                  cf * dtheta + sf * ct * dpsi,
                  -sf * dtheta + cf * ct * dpsi], axis=1)
    wd = np.stack([
        ddphi - ct * dtheta * dpsi - st * ddpsi,
        -sf * dphi * dtheta + cf * ddtheta + cf * dphi * ct * dpsi - sf * st * dtheta * dpsi
        + sf * ct * ddpsi,
        -cf * dphi * dtheta - sf * ddtheta - sf * dphi * ct * dpsi - cf * st * dtheta * dpsi
        + cf * ct * ddpsi,
    ], axis=1)
    return w, wd


@dataclass(frozen=True, eq=False)
class Reference:
    """Desired trajectory sampled at times ``t`` (read-only arrays)."""

    t: Vec
    """(N,) sample times (s)."""
    position: Vec
    """(N, 3) p_d, inertial (m)."""
    velocity: Vec
    """(N, 3) v_d (m/s)."""
    acceleration: Vec
    """(N, 3) a_d (m/s²)."""
    euler: Vec
    """(N, 3) desired ZYX angles (roll, pitch, yaw) (rad), as given."""
    quaternion: Vec
    """(N, 4) q_d (w, x, y, z)."""
    body_rates: Vec
    """(N, 3) ω_d in the desired body frame (rad/s)."""
    body_accels: Vec
    """(N, 3) ω̇_d (rad/s²)."""
    force_command: Vec
    """(N, 3) body-frame force command [forward, lateral, throttle] (N), FULLY_ACT manual."""

    def as_array(self) -> Vec:
        """(N, 22) rows in the loop's layout (module docstring)."""
        return np.ascontiguousarray(np.concatenate(
            [self.position, self.velocity, self.acceleration, self.quaternion,
             self.body_rates, self.body_accels, self.force_command], axis=1))


def pose_reference(t: Vec, position: tuple[Vec, Vec, Vec], euler: tuple[Vec, Vec, Vec],
                   *, force_command: Vec | None = None) -> Reference:
    """A :class:`Reference` from sampled position and Euler-angle triples (value, rate, accel)."""
    t = np.asarray(t, dtype=float)
    n = t.shape[0]
    p, v, a = (np.broadcast_to(np.asarray(x, dtype=float), (n, 3)) for x in position)
    th, dth, ddth = (np.broadcast_to(np.asarray(x, dtype=float), (n, 3)) for x in euler)
    w, wd = euler_rates_to_body(th, dth, ddth)
    f = np.zeros((n, 3)) if force_command is None else np.broadcast_to(
        np.asarray(force_command, dtype=float), (n, 3))
    return Reference(
        t=readonly(t), position=readonly(p), velocity=readonly(v), acceleration=readonly(a),
        euler=readonly(th), quaternion=readonly(euler_to_quat(th)), body_rates=readonly(w),
        body_accels=readonly(wd), force_command=readonly(f),
    )


def hold_reference(t: Vec, position: Vec = (0.0, 0.0, 0.0), euler: Vec = (0.0, 0.0, 0.0),
                   *, force_command: Vec | None = None) -> Reference:
    """Hold one pose for all of ``t``."""
    zero = np.zeros(3)
    return pose_reference(t, (np.asarray(position, float), zero, zero),
                          (np.asarray(euler, float), zero, zero), force_command=force_command)


def qlq_pose_reference(t: Vec, start: Vec, end: Vec, *, eta: float, duration_s: float,
                       t0_s: float = 0.0) -> Reference:
    """Eq 6.2 applied to the 6-vector pose ξ = (x, y, z, roll, pitch, yaw)."""
    traj = QuarticLinearQuartic(start=np.asarray(start, float), end=np.asarray(end, float),
                                eta=eta, duration_s=duration_s, t0_s=t0_s)
    if traj.start.shape != (6,):
        raise ValueError(f"a pose has 6 components (x, y, z, roll, pitch, yaw), got "
                         f"{traj.start.shape[0]}")
    p, v, a = traj.evaluate(t)
    return pose_reference(t, (p[:, :3], v[:, :3], a[:, :3]), (p[:, 3:], v[:, 3:], a[:, 3:]))
