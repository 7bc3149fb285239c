"""The arm as numbers: frames, joint axes, link inertia, limits, and forward kinematics.

:class:`ArmModel` is the one arm representation every manipulator module works
on. It is built from the design's modified-DH table (:func:`arm_model`) or from a
URDF file (:func:`studio.manipulator.urdf.arm_from_urdf`). Frames are numbered as
in the seed's Table 5.1: frame 0 is the mount (fixed to the body), frame ``i`` is
the end of DH row ``i``, frame ``k`` is the tool. Servo rows rotate about their
frame's joint axis (``+z`` for a DH table)::

    ^B T_i = ^B T_0 · Π_{r≤i} placement_r · Rot(axis_r, q_{j(r)})
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.arrays import readonly
from studio.conventions import euler_zyx_to_matrix
from studio.design import Design
from studio.design.manipulator import Manipulator

Mat = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ArmModel:
    """A serial arm: fixed placements, joint axes and rigid masses per frame."""

    mount: Mat
    """(4, 4) pose of frame 0 in the FLU body frame (m)."""
    placements: Mat
    """(k, 4, 4) frame i−1 → frame i at zero joint position (DH row i incl. its θ offset)."""
    axes: Mat
    """(k, 3) unit joint axis of each row in its own frame i (+z for DH); unused if fixed."""
    joint_of_row: NDArray[np.int64]
    """(k,) index of the joint driving row i, or −1 for a fixed row."""
    masses: Mat
    """(k,) mass carried by frame i (kg)."""
    coms: Mat
    """(k, 3) centre of mass of that mass in frame i (m)."""
    inertias: Mat
    """(k, 3, 3) inertia of that mass about its CoM, in frame i's axes (kg·m²)."""
    lower: Mat
    """(nq,) lower joint limits (rad)."""
    upper: Mat
    """(nq,) upper joint limits (rad)."""
    q_default: Mat
    """(nq,) the design's pose (rad)."""
    payload_kg: float = 0.0
    """Point mass held at the tool frame origin (kg)."""
    name: str = "arm"
    """Name used for URDF links."""

    @property
    def row_count(self) -> int:
        """k: DH rows (frames 1..k)."""
        return int(self.placements.shape[0])

    @property
    def joint_count(self) -> int:
        """nq: servo joints."""
        return int(self.lower.shape[0])

    @property
    def mass_kg(self) -> float:
        """Arm mass without payload (kg)."""
        return float(self.masses.sum())

    @property
    def joint_rows(self) -> tuple[int, ...]:
        """1-based rows that are joints, in joint order."""
        return tuple(int(np.flatnonzero(self.joint_of_row == j)[0]) + 1
                     for j in range(self.joint_count))


def dh_transform(alpha_rad: float, a_m: float, d_m: float, theta_rad: float) -> Mat:
    """(4, 4) modified-DH link transform ``Rx(α)·Tx(a)·Tz(d)·Rz(θ)`` (seed Eq B.3.2)."""
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    return np.array([
        [ct, -st, 0.0, a_m],
        [ca * st, ca * ct, -sa, -d_m * sa],
        [sa * st, sa * ct, ca, d_m * ca],
        [0.0, 0.0, 0.0, 1.0],
    ])


def pose_matrix(position_m: ArrayLike, rotation: ArrayLike) -> Mat:
    """(4, 4) homogeneous transform from a (3,) translation and a (3, 3) rotation."""
    t = np.eye(4)
    t[:3, :3] = np.asarray(rotation, dtype=float)
    t[:3, 3] = np.asarray(position_m, dtype=float)
    return t


