"""Reference trajectories: Eq 6.2's quartic–linear–quartic move and sampled pose references."""

from __future__ import annotations

from studio.trajectory.qlq import QLQCoefficients, QuarticLinearQuartic
from studio.trajectory.reference import (
    ROW_SIZE,
    Reference,
    euler_rates_to_body,
    euler_to_quat,
    hold_reference,
    pose_reference,
    qlq_pose_reference,
)

__all__ = [
    "ROW_SIZE",
    "QLQCoefficients",
    "QuarticLinearQuartic",
    "Reference",
    "euler_rates_to_body",
    "euler_to_quat",
    "hold_reference",
    "pose_reference",
    "qlq_pose_reference",
]
