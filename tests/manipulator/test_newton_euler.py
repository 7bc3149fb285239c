"""Iterative Newton–Euler base reactions (App. B): hand-computed statics and pinocchio's RNEA."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.conventions import GRAVITY_M_S2, euler_zyx_to_matrix
from studio.design import load
from studio.manipulator.arm import arm_model, link_frames
from studio.manipulator.newton_euler import (
    BodyMotion,
    base_wrench,
    newton_euler,
    static_base_wrench,
)
from studio.manipulator.pin_model import build_model, rnea_base_wrench

PROTO = load("prototype")
M = PROTO.manipulator
ARM = arm_model(PROTO)
G = GRAVITY_M_S2
NO_GRAVITY = BodyMotion(gravity=np.zeros(3))


def _stretched_com_x() -> np.ndarray:
    """Body-frame x of each row's CoM with the arm stretched forward (q = 0), by hand."""
    reach = np.cumsum(M.dh_a_m)  # frame i origin lies at x = a_0 + … + a_{i−1}
    com_x = np.reshape(M.link_com_m, (-1, 3))[:, 0]  # x_i points forward for every row at q = 0
    return reach + com_x


def test_stretched_arm_weight_and_pitch_moment() -> None:
    w = static_base_wrench(PROTO, np.zeros(4))
    m = np.array(M.link_mass_kg)
    assert w[:3] == pytest.approx([0.0, 0.0, -0.621 * G], abs=1e-12)
    # The weight hangs forward of the origin: nose-down pitch (+τy in FLU), no roll or yaw.
    assert w[4] == pytest.approx(G * float(m @ _stretched_com_x()), abs=1e-12)
    assert w[4] == pytest.approx(G * (0.1296 * 0.065 + 0.1246 * 0.165 + 0.1526 * 0.245), abs=1e-12)
    assert w[3] == pytest.approx(0.0, abs=1e-12) and w[5] == pytest.approx(0.0, abs=1e-12)


def test_hanging_arm_has_no_moment() -> None:
    w = static_base_wrench(PROTO, np.radians([0.0, 90.0, 0.0, 0.0]))
    assert w == pytest.approx([0.0, 0.0, -0.621 * G, 0.0, 0.0, 0.0], abs=1e-12)


def test_payload_adds_its_weight_at_the_tool() -> None:
    extra = static_base_wrench(PROTO, np.zeros(4), payload_kg=0.5) - static_base_wrench(
        PROTO, np.zeros(4), payload_kg=0.0)
    reach = sum(M.dh_a_m)
    assert extra == pytest.approx([0, 0, -0.5 * G, 0, 0.5 * G * reach, 0], abs=1e-12)


@pytest.mark.parametrize(("force_body", "moment"), [
    ((0.0, 0.0, 10.0), (0.0, -10.0 * 0.28, 0.0)),  # lift the tool: 10 N at 0.28 m lever
    ((-5.0, 0.0, 0.0), (0.0, 5.0 * 0.095, 0.0)),  # a wall pushes back 0.095 m below the body
    ((0.0, 4.0, 0.0), (4.0 * 0.095, 0.0, 4.0 * 0.28)),
])
def test_tool_force_reaches_the_body_at_its_lever(force_body: tuple, moment: tuple) -> None:
    tool = link_frames(PROTO, np.zeros(4))[-1]
    assert tool[:3, 3] == pytest.approx([0.28, 0.0, -0.095])
    f_tool = tool[:3, :3].T @ np.array(force_body)
    w = base_wrench(PROTO, np.zeros(4), body=NO_GRAVITY, tool_wrench=[*f_tool, 0, 0, 0],
                    payload_kg=0.0)
    assert w[:3] == pytest.approx(force_body, abs=1e-12)
    assert w[3:] == pytest.approx(moment, abs=1e-12)


def test_yaw_spin_pulls_the_body_outward() -> None:
    rate = 3.0
    w = base_wrench(PROTO, np.zeros(4), body=BodyMotion(angular_velocity=[0, 0, rate],
                                                        gravity=np.zeros(3)))
    m = np.array(M.link_mass_kg)
    assert w[0] == pytest.approx(rate**2 * float(m @ _stretched_com_x()), rel=1e-12)
    assert w[1] == pytest.approx(0.0, abs=1e-12) and w[2] == pytest.approx(0.0, abs=1e-12)


def test_climbing_is_like_heavier_gravity() -> None:
    q = np.radians([-30.0, 40.0, 20.0, -10.0])
    climbing = base_wrench(PROTO, q, body=BodyMotion(linear_acceleration=[0, 0, 2.0]))
    heavier = static_base_wrench(PROTO, q, gravity=[0, 0, -G - 2.0])
    assert climbing == pytest.approx(heavier, abs=1e-12)


