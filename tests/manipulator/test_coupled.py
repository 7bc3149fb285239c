"""Coupled flight with the arm (§6.3.2) and the ``arm-reaction`` scenario (short runs)."""

from __future__ import annotations

import numpy as np
import pytest

from studio.cli.main import main
from studio.conventions import GRAVITY_M_S2
from studio.design import load
from studio.manipulator.coupled import coupled_flight, min_jerk
from studio.manipulator.newton_euler import static_base_wrench
from studio.scenarios import SCENARIOS, ScenarioError, run_scenario
from studio.scenarios.output import csv_columns, csv_text

PROTO = load("prototype")
START = np.zeros(4)


@pytest.fixture(scope="module")
def runs() -> dict:
    common = {"duration_s": 1.6, "move_start_s": 0.1, "move_duration_s": 0.6}
    return {ff: coupled_flight(PROTO, feedforward=ff, **common) for ff in ("none", "estimate")}


def test_min_jerk_blend() -> None:
    t = np.linspace(0.0, 2.0, 2001)
    s, ds, dds = min_jerk(t, 0.5, 1.0)
    assert s[0] == 0.0 and s[-1] == 1.0 and s[1000] == pytest.approx(0.5)
    assert np.allclose(np.gradient(s, t), ds, atol=2e-3)
    assert np.allclose(np.gradient(ds, t), dds, atol=2e-2)


def test_a_still_arm_weighs_its_static_wrench() -> None:
    run = coupled_flight(PROTO, joint_target_rad=START, duration_s=0.3, move_start_s=0.1,
                         move_duration_s=0.1)
    static = static_base_wrench(PROTO, START)
    assert static[2] == pytest.approx(-0.621 * GRAVITY_M_S2)
    assert np.abs(run.true_reaction - static).max() < 2e-3
    assert np.abs(run.estimated_reaction - static).max() < 2e-3
    assert run.failure is None and run.position_error_max_m < 1e-3


def test_servos_reach_the_seed_pose(runs: dict) -> None:
    final = runs["estimate"].joint_positions[-1]
    assert np.degrees(final[:3]) == pytest.approx([-45.0, 45.0, 30.0], abs=1.0)


def test_estimate_follows_the_true_reaction(runs: dict) -> None:
    run = runs["estimate"]
    peak = np.abs(run.true_reaction).max(axis=0)
    err = np.abs(run.reaction_error).max(axis=0)
    assert peak[2] > 6.0  # the arm's weight dominates Fz
    assert err[:3].max() < 0.05 * peak[:3].max() and err[3:].max() < 0.05 * peak[3:].max()
    # The motion makes dynamic reactions beyond the static weight.
    static = static_base_wrench(PROTO, run.joint_positions[-1])
    assert np.abs(run.true_reaction - static).max() > 0.05


def test_feeding_the_estimate_forward_improves_tracking(runs: dict) -> None:
    blind, fed = runs["none"], runs["estimate"]
    assert blind.failure is None and fed.failure is None
    assert fed.position_error_rms_m * 5 < blind.position_error_rms_m
    assert fed.attitude_error_rms_rad * 2 < blind.attitude_error_rms_rad


def test_coupled_inputs_are_checked() -> None:
    with pytest.raises(ValueError, match="feedforward"):
        coupled_flight(PROTO, feedforward="perfect", duration_s=0.1)
    with pytest.raises(ValueError, match="within the joint limits"):
        coupled_flight(PROTO, joint_target_rad=[0.0, -1.0, 0.0, 0.0], duration_s=0.1)
    with pytest.raises(ValueError, match="no \\[manipulator\\]"):
        coupled_flight(load("hexa-x"), duration_s=0.1)


def test_scenario_is_registered_and_runs() -> None:
    assert "arm-reaction" in SCENARIOS
    result = run_scenario(PROTO, "arm-reaction", duration_s=2.0)
    s = result.summary
    assert result.passed, s
    assert s["position_improvement_factor"] >= 2.0
    assert s["reaction_axes"] == ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
    assert len(result.extra_figures()) == 4
    text = csv_text(result.sim)
    assert text.splitlines()[0].split(",") == csv_columns(6)
    assert len(text.splitlines()) == result.sim.t.size + 1


def test_scenario_refuses_designs_without_an_arm(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(ScenarioError, match="needs a design with a \\[manipulator\\]"):
        run_scenario(load("hexa-x"), "arm-reaction")
    with pytest.raises(ScenarioError, match="needs at least"):
        run_scenario(PROTO, "arm-reaction", duration_s=1.0)
    assert main(["simulate", "hexa-x", "--scenario", "arm-reaction", "--no-plots"]) == 2
    assert "[manipulator]" in capsys.readouterr().err


def test_payload_is_carried_by_truth_and_estimate() -> None:
    from studio.design import with_changes

    heavy = with_changes(PROTO, "manipulator", payload_kg=0.3)
    run = coupled_flight(heavy, joint_target_rad=START, duration_s=0.2, move_start_s=0.05,
                         move_duration_s=0.1)
    static = static_base_wrench(heavy, START)
    assert static[2] == pytest.approx(-(0.621 + 0.3) * GRAVITY_M_S2)
    assert np.abs(run.true_reaction - static).max() < 2e-3
    assert np.abs(run.estimated_reaction - static).max() < 2e-3
