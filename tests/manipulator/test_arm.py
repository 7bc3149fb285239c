"""The [manipulator] section and forward kinematics of the DH arm (seed Table 5.1)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import tomli_w

from studio.design import DesignError, dumps, load, loads, with_changes
from studio.manipulator import arm_model, dh_transform, joint_positions_rad, link_frames

PROTO = load("prototype")
M = PROTO.manipulator


def _with(key: str, value: object) -> str:
    data = tomllib.loads(dumps(PROTO))
    data["manipulator"][key] = value
    return tomli_w.dumps(data)


def _problems(text: str) -> list[str]:
    with pytest.raises(DesignError) as info:
        loads(text)
    return [str(p) for p in info.value.problems]


def test_prototype_carries_the_seed_arm() -> None:
    assert M is not None
    assert M.arm_mass_kg == pytest.approx(0.621, abs=1e-9)
    assert M.row_count == 6 and M.joint_rows == (2, 3, 4, 5)
    # Table 5.1: α0 = π, α2 = π/2, a3/a4/a5 in rows 4–6, d1 in row 1.
    assert M.dh_alpha_deg == (180.0, 0.0, 90.0, 0.0, 0.0, 0.0)
    assert M.dh_a_m[:3] == (0.0, 0.0, 0.0) and M.dh_d_m[1:] == (0.0,) * 5
    assert M.mount_position_m[2] < 0.0
    assert load("quad-x").manipulator is None


def test_round_trip_keeps_the_arm() -> None:
    again = loads(dumps(PROTO))
    assert again == PROTO and again.manipulator == M


def test_dh_transform_matches_eq_b32() -> None:
    al, a, d, th = 0.3, 0.1, 0.05, -0.7
    t = dh_transform(al, a, d, th)
    ca, sa, ct, st = np.cos(al), np.sin(al), np.cos(th), np.sin(th)
    assert np.allclose(t[:3, 3], [a, -d * sa, d * ca])  # Eq B.3.3
    assert np.allclose(t[:3, :3], [[ct, -st, 0], [ca * st, ca * ct, -sa], [sa * st, sa * ct, ca]])


def test_zero_pose_is_stretched_forward_under_the_body() -> None:
    f = link_frames(PROTO, np.zeros(4))
    assert f.shape == (7, 4, 4)
    mount = np.array(M.mount_position_m)
    below = mount + np.array([0.0, 0.0, -M.dh_d_m[0]])
    reach = sum(M.dh_a_m)
    assert np.allclose(f[0, :3, 3], mount)
    assert np.allclose(f[-1, :3, 3], below + np.array([reach, 0.0, 0.0]))
    # Frame 1 is flipped by α0 = π: its z points down.
    assert np.allclose(f[1, :3, 2], [0.0, 0.0, -1.0])
    # Joint 3's axis (shoulder) is the body's y axis at zero yaw.
    assert np.allclose(f[3, :3, 2], [0.0, 1.0, 0.0])


def test_shoulder_down_hangs_the_arm_straight_down() -> None:
    f = link_frames(PROTO, np.radians([0.0, 90.0, 0.0, 0.0]))
    below = np.array(M.mount_position_m) + np.array([0.0, 0.0, -M.dh_d_m[0]])
    assert np.allclose(f[-1, :3, 3], below + np.array([0.0, 0.0, -sum(M.dh_a_m)]))


def test_yaw_joint_turns_the_stretched_arm_left() -> None:
    # θ2 turns about z1 = −z_body, so θ2 = −90° points the arm to the body's +y (left).
    f = link_frames(PROTO, np.radians([-90.0, 0.0, 0.0, 0.0]))
    assert f[-1, 1, 3] == pytest.approx(sum(M.dh_a_m))
    assert f[-1, 0, 3] == pytest.approx(0.0, abs=1e-12)


def test_batched_frames_equal_single() -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 1, (5, 2, 4))
    f = link_frames(PROTO, q)
    assert f.shape == (5, 2, 7, 4, 4)
    assert np.allclose(f[3, 1], link_frames(PROTO, q[3, 1]))
    rot = f[..., :3, :3]
    assert np.allclose(rot @ np.swapaxes(rot, -1, -2), np.eye(3), atol=1e-12)


def test_default_pose_is_the_designs() -> None:
    assert np.allclose(joint_positions_rad(PROTO), np.radians(M.joint_positions_deg))
    assert np.allclose(link_frames(PROTO), link_frames(PROTO, joint_positions_rad(PROTO)))
    with pytest.raises(ValueError, match="expected"):
        link_frames(PROTO, np.zeros(3))


def test_arm_model_is_cached_and_needs_a_section() -> None:
    assert arm_model(PROTO) is arm_model(loads(dumps(PROTO)))
    with pytest.raises(ValueError, match="no \\[manipulator\\]"):
        arm_model(load("quad-x"))


@pytest.mark.parametrize(("key", "value", "fragment"), [
    ("dh_a_m", [0.0, 0.1], "one value per DH row"),
    ("link_com_m", [0.0] * 5, "3 numbers per DH row"),
    ("link_inertia_kg_m2", [0.0] * 7, "6 numbers per DH row"),
    ("joint_rows", [3, 2], "strictly increasing"),
    ("joint_rows", [2, 3, 4, 9], "from 1 to 6"),
    ("joint_min_deg", [0.0, 0.0, 0.0], "one value per servo row"),
    ("joint_positions_deg", [0.0, -10.0, 0.0, 0.0], "outside its limits"),
    ("link_mass_kg", [0.1, -0.1, 0.1, 0.1, 0.1, 0.0], "masses in kg >= 0"),
    ("link_mass_kg", [0.0] * 6, "positive total mass"),
    ("payload_kg", -1.0, "from 0 to 100"),
    ("mount_position_m", [0.0, 0.0], "3 lengths"),
    ("dh_alpha_deg", "ninety", "angles in degrees"),
    ("link_inertia_kg_m2", [1e-4, 1e-4, 1e-3, 0, 0, 0] + [1e-5] * 3 + [0] * 3
     + [1e-5] * 3 + [0] * 3 + [1e-5] * 3 + [0] * 3 + [1e-5] * 3 + [0] * 3 + [0] * 6,
     "triangle inequality"),
    ("link_inertia_kg_m2", [1e-4, 1e-4, 1e-4, 1e-3, 0, 0] + [1e-5] * 3 + [0] * 3
     + [1e-5] * 3 + [0] * 3 + [1e-5] * 3 + [0] * 3 + [1e-5] * 3 + [0] * 3 + [0] * 6,
     "positive semi-definite"),
    ("elbow", 1.0, "unknown key"),
])
def test_bad_manipulator_values_are_named(key: str, value: object, fragment: str) -> None:
    problems = _problems(_with(key, value))
    assert any(p.startswith(f"manipulator.{key}") and fragment in p for p in problems), problems


def test_with_changes_validates_the_section() -> None:
    moved = with_changes(PROTO, "manipulator", joint_positions_deg=[0.0, 90.0, 0.0, 0.0])
    assert moved.manipulator.joint_positions_deg == (0.0, 90.0, 0.0, 0.0)
    with pytest.raises(DesignError, match="outside its limits"):
        with_changes(PROTO, "manipulator", joint_positions_deg=[0.0, 170.0, 0.0, 0.0])
