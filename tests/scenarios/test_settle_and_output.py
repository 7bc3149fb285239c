"""Settling against the final set point (issue 13), chart minimum spans and the user-language
rendering of summary values in the scenario outputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.design import load
from studio.scenarios import run_scenario
from studio.scenarios.base import settle_time
from studio.scenarios.library import ATTITUDE_TOL_RAD, POSITION_TOL_M, SEED_63_T


@pytest.fixture(scope="module")
def seed63():
    return run_scenario(load("prototype"), "seed-6.3", duration_s=5.0)


def test_seed_63_settles_after_the_move_not_at_zero(seed63):
    s = seed63.summary
    ref = seed63.sim.reference.position
    # when the reference itself comes within the band of where it ends
    ref_arrival = settle_time(seed63.sim.t, np.linalg.norm(ref - ref[-1], axis=1), POSITION_TOL_M)
    assert ref_arrival is not None and ref_arrival > 2.0
    assert ref_arrival - 0.1 <= s["position_settle_time_s"] < SEED_63_T + 1.0
    assert 2.0 < s["attitude_settle_time_s"] < SEED_63_T + 1.0
    assert s["position_settle_band_m"] == POSITION_TOL_M
    assert s["attitude_settle_band_rad"] == pytest.approx(ATTITUDE_TOL_RAD)
    assert "final set point" in s["settle_time_definition"]
    # the old measure (against the moving reference) is kept under its own name
    assert s["position_tracking_settle_time_s"] < 0.5
    # after the settle time the vehicle really is within the band of the final position
    t = seed63.sim.t
    after = t >= s["position_settle_time_s"]
    final = np.array([0.25, 0.5, 1.0])
    assert np.linalg.norm(seed63.sim.states[after, :3] - final, axis=1).max() <= POSITION_TOL_M
    before = np.flatnonzero(t < s["position_settle_time_s"])[-1]
    assert np.linalg.norm(seed63.sim.states[before, :3] - final) > POSITION_TOL_M


def test_seed_63_parallel_reports_a_yaw_settle_time():
    s = run_scenario(load("hexa-x"), "seed-6.3", duration_s=5.0).summary
    assert 2.0 < s["yaw_settle_time_s"] < SEED_63_T + 1.0
    assert s["position_settle_time_s"] > 2.0
    assert "attitude_settle_time_s" not in s
    assert math.isclose(s["yaw_settle_band_rad"], math.radians(0.5))


@pytest.fixture(scope="module")
def gust():
    return run_scenario(load("prototype"), "gust", duration_s=5.0)


def test_gust_charts_have_a_minimum_span_not_float_noise(gust):
    from studio.scenarios.output import MIN_SPAN, _figures

    assert np.abs(gust.sim.euler).max() < 1e-9  # the attitude is float noise only
    pose, rotors, wrench = _figures(gust)[:3]
    lo, hi = pose.layout.yaxis2.range
    assert hi - lo == pytest.approx(math.radians(1.0))
    assert lo < 0.0 < hi
    lo, hi = wrench.layout.yaxis2.range  # the torques are float noise as well
    assert hi - lo == pytest.approx(MIN_SPAN["N·m"])
    # charts whose data spans more keep plotly's own scaling
    assert pose.layout.yaxis.range is None and rotors.layout.yaxis.range is None


def test_summary_html_speaks_the_users_language(gust):
    from studio.scenarios.output import plots_html

    page = plots_html(gust)
    assert "<th>passed</th><td>passed</td>" in page
    assert "<th>failure</th><td>—</td>" in page
    for python in ("<td>True</td>", "<td>False</td>", "<td>None</td>", "nan", "inf<"):
        assert python not in page.split("<h2>Summary</h2>")[1], python


def test_display_value():
    from studio.scenarios.output import display_value

    assert display_value("passed", True) == "passed" and display_value("passed", False) == "failed"
    assert display_value("failure", None) == "—"
    assert display_value("rotors_inside_limits", np.bool_(True)) == "yes"
    assert display_value("x", [1.0, None, 2]) == "1, —, 2"
    assert display_value("x", float("nan")) == "—"
    assert display_value("x", 0.123456789, digits=3) == "0.123"


@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=20),
       st.floats(1e-6, 1e3))
@settings(max_examples=200, deadline=None)
def test_y_range_covers_the_data_with_at_least_the_minimum_span(values, min_span):
    from studio.scenarios.output import y_range

    span = y_range([np.array(values)], min_span=min_span)
    lo, hi = min(values), max(values)
    if hi - lo >= min_span:
        assert span is None
    else:
        assert span is not None
        assert span[1] - span[0] == pytest.approx(min_span, rel=1e-6, abs=1e-9)
        tol = 1e-9 * max(1.0, abs(lo), abs(hi))
        assert span[0] <= lo + tol and hi - tol <= span[1]
