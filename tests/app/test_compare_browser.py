"""Compare two designs in headless Chromium (issue 13): pin the prototype as A, edit B,
and check what the page shows — the Readouts table of A, B and B − A, A's series in the
Efficiency charts, A's outline on the force polygon, the ghost airframe in the 3D scene —
and that the pin survives undo and redo, belongs to its tab, and goes with "Unpin A".
Every table of the Readouts, Constraints and Efficiency tabs has its header over its
columns (the hover-margin "+"/"−" headers once sat beside them)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from .conftest import StudioPage, field_input, open_studio


def _shot(page: Any, name: str) -> None:
    shots = os.environ.get("STUDIO_TEST_SHOTS")
    if shots:
        Path(shots).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(shots, name)))


def _set_tilt(sp: StudioPage, value: str) -> None:
    old = sp.status()["hash"]
    box = field_input(sp.page, "β exact (°)")
    box.fill(value)
    box.press("Enter")
    sp.wait_for_hash_change(old)


def _compare_row(page: Any, key: str) -> list[str]:
    cells = page.locator(f"#studio-compare tr[data-key='{key}'] td")
    return [c.strip() for c in cells.all_inner_texts()]


# For each column of the table under ``sel``: the distinct right edges (text-aligned right)
# or left edges of its cells' content boxes over every row, headers included.
COLUMN_EDGES_JS = """sel => {
  const t = document.querySelector(sel + ' table');
  if (!t) return null;
  const cols = [];
  for (const row of t.rows) {
    if (row.cells.length === 1) continue;  // a group heading across the table
    [...row.cells].forEach((c, k) => {
      const r = c.getBoundingClientRect(), st = getComputedStyle(c);
      const right = st.textAlign === 'right';
      const pad = parseFloat(right ? st.paddingRight : st.paddingLeft);
      (cols[k] = cols[k] || new Set()).add(Math.round((right ? r.right - pad : r.left + pad)));
    });
  }
  return cols.map(s => [...s]);
}"""


def _assert_columns_line_up(page: Any, selector: str) -> None:
    columns = page.evaluate(COLUMN_EDGES_JS, selector)
    assert columns, f"no table in {selector}"
    for k, edges in enumerate(columns):
        assert len(edges) == 1, (selector, k, edges)  # header and every cell share one edge


def _button(page: Any, name: str) -> Any:
    return page.get_by_role("button", name=name, exact=True)


def test_pin_edit_compare_undo_redo_unpin(browser: Any, studio: Any) -> None:
    sp = open_studio(browser, studio.url)
    page = sp.page
    try:
        assert page.locator("#studio-pinned").get_attribute("data-pinned") == "no"
        assert page.locator("#studio-compare").count() == 0
        _button(page, "Pin as A").click()
        page.wait_for_selector("#studio-status[data-pinned='yes']")
        assert page.locator("#studio-pinned").get_attribute("data-pinned") == "yes"
        _set_tilt(sp, "40")
        page.get_by_role("tab", name="Readouts").click()
        page.wait_for_selector("#studio-compare tr[data-key='design.tilt_deg'][data-differs='yes']")
        assert _compare_row(page, "design.tilt_deg") == ["tilt β (°)", "30", "40",
                                                         "+10\n+33.3 %"]
        heads = [t.strip() for t in page.locator("#studio-compare th").all_inner_texts()]
        assert heads == ["quantity", "A", "B", "B − A"]
        forward = _compare_row(page, "force.forward_n")
        assert forward[1] != forward[2] and forward[3].startswith("+")  # more force at 40°
        assert "B = prototype-edited" in page.locator("#studio-status").inner_text()
        # every table's columns line up: header and cells share one text edge per column
        for selector in ("#studio-compare", "#studio-hover", "#studio-forces",
                         "#studio-compensation"):
            _assert_columns_line_up(page, selector)
        _shot(page, "compare-readouts.png")

        page.get_by_role("tab", name="Efficiency").click()
        torque = page.locator(".uplot", has=page.locator(".u-title:has-text('Throttle')"))
        torque.scroll_into_view_if_needed()
        legend = torque.locator(".u-legend").inner_text()
        assert "A's design (grey dot)" in legend and "A: ε_τx=ε_τy" in legend
        _shot(page, "compare-efficiency.png")

        page.get_by_role("tab", name="Constraints").click()
        assert "Grey dashed: A (prototype)" in page.locator("#studio-force-polygon").inner_text()
        page.locator("#studio-margins").scroll_into_view_if_needed()
        _assert_columns_line_up(page, "#studio-margins")  # the "+" and "−" headers
        heads = [t.strip() for t in page.locator("#studio-margins th").all_inner_texts()]
        assert heads == ["axis", "+", "−"]
        page.get_by_role("tab", name="Efficiency").click()
        _assert_columns_line_up(page, "#studio-efficiency")

        # the ghost of A is drawn in the scene: hiding it changes the picture
        page.get_by_role("tab", name="Scene").click()
        with_ghost = sp.canvas_pixels()
        page.get_by_label("Ghost of A").uncheck()
        without = sp.canvas_pixels()
        changed = np.abs(with_ghost - without).max(axis=2) > 12
        assert changed.mean() > 0.002, changed.mean()
        page.get_by_label("Ghost of A").check()

        # undo changes B only; A stays pinned; redo takes the change again
        old = sp.status()["hash"]
        _button(page, "Undo last change").click()
        sp.wait_for_hash_change(old)
        page.get_by_role("tab", name="Readouts").click()
        page.wait_for_selector("#studio-compare[data-differ='0']")
        assert page.locator("#studio-status").get_attribute("data-pinned") == "yes"
        old = sp.status()["hash"]
        _button(page, "Redo").click()
        sp.wait_for_hash_change(old)
        page.wait_for_selector("#studio-compare tr[data-key='design.tilt_deg'][data-differs='yes']")

        # only the numbers that differ
        total = int(page.locator("#studio-compare").get_attribute("data-rows") or 0)
        page.get_by_label("Only numbers that differ").check()
        page.wait_for_function(f"() => +document.getElementById('studio-compare')"
                               f".dataset.rows < {total}")
        assert page.locator("#studio-compare tr[data-differs='no']").count() == 0
        _shot(page, "compare-differences.png")

        # the pin is this tab's: a second tab opens unpinned
        other = open_studio(browser, studio.url)
        try:
            assert other.page.locator("#studio-pinned").get_attribute("data-pinned") == "no"
        finally:
            other.page.close()

        _button(page, "Unpin A").click()
        page.wait_for_selector("#studio-status[data-pinned='no']")
        page.wait_for_function("() => !document.getElementById('studio-compare')")
        assert not sp.errors, sp.errors
    finally:
        page.close()
