"""Simulate charts (issue 13): empty with a hint before a run, a minimum span in their unit,
a playback time cursor, and summary values in the user's words."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.app import sim_charts
from studio.app.panels.simulate import SimulatePanel, verdict_html
from studio.design import load
from studio.scenarios import run_scenario

from .test_simulate_panel import _ServerSession, server_session  # noqa: F401 (fixture)


def _charts(panel: SimulatePanel) -> list:
    return [panel.position_plot, panel.attitude_plot, panel._rotor_plot, panel.wrench_plot]


@pytest.fixture(scope="module")
def gust():
    return run_scenario(load("prototype"), "gust", duration_s=5.0)


def test_charts_are_empty_with_a_hint_before_a_run_then_scaled_with_a_cursor(
        server_session: _ServerSession, gust) -> None:  # noqa: F811
    panel = SimulatePanel()
    panel.build(server_session)
    for chart in _charts(panel):
        assert chart.title.endswith(sim_charts.HINT)
        assert all(np.isnan(series).all() for series in chart.data[1:])  # no placeholder line
    panel._show(gust)
    for chart in _charts(panel):
        assert not chart.title.endswith(sim_charts.HINT)
        assert chart.series[-1]["label"] == sim_charts.CURSOR_LABEL
    # the gust attitude is float noise (1e-15 rad): drawn over at least 1°, centred on it
    assert np.abs(gust.sim.euler).max() < 1e-9
    lo, hi = panel.attitude_plot.scales["y"]["range"]
    assert hi - lo >= math.radians(1.0) and lo < 0 < hi
    lo, hi = panel.position_plot.scales["y"]["range"]  # the gust moves it by > 1 cm: padded
    y = np.concatenate([gust.sim.states[:, 0:3].ravel(), gust.sim.reference.position.ravel()])
    assert lo < y.min() and y.max() < hi and hi - lo < 1.2 * np.ptp(y)
    assert panel.position_plot.scales["x"]["range"] == [0.0, pytest.approx(gust.sim.t[-1])]

    # the cursor: a vertical line at the scrubbed time, every other series unchanged
    panel.time_slider.value = 2.0
    panel._scrub()
    for chart in _charts(panel):
        x, cursor = chart.data[0], chart.data[-1]
        at = np.flatnonzero(np.isfinite(cursor))
        assert at.size == 2 and np.all(x[at] == 2.0) and cursor[at[0]] < cursor[at[1]]
        assert np.all(np.diff(x) >= 0)
    assert panel._charts.time_s == 2.0
    assert not panel._charts.cursor(3.0, throttle=True)  # throttled right after a move
    assert panel._charts.cursor(3.0)
    panel.close(server_session)


def test_with_cursor_inserts_two_samples_and_keeps_the_lines():
    x = np.array([0.0, 1.0, 2.0])
    data = (x, np.array([0.0, 10.0, 20.0]))
    out = sim_charts.with_cursor(data, 0.5, y_extent=(-1.0, 1.0))
    np.testing.assert_array_equal(out[0], [0.0, 0.5, 0.5, 1.0, 2.0])
    np.testing.assert_array_equal(out[1], [0.0, 5.0, 5.0, 10.0, 20.0])
    np.testing.assert_array_equal(out[2], [np.nan, -1.0, 1.0, np.nan, np.nan])
    none = sim_charts.with_cursor(data, 5.0, y_extent=(-1.0, 1.0))  # outside the run
    assert none[0].size == 3 and np.isnan(none[2]).all()


@given(st.lists(st.floats(0, 100), min_size=2, max_size=30, unique=True),
       st.floats(0, 1), st.floats(-1e3, 1e3))
@settings(max_examples=100, deadline=None)
def test_with_cursor_keeps_every_original_sample(xs, where, offset):
    x = np.sort(np.array(xs))
    y = np.sin(x) + offset
    t = x[0] + where * (x[-1] - x[0])
    out = sim_charts.with_cursor((x, y), t, y_extent=(0.0, 1.0))
    keep = np.isnan(out[2])
    np.testing.assert_array_equal(out[0][keep], x)
    np.testing.assert_array_equal(out[1][keep], y)
    assert np.all(np.diff(out[0]) >= 0) and np.count_nonzero(~keep) == 2


def test_verdict_shows_words_not_python_values():
    result = run_scenario(load("prototype"), "seed-6.3", duration_s=5.0)
    page = verdict_html(result)
    assert "<td>yes</td>" in page  # rotors_inside_limits
    for python in ("<td>True</td>", "<td>False</td>", "<td>None</td>"):
        assert python not in page
