"""Base reactions of the arm by the iterative Newton–Euler algorithm (seed App. B.3).

Outward iteration (Eq B.3.4–B.3.7) from the mount frame 0 to the tool frame k,
inward iteration (Eq B.3.8) from the tool back to the mount, then the joint
force of row 1 is carried to the body origin. The result is the wrench **the arm
puts on the UAV body** at the body origin, FLU, ``[Fx, Fy, Fz, Mx, My, Mz]``
(N, N·m): exactly the disturbance ``[F_w, τ_w]`` of the seed's Eq 2.24.

Rotations follow Craig: ``R = ^{i−1}R_i`` of row i maps frame-i vectors to frame
i−1, so the outward steps use ``Rᵀ`` and the inward steps ``R``. (The seed's
Eq B.3.5 prints ``^iR_{i+1}`` and Eq B.3.8 ``^iR_{i+1}ᵀ`` — the transposes are
swapped there; only this reading agrees with pinocchio's RNEA.)

Gravity enters as a fictitious upward acceleration of the base (Craig's trick),
``^0v̇ = a_body − g_body``, so the static arm of :func:`static_base_wrench` is the
gravity-only special case. ``point_mass=True`` drops every link's rotational
inertia (``N_i = 0``), the estimator the seed used in §6.3.2 (Fig 6.17); the
default uses the full inertia.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.conventions import GRAVITY_M_S2
from studio.design import Design
from studio.design.manipulator import Manipulator
from studio.manipulator.arm import ArmModel, arm_model, axis_rotations

Vec = NDArray[np.float64]

LEVEL_GRAVITY: tuple[float, float, float] = (0.0, 0.0, -GRAVITY_M_S2)
"""Gravity in the body frame of a level body (m/s²)."""


def _cross(a: Vec, b: Vec) -> Vec:
    """3-vector cross product (much faster than ``np.cross`` on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _vec3(v: ArrayLike, name: str) -> Vec:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return a


@dataclass(frozen=True)
class BodyMotion:
    """Motion of the UAV body (the arm's base), all in the FLU body frame."""

    angular_velocity: Vec = field(default_factory=lambda: np.zeros(3))
    """(3,) ω of the body (rad/s), body frame."""
    angular_acceleration: Vec = field(default_factory=lambda: np.zeros(3))
    """(3,) ω̇ of the body (rad/s²), body frame."""
    linear_acceleration: Vec = field(default_factory=lambda: np.zeros(3))
    """(3,) inertial acceleration of the body origin, expressed in the body frame (m/s²)."""
    gravity: Vec = field(default_factory=lambda: np.array(LEVEL_GRAVITY))
    """(3,) gravity vector in the body frame (m/s²); ``[0, 0, −g]`` when level."""

    def __post_init__(self) -> None:
        for name in ("angular_velocity", "angular_acceleration", "linear_acceleration", "gravity"):
            object.__setattr__(self, name, _vec3(getattr(self, name), f"BodyMotion.{name}"))

    @classmethod
    def at_rest(cls, rotation_body_to_world: ArrayLike | None = None) -> BodyMotion:
        """A body hovering still, level or with attitude ``R`` (body → inertial, (3, 3))."""
        if rotation_body_to_world is None:
            return cls()
        r = np.asarray(rotation_body_to_world, dtype=float)
        return cls(gravity=r.T @ np.array(LEVEL_GRAVITY))


@dataclass(frozen=True)
class NewtonEulerResult:
    """Everything the two iterations produce, per DH row (frames 1..k)."""

    base_wrench: Vec
    """(6,) wrench the arm puts on the body at the body origin, FLU (N, N·m)."""
    joint_torques: Vec
    """(nq,) torque each servo must produce about its axis (N·m)."""
    joint_forces: Vec
    """(k, 3) force f_i on link i from link i−1, in frame i (N)."""
    joint_moments: Vec
    """(k, 3) moment n_i on link i from link i−1 at frame i's origin, in frame i (N·m)."""
    angular_velocities: Vec
    """(k, 3) ω_i of each frame, in frame i (rad/s)."""
    angular_accelerations: Vec
    """(k, 3) ω̇_i of each frame, in frame i (rad/s²)."""
    linear_accelerations: Vec
    """(k, 3) v̇_i of each frame origin, in frame i, gravity included (m/s²)."""


def newton_euler(
    design_or_arm: Design | Manipulator | ArmModel,
    q: ArrayLike | None = None,
    qd: ArrayLike | None = None,
    qdd: ArrayLike | None = None,
    *,
    body: BodyMotion | None = None,
    tool_wrench: ArrayLike | None = None,
    payload_kg: float | None = None,
    point_mass: bool = False,
) -> NewtonEulerResult:
    """Iterative Newton–Euler of App. B for one state of the arm.

    ``q, qd, qdd`` are ``(nq,)`` joint positions (rad, default the design's pose),
    velocities (rad/s) and accelerations (rad/s², default zero). ``body`` is the
    base motion (default: level and at rest). ``tool_wrench`` is the ``(6,)``
    wrench ``[f, n]`` the environment applies **to the tool**, in the tool frame,
    about the tool origin (N, N·m) — the seed's ``^7f, ^7τ`` with the sign of an
    applied load. ``payload_kg`` (default the design's) is a point mass at the tool
    origin. ``point_mass=True`` ignores link rotational inertia (the seed's
    estimator).
    """
    arm = arm_model(design_or_arm)
    nq, k = arm.joint_count, arm.row_count
    q = arm.q_default if q is None else np.asarray(q, dtype=float)
    qd = np.zeros(nq) if qd is None else np.asarray(qd, dtype=float)
    qdd = np.zeros(nq) if qdd is None else np.asarray(qdd, dtype=float)
    for name, v in (("q", q), ("qd", qd), ("qdd", qdd)):
        if v.shape != (nq,):
            raise ValueError(f"{name} must have shape ({nq},) for this arm, got {v.shape}")
    body = BodyMotion() if body is None else body
    ext = np.zeros(6) if tool_wrench is None else np.asarray(tool_wrench, dtype=float)
    if ext.shape != (6,):
        raise ValueError(f"tool_wrench must be 6 numbers [fx, fy, fz, nx, ny, nz], got {ext.shape}")
    payload = arm.payload_kg if payload_kg is None else float(payload_kg)

    rots = np.empty((k, 3, 3))
    pos = arm.placements[:, :3, 3]
    qdot_row = np.zeros(k)
    qddot_row = np.zeros(k)
    for i in range(k):
        r = arm.placements[i, :3, :3]
        j = arm.joint_of_row[i]
        if j >= 0:
            r = r @ axis_rotations(arm.axes[i], q[j])
            qdot_row[i], qddot_row[i] = qd[j], qdd[j]
        rots[i] = r
    masses = arm.masses.copy()
    coms = arm.coms.copy()
    inertias = np.zeros_like(arm.inertias) if point_mass else arm.inertias.copy()
    if payload > 0.0:  # merge the payload point mass into the tool frame
        m_tot = masses[-1] + payload
        c_new = coms[-1] * masses[-1] / m_tot
        d_old, d_new = coms[-1] - c_new, -c_new
        shift = (masses[-1] * (d_old @ d_old * np.eye(3) - np.outer(d_old, d_old))
                 + payload * (d_new @ d_new * np.eye(3) - np.outer(d_new, d_new)))
        if not point_mass:
            inertias[-1] = inertias[-1] + shift
        masses[-1], coms[-1] = m_tot, c_new

    # Frame 0 (mount) motion from the body's.
    r0 = arm.mount[:3, :3]
    p0 = arm.mount[:3, 3]
    wb, dwb = body.angular_velocity, body.angular_acceleration
    vdot_b = body.linear_acceleration - body.gravity
    w = r0.T @ wb
    dw = r0.T @ dwb
    dv = r0.T @ (vdot_b + _cross(dwb, p0) + _cross(wb, _cross(wb, p0)))

    ws, dws, dvs = np.empty((k, 3)), np.empty((k, 3)), np.empty((k, 3))
    forces, moments = np.empty((k, 3)), np.empty((k, 3))
    for i in range(k):  # outward, Eq B.3.4–B.3.7
        rt = rots[i].T
        z = arm.axes[i]
        dv = rt @ (_cross(dw, pos[i]) + _cross(w, _cross(w, pos[i])) + dv)
        w_rot = rt @ w
        w = w_rot + qdot_row[i] * z
        dw = rt @ dw + _cross(w_rot, qdot_row[i] * z) + qddot_row[i] * z
        ws[i], dws[i], dvs[i] = w, dw, dv
        dvc = _cross(dw, coms[i]) + _cross(w, _cross(w, coms[i])) + dv
        forces[i] = masses[i] * dvc
        moments[i] = inertias[i] @ dw + _cross(w, inertias[i] @ w)

    f_next = -ext[:3]  # force the tool exerts on the environment (Craig's f_{k+1})
    n_next = -ext[3:]
    r_next, p_next = np.eye(3), np.zeros(3)
    f_rows, n_rows = np.empty((k, 3)), np.empty((k, 3))
    for i in range(k - 1, -1, -1):  # inward, Eq B.3.8
        f_child = r_next @ f_next
        f = f_child + forces[i]
        n = moments[i] + r_next @ n_next + _cross(coms[i], forces[i]) + _cross(p_next, f_child)
        f_rows[i], n_rows[i] = f, n
        f_next, n_next, r_next, p_next = f, n, rots[i], pos[i]

    # f_1, n_1 act on link 1 from the mount; carry them to the body origin and flip sign.
    f0 = rots[0] @ f_rows[0]
    n0 = rots[0] @ n_rows[0] + _cross(pos[0], f0)
    fb = r0 @ f0
    nb = r0 @ n0 + _cross(p0, fb)
    torques = np.array([n_rows[i] @ arm.axes[i] for i in range(k) if arm.joint_of_row[i] >= 0])
    order = [int(arm.joint_of_row[i]) for i in range(k) if arm.joint_of_row[i] >= 0]
    joint_torques = np.zeros(nq)
    joint_torques[order] = torques
    return NewtonEulerResult(
        base_wrench=-np.concatenate([fb, nb]),
        joint_torques=joint_torques,
        joint_forces=f_rows,
        joint_moments=n_rows,
        angular_velocities=ws,
        angular_accelerations=dws,
        linear_accelerations=dvs,
    )


def base_wrench(
    design_or_arm: Design | Manipulator | ArmModel,
    q: ArrayLike | None = None,
    qd: ArrayLike | None = None,
    qdd: ArrayLike | None = None,
    *,
    body: BodyMotion | None = None,
    tool_wrench: ArrayLike | None = None,
    payload_kg: float | None = None,
    point_mass: bool = False,
) -> Vec:
    """(6,) wrench the arm puts on the body at its origin, FLU (N, N·m); see :func:`newton_euler`.
    """
    return newton_euler(design_or_arm, q, qd, qdd, body=body, tool_wrench=tool_wrench,
                        payload_kg=payload_kg, point_mass=point_mass).base_wrench


def static_base_wrench(
    design_or_arm: Design | Manipulator | ArmModel,
    q: ArrayLike | None = None,
    *,
    gravity: ArrayLike = LEVEL_GRAVITY,
    payload_kg: float | None = None,
) -> Vec:
    """(6,) gravity-only wrench of the posed, still arm on the level body (N, N·m)."""
    return base_wrench(design_or_arm, q, body=BodyMotion(gravity=np.asarray(gravity, float)),
                       payload_kg=payload_kg)
