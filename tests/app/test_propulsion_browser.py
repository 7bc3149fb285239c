"""The Propulsion tab in a real headless Chromium: hover time, mass bar, chart, live β."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

from .conftest import field_input, open_studio

pytestmark = pytest.mark.browser


def test_propulsion_tab_shows_time_budget_and_follows_tilt(browser: Any, studio: Any) -> None:
    sp = open_studio(browser, studio.url)
    page = sp.page
    try:
        page.get_by_role("tab", name="Propulsion").click()
        page.wait_for_selector("#studio-hover-time")
        page.wait_for_selector("#studio-mass-bar div")
        page.wait_for_selector(".uplot .u-title")
        page.wait_for_selector("#studio-worst-pose", timeout=30_000)  # debounced
        assert "min" in page.locator("#studio-worst-pose").inner_text()
        first = float(page.locator("#studio-hover-time").inner_text())
        assert first == pytest.approx(22.6, abs=0.1)  # the prototype with its arm
        assert page.locator("#studio-mass-bar div").count() == 6  # no payload
        assert "Hover time over β" in page.locator(".u-title").first.inner_text()
        # the summary table's right-aligned values stay clear of the panel's scroll bar,
        # which Mantine lays over the right edge of the panel (a short window makes it scroll)
        page.set_viewport_size({"width": 1500, "height": 600})
        page.hover("#studio-propulsion-table")
        page.wait_for_selector(".mantine-ScrollArea-thumb")
        text_right, thumb_left = page.evaluate(
            "() => { const d = document.getElementById('studio-propulsion-table');"
            " const thumb = d.closest('.mantine-ScrollArea-root')"
            "   .querySelector('.mantine-ScrollArea-thumb').getBoundingClientRect();"
            " const ends = [...d.querySelectorAll('td')].map(c => { const r = new Range();"
            "   r.selectNodeContents(c); return r.getBoundingClientRect().right; });"
            " return [Math.max(...ends), thumb.left]; }")
        assert 0 < text_right <= thumb_left, (text_right, thumb_left)
        page.set_viewport_size({"width": 1500, "height": 950})
        shots = os.environ.get("STUDIO_TEST_SHOTS")
        if shots:
            Path(shots).mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(Path(shots, "propulsion-tab.png")))
        old = sp.status()["hash"]
        box = field_input(page, "β exact (°)")
        box.fill("45")
        box.press("Enter")
        sp.wait_for_hash_change(old)
        page.wait_for_function(
            "v => parseFloat(document.getElementById('studio-hover-time').textContent) < v",
            arg=first - 3.0, timeout=30_000)
        assert not sp.errors, sp.errors
    finally:
        page.close()
