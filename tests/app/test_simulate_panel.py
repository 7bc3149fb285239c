"""The Simulate panel: its helpers and job without a browser, then one run in Chromium."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pytest

from studio.app.panels.simulate import (
    SimulatePanel,
    SimulationJob,
    chart_data,
    decimate,
    sample_at,
    verdict_html,
)
from studio.design import load
from studio.scenarios import run_scenario

from .conftest import open_studio


def test_decimate_keeps_ends_and_bounds_the_count():
    assert decimate(10, 600).tolist() == list(range(10))
    k = decimate(10_001, 600)
    assert k[0] == 0 and k[-1] == 10_000 and len(k) <= 600
    assert np.all(np.diff(k) > 0)


def test_sample_at_clamps_and_picks_the_previous_sample():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    assert sample_at(t, -1.0) == 0
    assert sample_at(t, 0.15) == 1
    assert sample_at(t, 0.2) == 2
    assert sample_at(t, 9.0) == 3


def test_chart_data_and_verdict():
    result = run_scenario(load("prototype"), "gust", duration_s=6.0)
    data = chart_data(result)
    n = result.sim.t.size
    assert len(data["position"]) == 7 and len(data["attitude"]) == 7
    assert len(data["rotors"]) == 1 + 6 + 2 and len(data["wrench"]) == 7
    assert all(a.shape == data["position"][0].shape for a in data["rotors"])
    assert data["position"][0][-1] == result.sim.t[-1] and len(data["position"][0]) <= min(n, 600)
    np.testing.assert_allclose(data["rotors"][-1], 750.0)
    page = verdict_html(result)
    assert "data-passed='true'" in page and "PASSED" in page and "max_tilt_deg" in page
    assert "earlier version" in verdict_html(result, stale=True)


def test_job_runs_in_the_background_and_can_be_cancelled():
    job = SimulationJob(load("prototype"), "seed-6.3", 5.0).start()
    assert job.done.wait(60)
    assert job.error is None and job.result is not None and job.result.passed
    assert job.progress == 1.0
    slow = SimulationJob(load("prototype"), "cog-estimation", 600.0)
    slow.cancel()  # cancelled before its first progress report
    slow.start()
    assert slow.done.wait(60)
    assert slow.result is None and slow.error == "cancelled"
    refused = SimulationJob(load("hexa-x"), "forward-saturation", None).start()
    assert refused.done.wait(60)
    assert "fully-actuated" in (refused.error or "")


def _panel(studio: Any) -> SimulatePanel:
    session = studio.wait_for_sessions(1)[0]
    return next(p for p in session.panels if isinstance(p, SimulatePanel))


@pytest.mark.browser
def test_run_plot_and_play_back_in_the_browser(browser: Any, studio: Any) -> None:
    page_info = open_studio(browser, studio.url)
    page = page_info.page
    try:
        page.get_by_role("tab", name="Simulate").click(force=True)  # may sit in the overflow
        page.get_by_role("button", name="Run").click()
        page.wait_for_selector("#simulate-verdict[data-passed]", timeout=90_000)
        assert page.locator("#simulate-verdict").get_attribute("data-passed") == "true"
        assert page.get_by_text("Rotor speeds (rad/s) with limits", exact=False).count() >= 1
        panel = _panel(studio)
        result = panel._result
        assert result is not None and result.name == "seed-6.3"
        end = result.sim.states[-1, 0:3]
        panel.speed.value = "10×"
        page.get_by_role("button", name="Play").click()
        deadline = time.time() + 30
        while time.time() < deadline and not panel._playing.is_set():
            time.sleep(0.05)  # the click reaches the server
        while time.time() < deadline and panel._playing.is_set():
            time.sleep(0.05)  # 8 s of flight at 10× take 0.8 s
        assert not panel._playing.is_set()
        assert panel.time_slider.value == pytest.approx(result.sim.t[-1], abs=0.01)
        np.testing.assert_allclose(panel._vehicle.position, end, atol=1e-6)
        # an edit after the run marks the results as stale
        session = studio.wait_for_sessions(1)[0]
        assert session.edit("body", mass_kg=3.3)
        page.wait_for_selector(".simulate-stale", timeout=30_000)
        assert page_info.errors == []
    finally:
        page.close()
