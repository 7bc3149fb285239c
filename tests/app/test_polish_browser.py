"""Issue 13 in headless Chromium: the analysis panel's nine tabs stay on one row (the strip
scrolls sideways), and hovering the Efficiency charts shows a key of line styles with no
"NaN" and no stray hover dot."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .conftest import StudioPage

TABS = ("Readouts", "Constraints", "Efficiency", "Scene", "Arm", "Simulate", "Optimise",
        "Learn", "Demonstrator")

VISIBLE_TABS_JS = """() => [...document.querySelectorAll('[role=tab]')]
  .filter(t => t.offsetParent !== null)
  .map(t => { const r = t.getBoundingClientRect();
              return {text: t.innerText.trim(), top: Math.round(r.top), height: r.height}; })"""


def test_tabs_fit_one_row_and_efficiency_hover_shows_no_nan(first_page: StudioPage) -> None:
    page: Any = first_page.page
    tabs = page.evaluate(VISIBLE_TABS_JS)
    strip = [t for t in tabs if t["text"] in TABS]
    assert [t["text"] for t in strip] == list(TABS)
    assert len({t["top"] for t in strip}) == 1, strip  # one row, nothing wrapped
    page.get_by_role("tab", name="Demonstrator").click()  # reachable (scrolled into view)
    page.get_by_role("tab", name="Efficiency").click()
    page.wait_for_selector(".u-title:has-text('Cross-span')")
    iso = page.locator(".uplot", has=page.locator(".u-title:has-text('Cross-span')"))
    iso.scroll_into_view_if_needed()
    over = iso.locator(".u-over")
    box = over.bounding_box()
    assert box is not None
    for fx in (0.1, 0.5, 0.9):  # hover away from and near the design's β
        page.mouse.move(box["x"] + fx * box["width"], box["y"] + 0.5 * box["height"])
        page.wait_for_timeout(100)
        legend = iso.locator(".u-legend").inner_text()
        assert "NaN" not in legend
        assert "dashed)" in legend and "dotted)" in legend and "solid)" in legend
        assert iso.locator(".u-cursor-pt").count() == 0  # no hover dots (one sat on the title)
    shots = os.environ.get("STUDIO_TEST_SHOTS")
    if shots:
        Path(shots).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(shots, "polish-efficiency.png")))
    assert not first_page.errors
