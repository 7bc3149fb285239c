"""The arm (and optionally the UAV body) as a pinocchio model, built from an :class:`ArmModel`.

Joint ``j`` of the model is the servo of the ``j``-th joint row; its joint frame
is that row's DH frame, so link inertias go in unchanged. Masses on fixed rows
are appended to the joint that carries them. Every DH frame (and the mount) is
also added as an operational frame named ``frame0`` … ``frame{k}`` (``tool`` is
an alias of the last), so pinocchio's kinematics can be compared frame by frame
with :func:`studio.manipulator.arm.link_frames`.

Base choices: ``"fixed"`` (the body frame is pinocchio's universe) or
``"floating"`` (a free-flyer root joint is the UAV body, carrying ``body_inertia``
if given — massless otherwise). Pinocchio's free-flyer configuration holds the
attitude as an ``(x, y, z, w)`` quaternion: :func:`floating_configuration`
converts the studio's ``(w, x, y, z)`` at this edge only.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from studio.conventions import GRAVITY_M_S2, quat_wxyz_to_xyzw
from studio.design import Design
from studio.manipulator.arm import ArmModel

Vec = NDArray[np.float64]
Base = Literal["fixed", "floating"]

PAYLOAD_FRAME = "payload"
"""Name of the body frame of the payload point mass (when the arm has one)."""


def _se3(t: ArrayLike) -> pin.SE3:
    t = np.asarray(t, dtype=float)
    return pin.SE3(t[:3, :3].copy(), t[:3, 3].copy())


def _joint_model(axis: Vec) -> pin.JointModel:
    for i, cls in enumerate((pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)):
        if abs(axis[i] - 1.0) < 1e-12:
            return cls()
    return pin.JointModelRevoluteUnaligned(np.asarray(axis, dtype=float))


def body_spatial_inertia(design: Design) -> pin.Inertia:
    """Pinocchio inertia of the airframe (``[body]``: mass, J* about the origin, CoG offset)."""
    b = design.body
    c = np.asarray(b.cog_offset_m, dtype=float)
    j_origin = np.asarray(b.inertia_kg_m2, dtype=float)
    j_com = j_origin - b.mass_kg * (c @ c * np.eye(3) - np.outer(c, c))
    return pin.Inertia(b.mass_kg, c, j_com)


def build_model(
    arm: ArmModel,
    *,
    base: Base = "fixed",
    body_inertia: pin.Inertia | None = None,
    include_payload: bool = True,
) -> pin.Model:
    """A new pinocchio model of ``arm`` on a fixed or floating base (see module doc)."""
    model = pin.Model()
    model.name = arm.name
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY_M_S2]), np.zeros(3))
    if base == "floating":
        parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
        model.appendBodyToJoint(parent, body_inertia or pin.Inertia.Zero(), pin.SE3.Identity())
        model.addFrame(pin.Frame("body", parent, 0, pin.SE3.Identity(), pin.FrameType.BODY))
    elif base == "fixed":
        parent = 0
        if body_inertia is not None:
            model.appendBodyToJoint(0, body_inertia, pin.SE3.Identity())
    else:
        raise ValueError(f"base must be 'fixed' or 'floating', got {base!r}")
    parent_frame = len(model.frames) - 1
    here = np.asarray(arm.mount, dtype=float).copy()  # pose of the current frame in `parent`
    model.addFrame(pin.Frame("frame0", parent, parent_frame, _se3(here), pin.FrameType.OP_FRAME))
    for i in range(arm.row_count):
        here = here @ arm.placements[i]
        j = int(arm.joint_of_row[i])
        if j >= 0:
            lo, hi = np.array([arm.lower[j]]), np.array([arm.upper[j]])
            parent = model.addJoint(parent, _joint_model(arm.axes[i]), _se3(here), f"joint{j + 1}",
                                    np.array([1e3]), np.array([1e3]), lo, hi)
            here = np.eye(4)
        placement = _se3(here)
        inertia = pin.Inertia(float(arm.masses[i]), arm.coms[i].copy(), arm.inertias[i].copy())
        if arm.masses[i] > 0.0:
            model.appendBodyToJoint(parent, inertia, placement)
        model.addFrame(pin.Frame(f"frame{i + 1}", parent, len(model.frames) - 1, placement,
                                 pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("tool", parent, len(model.frames) - 1, _se3(here),
                             pin.FrameType.OP_FRAME))
    if include_payload and arm.payload_kg > 0.0:
        model.appendBodyToJoint(parent, pin.Inertia(arm.payload_kg, np.zeros(3), np.zeros((3, 3))),
                                _se3(here))
        model.addFrame(pin.Frame(PAYLOAD_FRAME, parent, len(model.frames) - 1, _se3(here),
                                 pin.FrameType.BODY))
    return model


def floating_configuration(position_m: ArrayLike, quat_wxyz: ArrayLike, q_arm: ArrayLike) -> Vec:
    """Pinocchio ``q`` of a floating model: position, quaternion **xyzw**, joint angles."""
    return np.concatenate([np.asarray(position_m, float),
                           quat_wxyz_to_xyzw(np.asarray(quat_wxyz, float)),
                           np.asarray(q_arm, float)])


def rnea_base_wrench(
    arm: ArmModel,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    *,
    angular_velocity: ArrayLike,
    angular_acceleration: ArrayLike,
    linear_acceleration: ArrayLike,
    gravity: ArrayLike,
    tool_wrench: ArrayLike | None = None,
    linear_velocity: ArrayLike = (0.0, 0.0, 0.0),
) -> Vec:
    """(6,) wrench of the arm on the body at its origin, FLU, from pinocchio's floating RNEA.

    The free-flyer root is a massless body at the world origin with identity
    attitude (so world axes = body axes at this instant) and ``gravity`` set as the
    model's gravity. Pinocchio's base acceleration is spatial (``d/dt`` of the
    body-frame velocity): ``a_lin = a_classical − ω × v``. The free-flyer's RNEA
    torque is the wrench the base must apply to the arm; the arm puts its negative
    on the body. ``tool_wrench`` (environment on the tool, tool frame, about the tool
    origin) is passed as an external force on the tool's joint.
    """
    model = build_model(arm, base="floating")
    model.gravity = pin.Motion(np.asarray(gravity, float), np.zeros(3))
    data = model.createData()
    w = np.asarray(angular_velocity, float)
    v = np.asarray(linear_velocity, float)
    a_lin = np.asarray(linear_acceleration, float) - np.cross(w, v)
    qp = floating_configuration(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), q)
    vp = np.concatenate([v, w, np.asarray(qd, float)])
    ap = np.concatenate([a_lin, np.asarray(angular_acceleration, float), np.asarray(qdd, float)])
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    if tool_wrench is not None:
        tool = model.frames[model.getFrameId("tool")]
        wr = np.asarray(tool_wrench, float)
        fext[tool.parentJoint] = tool.placement.act(pin.Force(wr[:3], wr[3:]))
    tau = pin.rnea(model, data, qp, vp, ap, fext)
    return -np.asarray(tau[:6]).copy()
