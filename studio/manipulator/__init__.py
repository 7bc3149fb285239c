"""The arm under the body: model, kinematics, base reactions, workspace, URDF (§5.2, App. B)."""

from __future__ import annotations

from studio.manipulator.arm import (
    ArmModel,
    arm_from_manipulator,
    arm_model,
    dh_transform,
    joint_positions_rad,
    link_frames,
    tool_pose,
)

__all__ = [
    "ArmModel",
    "arm_from_manipulator",
    "arm_model",
    "dh_transform",
    "joint_positions_rad",
    "link_frames",
    "tool_pose",
]
