"""Frame and rotation conventions."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from studio.conventions import (
    FLU_TO_FRD,
    euler_zyx_to_matrix,
    euler_zyx_to_quat_wxyz,
    matrix_to_euler_zyx,
    quat_wxyz_to_matrix,
    quat_wxyz_to_xyzw,
    quat_xyzw_to_wxyz,
    rot_x,
    rot_y,
    rot_z,
    spin_name,
    wrench_flu_to_frd,
)

angles = st.floats(-3.1, 3.1)


@given(roll=angles, pitch=st.floats(-1.5, 1.5), yaw=angles)
def test_euler_quaternion_matrix_agree(roll: float, pitch: float, yaw: float) -> None:
    r = euler_zyx_to_matrix(roll, pitch, yaw)
    assert np.allclose(r, rot_z(yaw) @ rot_y(pitch) @ rot_x(roll))
    q = euler_zyx_to_quat_wxyz(roll, pitch, yaw)
    assert np.allclose(quat_wxyz_to_matrix(q), r)
    assert np.allclose(matrix_to_euler_zyx(r), (roll, pitch, yaw))
    assert np.allclose(quat_xyzw_to_wxyz(quat_wxyz_to_xyzw(q)), q)


def test_positive_rotations_are_right_handed() -> None:
    assert np.allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0])


def test_flu_frd_is_a_proper_involution() -> None:
    assert np.allclose(FLU_TO_FRD @ FLU_TO_FRD, np.eye(3))
    assert np.isclose(np.linalg.det(FLU_TO_FRD), 1.0)
    w = np.arange(1.0, 7.0)
    assert np.allclose(wrench_flu_to_frd(w), [1, -2, -3, 4, -5, -6])
    # a left (FLU +y) force is a negative FRD y force; a nose-left yaw is negative in FRD
    assert wrench_flu_to_frd(np.array([0, 1.0, 0, 0, 0, 1.0]))[[1, 5]].tolist() == [-1.0, -1.0]


def test_spin_names() -> None:
    assert spin_name(-1) == "ccw" and spin_name(1) == "cw"
