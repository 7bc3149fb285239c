"""Static hover with the arm, CoG workspace, and the report block (seed Fig 5.1–5.2)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest

from studio.conventions import GRAVITY_M_S2
from studio.design import load, with_changes
from studio.design.manipulator import Manipulator
from studio.manipulator.arm import arm_model, link_frames
from studio.manipulator.hover import gravity_wrench, hover_check
from studio.manipulator.newton_euler import static_base_wrench
from studio.manipulator.report import manipulator_report
from studio.manipulator.workspace import sample_joint_space, workspace

PROTO = load("prototype")
G = GRAVITY_M_S2
HANGING = np.radians([0.0, 90.0, 0.0, 0.0])


def _hanging_payload_limit() -> float:
    """Hand: arm straight down, CoG on the z axis → all six rotors share the weight equally.

    6·b·cos β·ω_max² = (m_body + m_arm + m_payload)·g.
    """
    b, top = PROTO.rotor.thrust_coeff, PROTO.rotor.max_speed_rad_s**2
    return 6 * b * math.cos(math.radians(30.0)) * top / G - 3.188 - 0.621


def test_feasibility_flips_at_the_predicted_payload() -> None:
    limit = _hanging_payload_limit()
    assert limit == pytest.approx(5.133, abs=1e-3)
    below = workspace(PROTO, joint_positions=HANGING, payload_kg=limit - 1e-6)
    above = workspace(PROTO, joint_positions=HANGING, payload_kg=limit + 1e-6)
    assert below.feasible.dtype == bool
    assert below.feasible[0] and not above.feasible[0]
    assert below.margin[0] == pytest.approx(0.0, abs=1e-6)
    hanging = with_changes(PROTO, "manipulator", joint_positions_deg=[0.0, 90.0, 0.0, 0.0])
    assert manipulator_report(hanging)["max_payload_kg"] == pytest.approx(limit, rel=1e-9)


def test_hanging_hover_speeds_are_equal() -> None:
    hanging = with_changes(PROTO, "manipulator", joint_positions_deg=[0.0, 90.0, 0.0, 0.0])
    check = hover_check(hanging, static_base_wrench(hanging))
    w2 = (3.188 + 0.621) * G / (6 * PROTO.rotor.thrust_coeff * math.cos(math.radians(30)))
    assert check.squared_speeds == pytest.approx([w2] * 6, rel=1e-9)
    assert check.margin == pytest.approx(w2 / PROTO.rotor.max_speed_rad_s**2, rel=1e-9)
    assert check.feasible


def test_workspace_agrees_with_newton_euler() -> None:
    ws = workspace(PROTO, samples=50, payload_kg=0.4, seed=5)
    arm = arm_model(PROTO)
    for q, need in zip(ws.joint_positions[:10], ws.required_wrench[:10], strict=True):
        body = gravity_wrench(PROTO.body.mass_kg, PROTO.body.cog_offset_m)
        expect = -(body + static_base_wrench(arm, q, payload_kg=0.4))
        assert need == pytest.approx(expect, abs=1e-10)
    assert np.allclose(ws.tool_positions, link_frames(arm, ws.joint_positions)[:, -1, :3, 3])
    # Composite CoG: its weight reproduces the required force and moment.
    assert np.allclose(-gravity_wrench(ws.composite_mass_kg, ws.composite_cog), ws.required_wrench)


def test_samples_respect_the_joint_limits() -> None:
    arm = arm_model(PROTO)
    q = sample_joint_space(arm, 5000, seed=1)
    assert q.shape == (5000, 4)
    assert np.all(q >= arm.lower) and np.all(q <= arm.upper)
    assert np.all(q.min(axis=0) < arm.lower + 0.01 * (arm.upper - arm.lower))
    assert np.array_equal(q, sample_joint_space(arm, 5000, seed=1))
    with pytest.raises(ValueError, match="positive number"):
        sample_joint_space(arm, 0)


def test_heavier_payload_shrinks_the_feasible_region() -> None:
    fractions = [workspace(PROTO, samples=4000, payload_kg=m).feasible_fraction
                 for m in (0.0, 2.0, 3.5, 5.0)]
    assert fractions[0] == 1.0
    assert all(a >= b for a, b in itertools.pairwise(fractions))
    assert fractions[-1] < 0.2


def test_tool_force_on_the_axis_only_changes_thrust() -> None:
    ws = workspace(PROTO, joint_positions=HANGING, payload_kg=0.0, tool_force_n=[0.0, 0.0, 8.0])
    total = (3.188 + 0.621) * G
    assert ws.required_wrench[0] == pytest.approx([0, 0, total - 8.0, 0, 0, 0], abs=1e-10)


def test_an_under_actuated_airframe_cannot_hold_a_lateral_tool_force() -> None:
    quad = dataclasses.replace(load("quad-x"), manipulator=Manipulator())
    free = workspace(quad, samples=200, payload_kg=0.0)
    pushing = workspace(quad, samples=200, payload_kg=0.0, tool_force_n=[-2.0, 0.0, 0.0])
    assert free.feasible.all()
    assert not pushing.feasible.any()
    full = workspace(PROTO, samples=200, payload_kg=0.0, tool_force_n=[-2.0, 0.0, 0.0])
    assert full.feasible.all()  # the tilted hexrotor pushes forward without tilting


def test_report_block() -> None:
    rep = manipulator_report(PROTO)
    json.dumps(rep)  # plain JSON types only
    assert rep["present"] is True
    assert rep["base_wrench"] == pytest.approx(list(static_base_wrench(PROTO)), abs=1e-8)
    assert rep["base_wrench"][2] == pytest.approx(-0.621 * G, abs=1e-8)
    assert rep["hover_feasible"] is True and 0.0 < rep["hover_margin"] < 0.5
    assert rep["composite_mass_kg"] == pytest.approx(3.809)
    heavy = with_changes(PROTO, "manipulator", payload_kg=rep["max_payload_kg"] + 0.01)
    assert manipulator_report(heavy)["hover_feasible"] is False
    light = with_changes(PROTO, "manipulator", payload_kg=rep["max_payload_kg"] - 0.01)
    assert manipulator_report(light)["hover_feasible"] is True
    bare = manipulator_report(load("quad-x"))
    assert bare["present"] is False and bare["base_wrench"] == [0.0] * 6


def test_bad_workspace_inputs() -> None:
    with pytest.raises(ValueError, match="payload_kg must be >= 0"):
        workspace(PROTO, samples=10, payload_kg=-1.0)
    with pytest.raises(ValueError, match="tool_force_n must be 3 numbers"):
        workspace(PROTO, samples=10, tool_force_n=[1.0])
