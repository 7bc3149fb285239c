"""Frames, rotations and unit conventions used everywhere in the studio.

Body frame (internal): **FLU** — x forward, y left, z up. Gravity in the inertial
frame (ENU-like, z up) is ``[0, 0, -m·g]``.

Euler angles: ZYX, ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (seed Eq A.1.4), maps body
vectors to the inertial frame.

Quaternions: scalar first ``(w, x, y, z)`` inside the studio. Pinocchio uses
``(x, y, z, w)``; convert with :func:`quat_wxyz_to_xyzw` at that edge only.

Wrench order: ``[Fx, Fy, Fz, τx, τy, τz]`` in the body frame (N, N·m).

Rotor spin: ``q = -1`` is a propeller turning counter-clockwise seen from above
(CCW), ``q = +1`` clockwise (CW). The drag torque on the body is ``q·d·ω²`` along
the rotor's thrust axis.

Firmware edges (ArduPilot, PX4) use **FRD** — x forward, y right, z down. The
conversion FLU↔FRD is ``diag(1, -1, -1)`` for vectors and axial vectors alike
(it is a proper rotation by π about x).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

GRAVITY_M_S2: float = 9.80665
"""Standard gravity (m/s²)."""

FLU_TO_FRD: NDArray[np.float64] = np.diag([1.0, -1.0, -1.0])
"""(3, 3) rotation taking FLU body vectors to FRD body vectors (its own inverse)."""
FLU_TO_FRD.setflags(write=False)


def rot_x(angle_rad: float) -> NDArray[np.float64]:
    """(3, 3) rotation about x by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> NDArray[np.float64]:
    """(3, 3) rotation about y by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> NDArray[np.float64]:
    """(3, 3) rotation about z by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zyx_to_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """(3, 3) body→inertial rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (rad)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def matrix_to_euler_zyx(r: NDArray[np.float64]) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad of a body→inertial rotation matrix."""
    pitch = float(np.arcsin(np.clip(-r[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(r[2, 1], r[2, 2]))
    yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    return roll, pitch, yaw


def quat_wxyz_to_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) rotation of a unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def euler_zyx_to_quat_wxyz(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """Unit quaternion ``(w, x, y, z)`` of ZYX Euler angles (rad)."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def quat_wxyz_to_xyzw(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Reorder a studio quaternion ``(w, x, y, z)`` to pinocchio's ``(x, y, z, w)``."""
    return np.array([q[1], q[2], q[3], q[0]])


def quat_xyzw_to_wxyz(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Reorder a pinocchio quaternion ``(x, y, z, w)`` to the studio's ``(w, x, y, z)``."""
    return np.array([q[3], q[0], q[1], q[2]])


def wrench_flu_to_frd(wrench: NDArray[np.float64]) -> NDArray[np.float64]:
    """Convert ``(..., 6)`` body wrenches (or ``(6, ...)`` rows) from FLU to FRD.

    Forces and torques both flip their y and z components.
    """
    return wrench * np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def spin_name(q: int) -> str:
    """``"cw"`` for q = +1, ``"ccw"`` for q = -1 (seen from above)."""
    return "cw" if q > 0 else "ccw"
