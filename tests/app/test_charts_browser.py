"""Charts are updated, not rebuilt, while the design changes (headless Chromium).

viser's client tears a uPlot chart down and builds it again whenever its ``scales`` change
(new data alone is a cheap ``setData``). The hover-force chart used to get a new range on
every β change, so each edit rebuilt it; ranges now go through
:func:`studio.app.plots.nice_ceil` and change only when the data cross a step. The test
marks every chart element, makes β changes with the chart's tab open and checks that no
chart element was replaced — and that the chart still shows the new data."""

from __future__ import annotations

from typing import Any

import pytest

from .conftest import StudioPage, field_input, open_studio

MARK_JS = """() => { const charts = document.querySelectorAll('.uplot');
  charts.forEach(e => e.__studioSeen = true); return charts.length; }"""
REBUILT_JS = """() => [...document.querySelectorAll('.uplot')].filter(e => !e.__studioSeen)
  .map(e => e.querySelector('.u-title')?.textContent || '?')"""


def _set(sp: StudioPage, label: str, value: float) -> None:
    old = sp.status()["hash"]
    box = field_input(sp.page, label)
    box.fill(f"{value:g}")
    box.press("Enter")
    sp.wait_for_hash_change(old)


@pytest.mark.parametrize("tab", ["Constraints", "Efficiency"])
def test_beta_changes_update_charts_without_rebuilding_them(browser: Any, studio: Any,
                                                            tab: str) -> None:
    sp = open_studio(browser, studio.url)
    page = sp.page
    try:
        page.get_by_role("tab", name=tab).click()
        page.wait_for_selector(".uplot .u-title")
        page.wait_for_timeout(500)
        assert page.evaluate(MARK_JS) == 3
        title = page.locator(".u-title").first.inner_text()
        before = page.locator(".uplot").first.locator("canvas").screenshot()
        for beta in (30.3, 30.6, 30.9, 31.2, 31.5):  # ranges stay within one nice step
            _set(sp, "β exact (°)", beta)
        page.wait_for_timeout(300)
        assert page.evaluate(REBUILT_JS) == []
        after = page.locator(".uplot").first.locator("canvas").screenshot()
        if tab == "Efficiency":  # the design's marker moved along the curve
            assert after != before, title
        assert not sp.errors, sp.errors
    finally:
        page.close()