def inertia_from_six(six: ArrayLike) -> Mat:
    """(3, 3) symmetric inertia from ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in six)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def arm_from_manipulator(m: Manipulator) -> ArmModel:
    """Build the :class:`ArmModel` of a ``[manipulator]`` section (its DH table)."""
    k = m.row_count
    rad = np.radians
    placements = np.stack([
        dh_transform(rad(m.dh_alpha_deg[i]), m.dh_a_m[i], m.dh_d_m[i], rad(m.dh_theta_deg[i]))
        for i in range(k)
    ])
    joint_of_row = -np.ones(k, dtype=np.int64)
    for j, row in enumerate(m.joint_rows):
        joint_of_row[row - 1] = j
    mount = pose_matrix(m.mount_position_m, euler_zyx_to_matrix(*rad(m.mount_rpy_deg)))
    return ArmModel(
        mount=readonly(mount, float),
        placements=readonly(placements, float),
        axes=readonly(np.tile([0.0, 0.0, 1.0], (k, 1)), float),
        joint_of_row=readonly(joint_of_row, np.int64),
        masses=readonly(m.link_mass_kg, float),
        coms=readonly(np.reshape(m.link_com_m, (k, 3)), float),
        inertias=readonly(np.stack([inertia_from_six(m.link_inertia_kg_m2[6 * i: 6 * i + 6])
                                   for i in range(k)]), float),
        lower=readonly(rad(m.joint_min_deg), float),
        upper=readonly(rad(m.joint_max_deg), float),
        q_default=readonly(rad(m.joint_positions_deg), float),
        payload_kg=float(m.payload_kg),
    )


@lru_cache(maxsize=64)
def _arm_of_section(m: Manipulator) -> ArmModel:
    return arm_from_manipulator(m)


def arm_model(design_or_arm: Design | Manipulator | ArmModel) -> ArmModel:
    """The :class:`ArmModel` of a design's ``[manipulator]`` (cached), a section, or an arm.

    Raises ``ValueError`` if the design has no ``[manipulator]`` table.
    """
    if isinstance(design_or_arm, ArmModel):
        return design_or_arm
    if isinstance(design_or_arm, Design):
        if design_or_arm.manipulator is None:
            raise ValueError(f"design {design_or_arm.name!r} has no [manipulator] section")
        return _arm_of_section(design_or_arm.manipulator)
    return _arm_of_section(design_or_arm)


def joint_positions_rad(design: Design | Manipulator | ArmModel) -> Mat:
    """(nq,) the design's arm pose ``[manipulator] joint_positions_deg`` in rad."""
    return np.array(arm_model(design).q_default, dtype=float)


def axis_rotations(axes: Mat, angles: Mat) -> Mat:
    """(..., 3, 3) rotations by ``angles`` (...,) rad about unit ``axes`` (3,) (Rodrigues)."""
    x, y, z = axes
    c, s = np.cos(angles), np.sin(angles)
    v = 1.0 - c
    out = np.empty((*np.shape(angles), 3, 3))
    out[..., 0, 0] = c + x * x * v
    out[..., 0, 1] = x * y * v - z * s
    out[..., 0, 2] = x * z * v + y * s
    out[..., 1, 0] = y * x * v + z * s
    out[..., 1, 1] = c + y * y * v
    out[..., 1, 2] = y * z * v - x * s
    out[..., 2, 0] = z * x * v - y * s
    out[..., 2, 1] = z * y * v + x * s
    out[..., 2, 2] = c + z * z * v
    return out


def link_frames(design_or_arm: Design | Manipulator | ArmModel,
                joint_positions_rad: ArrayLike | None = None) -> Mat:
    """Body-frame poses of every arm frame, mount first and tool last.

    Parameters
    ----------
    design_or_arm:
        A :class:`~studio.design.Design` with a ``[manipulator]`` table, the section
        itself, or an :class:`ArmModel`.
    joint_positions_rad:
        ``(nq,)`` joint angles in rad (``None`` = the design's
        ``joint_positions_deg``), or a batch ``(..., nq)``.

    Returns
    -------
    ``(..., k + 1, 4, 4)`` homogeneous transforms ``^B T_i`` mapping points in frame
    ``i`` to the FLU body frame (m). Index 0 is DH frame 0 (the mount under the
    body), index ``i`` the frame at the end of DH row ``i`` (Table 5.1), and index
    ``k`` (the last) the tool frame. For the seed's arm ``k = 6``: frames 0–6, the
    servos turn frames 2–5 about their ``z`` axes. Drawing the arm = a polyline
    through ``frames[..., :, :3, 3]``.
    """
    arm = arm_model(design_or_arm)
    q = arm.q_default if joint_positions_rad is None else np.asarray(joint_positions_rad, float)
    if q.shape[-1:] != (arm.joint_count,):
        raise ValueError(f"joint_positions_rad has shape {q.shape}; expected (..., "
                         f"{arm.joint_count}) for this arm's {arm.joint_count} joints")
    batch = q.shape[:-1]
    out = np.empty((*batch, arm.row_count + 1, 4, 4))
    t = np.broadcast_to(arm.mount, (*batch, 4, 4)).copy()
    out[..., 0, :, :] = t
    for i in range(arm.row_count):
        t = t @ arm.placements[i]
        j = arm.joint_of_row[i]
        if j >= 0:
            rot = axis_rotations(arm.axes[i], q[..., j])
            t[..., :3, :3] = t[..., :3, :3] @ rot
        out[..., i + 1, :, :] = t
    return out


def tool_pose(design_or_arm: Design | Manipulator | ArmModel,
              joint_positions_rad: ArrayLike | None = None) -> Mat:
    """(..., 4, 4) tool-frame pose in the body frame (last of :func:`link_frames`)."""
    return link_frames(design_or_arm, joint_positions_rad)[..., -1, :, :]