def test_point_mass_estimator_ignores_link_inertia() -> None:
    q = np.radians([-45.0, 45.0, 30.0, 0.0])
    qdd = np.array([4.0, -3.0, 2.0, 5.0])
    full = base_wrench(PROTO, q, qdd=qdd, body=NO_GRAVITY)
    point = base_wrench(PROTO, q, qdd=qdd, body=NO_GRAVITY, point_mass=True)
    assert full[:3] == pytest.approx(point[:3], abs=1e-12)  # forces do not see rotational inertia
    assert not np.allclose(full[3:], point[3:], atol=1e-6)
    flat = dataclasses.replace(ARM, inertias=np.zeros_like(ARM.inertias))
    assert base_wrench(flat, q, qdd=qdd, body=NO_GRAVITY) == pytest.approx(point, abs=1e-14)
    assert static_base_wrench(PROTO, q) == pytest.approx(
        base_wrench(PROTO, q, point_mass=True), abs=1e-12)


def test_joint_torques_match_fixed_base_rnea() -> None:
    rng = np.random.default_rng(3)
    model = build_model(ARM)
    data = model.createData()
    for _ in range(5):
        q, qd, qdd = rng.normal(size=(3, 4))
        tau = pin.rnea(model, data, q, qd, qdd)
        ours = newton_euler(ARM, q, qd, qdd, payload_kg=0.0).joint_torques
        assert np.abs(ours - tau).max() < 1e-9


def test_bad_shapes_are_explained() -> None:
    with pytest.raises(ValueError, match=r"q must have shape \(4,\)"):
        base_wrench(PROTO, np.zeros(3))
    with pytest.raises(ValueError, match="tool_wrench must be 6 numbers"):
        base_wrench(PROTO, tool_wrench=[1.0, 2.0])
    with pytest.raises(ValueError, match="angular_velocity must be 3 finite"):
        BodyMotion(angular_velocity=[0.0, np.nan, 0.0])


def test_at_rest_with_attitude_tilts_gravity() -> None:
    r = euler_zyx_to_matrix(0.2, -0.1, 0.7)
    assert BodyMotion.at_rest(r).gravity == pytest.approx(r.T @ [0, 0, -G])


vec3 = st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3).map(np.array)
vec4 = st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4).map(np.array)
vec6 = st.lists(st.floats(-20.0, 20.0), min_size=6, max_size=6).map(np.array)


@settings(max_examples=60, deadline=None)
@given(q=vec4, qd=vec4, qdd=vec4, w=vec3, dw=vec3, a=vec3, g=vec3, v=vec3, ext=vec6,
       payload=st.sampled_from([0.0, 0.3]), point=st.booleans())
def test_newton_euler_equals_pinocchio_rnea(q, qd, qdd, w, dw, a, g, v, ext, payload,
                                             point) -> None:
    arm = dataclasses.replace(ARM, payload_kg=payload)
    if point:
        arm = dataclasses.replace(arm, inertias=np.zeros_like(arm.inertias))
    ours = base_wrench(arm, q, qd, qdd, body=BodyMotion(w, dw, a, g), tool_wrench=ext,
                       point_mass=point)
    ref = rnea_base_wrench(arm, q, qd, qdd, angular_velocity=w, angular_acceleration=dw,
                           linear_acceleration=a, gravity=g, tool_wrench=ext, linear_velocity=v)
    assert np.abs(ours - ref).max() < 1e-9


def test_cross_check_holds_for_a_tilted_mount_and_generic_axes() -> None:
    rng = np.random.default_rng(7)
    mount = np.eye(4)
    mount[:3, :3] = euler_zyx_to_matrix(0.3, -0.4, 1.1)
    mount[:3, 3] = [0.02, -0.03, -0.06]
    axes = rng.normal(size=ARM.axes.shape)
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    arm = dataclasses.replace(ARM, mount=mount, axes=axes)
    for _ in range(10):
        q, qd, qdd = rng.normal(size=(3, 4))
        w, dw, a, g = rng.normal(size=(4, 3))
        ext = rng.normal(size=6)
        ours = base_wrench(arm, q, qd, qdd, body=BodyMotion(w, dw, a, g), tool_wrench=ext)
        ref = rnea_base_wrench(arm, q, qd, qdd, angular_velocity=w, angular_acceleration=dw,
                               linear_acceleration=a, gravity=g, tool_wrench=ext)
        assert np.abs(ours - ref).max() < 1e-9
