"""One browser test of the Simulate charts (issue 13): empty before a run (no placeholder
line), then the run's lines with the playback cursor at the scrubbed time."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import pytest

from studio.app import sim_charts
from studio.app.panels.simulate import SimulatePanel

from .conftest import open_studio

CHARTS_JS = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).map(u => ({
    title: u.chart.root.querySelector('.u-title')?.textContent || '',
    labels: u.chart.series.map(s => s.label),
    y: [u.chart.scales.y.min, u.chart.scales.y.max],
    data: u.chart.data.map(a => Array.from(a, v => (v == null || Number.isNaN(v)) ? null : v)),
}))"""


def _simulate_charts(page: Any) -> list[dict[str, Any]]:
    return [c for c in page.evaluate(CHARTS_JS) if sim_charts.CURSOR_LABEL in c["labels"]]


@pytest.mark.browser
def test_simulate_charts_empty_before_a_run_then_a_cursor(browser: Any, studio: Any) -> None:
    info = open_studio(browser, studio.url)
    page = info.page
    try:
        page.get_by_role("tab", name="Simulate").click()
        page.get_by_role("button", name="Run").wait_for(state="visible")
        page.wait_for_function(f"() => ({CHARTS_JS})().length >= 4", timeout=30_000)
        before = _simulate_charts(page)
        assert len(before) == 4
        for chart in before:
            assert chart["title"].endswith(sim_charts.HINT)
            assert all(v is None for series in chart["data"][1:] for v in series)
        session = studio.wait_for_sessions(1)[0]
        panel = next(p for p in session.panels if isinstance(p, SimulatePanel))
        panel.scenario.value = "gust"
        panel.duration.value = 5.0
        page.get_by_role("button", name="Run").click()
        page.wait_for_selector("#simulate-verdict[data-passed]", timeout=90_000)
        panel.time_slider.value = 2.0
        panel._scrub()
        deadline = time.time() + 20
        charts: list[dict[str, Any]] = []
        while time.time() < deadline:
            charts = _simulate_charts(page)
            cursors = [[x for x, c in zip(ch["data"][0], ch["data"][-1], strict=True)
                        if c is not None] for ch in charts]
            if len(charts) == 4 and all(c == [2.0, 2.0] for c in cursors):
                break
            time.sleep(0.1)
        else:
            raise AssertionError(f"no cursor at t = 2 s: {[c['title'] for c in charts]}")
        assert all(not c["title"].endswith(sim_charts.HINT) for c in charts)
        for chart in charts:  # a drawn y axis (uPlot's own auto-range turns NaN with a cursor)
            low, high = chart["y"]
            assert low is not None and high is not None and low < high, chart["title"]
        shots = os.environ.get("STUDIO_TEST_SHOTS")
        if shots:
            Path(shots).mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(Path(shots, "simulate-cursor.png")), full_page=True)
        assert info.errors == []
    finally:
        page.close()
