"""The Optimise tab in headless Chromium: a tiny search run from the page draws the front and
fills the table; a picked design loads as the current one and Undo returns to the start
design in one step. A 1280×720 screenshot of the tab with its front is checked for content
(``STUDIO_OPTIMISE_SHOTS=docs`` writes docs/optimise.png)."""

from __future__ import annotations

import io
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from studio.app.panels.optimise import TABLE_ROWS, OptimisePanel

from .conftest import field_input, open_studio

pytestmark = pytest.mark.browser

POINTS_JS = """() => Array.from(document.querySelectorAll('.js-plotly-plot')).filter(
    e => e.offsetParent !== null).map(e => e.querySelectorAll('.scatterlayer .point').length)"""


def _shot(page: Any, tmp_path: Path) -> np.ndarray:
    from PIL import Image

    folder = Path(os.environ.get("STUDIO_OPTIMISE_SHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    time.sleep(1.0)
    png = page.screenshot(path=str(folder / "optimise.png"))
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
    assert pixels.shape == (720, 1280, 3)
    assert pixels.std() > 20, "the page is (nearly) one colour"
    return pixels


def test_optimise_tab_runs_loads_a_design_and_undoes(browser: Any, studio: Any,
                                                     tmp_path: Path) -> None:
    sp = open_studio(browser, studio.url)
    page = sp.page
    try:
        page.set_viewport_size({"width": 1280, "height": 720})
        session = studio.wait_for_sessions(1)[-1]
        panel = next(p for p in session.panels if isinstance(p, OptimisePanel))
        base, base_hash = session.design, sp.status()["hash"]
        page.get_by_role("tab", name="Optimise").click()
        field_input(page, "Rotor counts").fill("6")  # a tiny search: n = 6 on a small grid
        deadline = time.monotonic() + 30
        while panel.counts.value != "6" and time.monotonic() < deadline:
            time.sleep(0.05)  # the typed text has reached the server before Run
        assert panel.counts.value == "6"
        panel.tilt.value = (20.0, 40.0)
        panel.span.value = (0.7, 0.8)
        page.get_by_role("button", name="Run").click()
        done = page.locator("#optimise-status", has_text="Pareto designs")
        done.wait_for(timeout=120_000)
        assert panel.job is not None and panel.job.done.is_set() and panel.result is not None
        res = panel.result
        assert panel.job.data["search"]["rotor_count"] == [6]
        assert page.get_by_role("button", name="Run").is_enabled()
        # the front is drawn: one marker per Pareto design plus the start design's star
        page.wait_for_function(f"() => ({POINTS_JS})().some(n => n > 0)", timeout=30_000)
        assert max(page.evaluate(POINTS_JS)) == len(res.pareto) + 1
        rows = page.locator("#optimise-table tr")
        assert rows.count() == 1 + min(len(res.pareto), TABLE_ROWS)
        assert rows.nth(1).locator("td").first.inner_text() == res.pareto[0].label
        page.locator(".js-plotly-plot").first.scroll_into_view_if_needed()
        pixels = _shot(page, tmp_path)
        assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 200
        # load one design from the picker: the current design changes (one undo step)
        chosen = res.pareto[min(2, len(res.pareto) - 1)]
        assert chosen.design != base
        page.get_by_label("Design", exact=True).click()
        page.get_by_role("option", name=chosen.label, exact=True).click()
        page.get_by_role("button", name="Load as current design").click()
        loaded_hash = sp.wait_for_hash_change(base_hash, 60_000)
        assert session.design == chosen.design
        page.locator(".studio-message", has_text=f"Loaded {chosen.label}").wait_for(
            timeout=20_000)
        page.get_by_role("button", name="Undo last change").click()
        assert sp.wait_for_hash_change(loaded_hash, 60_000) == base_hash
        assert session.design == base
        assert sp.errors == []
    finally:
        page.close()
