"""Each scenario's pass/fail criterion, at short durations, plus failure detection and outputs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from studio.design import load, with_changes
from studio.scenarios import ScenarioError, run_scenario, scenario_names
from studio.scenarios.output import csv_columns, csv_text, summary_json
from studio.simulate import simulate


def test_names():
    assert scenario_names()[:5] == ["seed-6.3", "translate-flat", "forward-saturation",
                                "cog-estimation", "gust"]


def test_seed_63_tracks_inside_rotor_limits():
    r = run_scenario(load("prototype"), "seed-6.3", duration_s=5.0)
    s = r.summary
    assert r.passed, s
    assert s["steady_state_position_error_m"] < 0.01
    assert s["steady_state_attitude_error_rad"] < math.radians(0.5)
    assert min(s["min_rotor_speed_rad_s"]) > 0 and max(s["peak_rotor_speed_rad_s"]) < 750
    # non-zero roll/pitch in position hold: the rotor speeds differ at steady state (Fig 6.13)
    speeds = np.array(s["steady_state_rotor_speeds_rad_s"])
    assert speeds.max() - speeds.min() > 50.0
    # and the hold needs planar force (Fig 6.14)
    assert abs(s["steady_state_wrench"][0]) > 0.5 and abs(s["steady_state_wrench"][1]) > 0.5


def test_seed_63_parallel_tracks_position_and_yaw():
    r = run_scenario(load("hexa-x"), "seed-6.3", duration_s=5.0)
    assert r.passed, r.summary
    assert r.summary["tracked"] == "x, y, z, yaw"


def test_translate_flat_fa_stays_level_parallel_tilts():
    fa = run_scenario(load("prototype"), "translate-flat", duration_s=5.0)
    par = run_scenario(load("hexa-x"), "translate-flat", duration_s=5.0)
    assert fa.passed and par.passed, (fa.summary, par.summary)
    assert fa.summary["mode"] == "fully_act" and par.summary["mode"] == "stabilize"
    assert fa.summary["max_tilt_deg"] < 0.01
    assert par.summary["max_tilt_deg"] > 3.0
    assert fa.summary["max_lateral_force_n"] > 1.0 and par.summary["max_lateral_force_n"] == 0


def test_forward_saturation_reproduces_tan2beta_over_4():
    r = run_scenario(load("prototype"), "forward-saturation", duration_s=6.0)
    s = r.summary
    assert r.passed, s
    assert s["rotors_predicted_to_saturate"] == [2, 5]
    assert s["rotors_at_zero_at_end"] == [2, 5]
    assert s["epsilon_theory_tan2beta_over_4"] == pytest.approx(1 / 12)
    assert s["epsilon_measured"] == pytest.approx(1 / 12, rel=0.03)
    assert s["fz_at_onset_n"] == pytest.approx(11.2, rel=0.01)
    assert s["seed_measured_error_vs_theory"] == pytest.approx(0.0508, abs=5e-4)  # erratum 1


def test_cog_estimation_converges():
    r = run_scenario(load("prototype"), "cog-estimation", duration_s=6.0)
    s = r.summary
    assert r.passed, s
    np.testing.assert_allclose(s["final_estimate_m"][:2], s["true_cog_offset_m"][:2], atol=1e-3)
    assert s["convergence_time_5pct_s"] < 3.0
    # the seed's offset does not fit the prototype at hover (< 0.91·P_C*), so it is scaled
    assert 0.85 < s["feasible_fraction_of_seed_offset"] < 0.95
    assert s["cog_scale_used"] == pytest.approx(0.45)


def test_gust_rejected_without_tilting():
    r = run_scenario(load("prototype"), "gust", duration_s=6.0)
    s = r.summary
    assert r.passed, s
    assert s["max_tilt_deg"] < 0.01
    assert s["max_position_deviation_m"] > 0.01  # the gust was felt
    assert s["steady_state_lateral_force_n"] == pytest.approx(-5.0, rel=0.01)


def test_gust_parallel_must_bank():
    r = run_scenario(load("hexa-x"), "gust", duration_s=8.0)
    assert r.passed, r.summary
    assert r.summary["max_tilt_deg"] > 5.0


@pytest.mark.parametrize("name", ["forward-saturation", "cog-estimation"])
def test_fa_only_scenarios_refuse_parallel_designs(name):
    with pytest.raises(ScenarioError, match="fully-actuated"):
        run_scenario(load("quad-x"), name)


def test_unknown_scenario_and_short_duration():
    with pytest.raises(ScenarioError, match=r"valid scenarios: seed-6\.3"):
        run_scenario(load("prototype"), "loop")
    with pytest.raises(ScenarioError, match="at least 4 s"):
        run_scenario(load("prototype"), "seed-6.3", duration_s=2.0)


def test_overweight_design_fails_with_pinned_rotors():
    heavy = with_changes(load("prototype"), "body", mass_kg=12.0)
    sim = simulate(heavy, duration_s=1.0)
    assert not sim.ok
    assert "pinned" in sim.failure


def test_too_slow_motors_tip_over_with_a_message():
    sluggish = with_changes(load("prototype"), "rotor", time_constant_s=0.3)
    r = run_scenario(sluggish, "seed-6.3", duration_s=5.0)
    assert not r.passed
    assert "tipped over" in r.summary["failure"]
    assert r.sim.t[-1] < 5.0  # stopped at the failure


def test_csv_and_json_outputs():
    r = run_scenario(load("prototype"), "gust", duration_s=6.0)
    text = csv_text(r.sim)
    lines = text.splitlines()
    assert lines[0] == ("t,x,y,z,roll,pitch,yaw,vx,vy,vz,p,q,r,omega_1,omega_2,omega_3,omega_4,"
                        "omega_5,omega_6,Fx,Fy,Fz,Mx,My,Mz")
    assert csv_columns(4)[13:17] == ["omega_1", "omega_2", "omega_3", "omega_4"]
    rows = np.loadtxt(lines[1:], delimiter=",")
    assert rows.shape == (r.sim.t.size, 25)
    np.testing.assert_allclose(rows[:, 0], r.sim.t)
    np.testing.assert_allclose(rows[-1, 1:4], r.sim.states[-1, :3], atol=1e-9)
    np.testing.assert_allclose(rows[:, 19:25], r.sim.wrench, rtol=1e-8, atol=1e-8)
    doc = json.loads(summary_json(r))
    assert doc["scenario"] == "gust" and doc["passed"] is True
    assert len(doc["peak_rotor_speed_rad_s"]) == 6


def test_runs_are_deterministic():
    a = run_scenario(load("prototype"), "cog-estimation", duration_s=5.0)
    b = run_scenario(load("prototype"), "cog-estimation", duration_s=5.0)
    assert np.array_equal(a.sim.states, b.sim.states)
    assert np.array_equal(a.sim.cog_estimate, b.sim.cog_estimate)
