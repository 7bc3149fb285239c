"""Text of the comparison table (studio.app.compare) and the shared table builder
(studio.app.tables).

What a reader sees must say the right thing: ``∞`` for an unbounded number, ``—`` for an
undefined one, ``(none)`` for a reading the design lacks, ``changed`` where a difference
has no number, ``=`` where A and B agree, percentage *points* for shares; "only
differences" leaves only differing rows under their group headings; labels are escaped.
The table builder must refuse a row of the wrong width and give a header cell the same
padding and alignment as the body cells of its column, and :func:`table_text` must read
back what :func:`html_table` wrote.
"""

from __future__ import annotations

import html
import re
from html.parser import HTMLParser

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.analysis.comparison import GROUPS, Compared, compare
from studio.app.compare import comparison_html, format_difference, format_value
from studio.app.tables import (
    CELL_PADDING,
    HEADING_PADDING,
    TABLE_CLASS,
    TABLE_CSS,
    Column,
    html_table,
    table_text,
)
from studio.design import Design, load_preset, with_changes

MINUS = "\u2212"


def row(a: float | None, b: float | None, *, kind: str = "number", digits: int = 4,
        unit: str = "m", label: str = "x", group: str = "Design", key: str = "k") -> Compared:
    return Compared(key, group, label, unit, digits, kind, a, b)


class Rows(HTMLParser):
    """Every <tr>: its attributes and cell texts; every <th>/<td>: its style."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[tuple[dict[str, str | None], list[str]]] = []
        self.cells: list[tuple[str, int, str]] = []  # (tag, column, style)
        self._text: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "tr":
            self.rows.append((dict(attrs), []))
        elif tag in ("td", "th"):
            self.cells.append((tag, len(self.rows[-1][1]), computed_style(tag, dict(attrs))))
            self._text = []

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._text is not None:
            self.rows[-1][1].append(" ".join("".join(self._text).split()))
            self._text = None

    def handle_data(self, data: str) -> None:
        if self._text is not None:
            self._text.append(data)


def parse(fragment: str) -> Rows:
    p = Rows()
    p.feed(fragment)
    return p


def style_of(style: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for part in style.split(";"):
        if ":" in part:
            k, v = part.split(":", 1)
            out[k.strip()] = v.strip()
    return out


def _css_rules() -> list[tuple[tuple[int, int], int, str, set[str], dict[str, str]]]:
    """TABLE_CSS's rules for cells: (specificity, order, tag or "", classes, declarations)."""
    rules = []
    for order, (selectors, body) in enumerate(
            re.findall(r"([^{}]+)\{([^{}]*)\}", TABLE_CSS)):
        for selector in selectors.split(","):
            scope, _, target = selector.strip().partition(" ")
            if not target:  # a rule of the table itself
                continue
            assert scope == f".{TABLE_CLASS}", selector
            tag, *classes = target.split(".")
            rules.append(((len(classes) + 1, 1 if tag else 0), order, tag, set(classes),
                          style_of(body)))
    return sorted(rules, key=lambda r: (r[0], r[1]))


def computed_style(tag: str, attrs: dict[str, str | None]) -> dict[str, str]:
    """The style of a cell as the browser cascades it: TABLE_CSS's matching rules by
    specificity and order, then the cell's inline style."""
    classes = set((attrs.get("class") or "").split())
    out: dict[str, str] = {}
    for _spec, _order, rule_tag, rule_classes, decls in _css_rules():
        if rule_tag in ("", tag) and rule_classes <= classes:
            out.update(decls)
    out.update(style_of(attrs.get("style") or ""))
    return out


@pytest.fixture
def proto() -> Design:
    return load_preset("prototype")


# -- format_value ----------------------------------------------------------------------

def test_format_value_special_values() -> None:
    assert format_value(None, kind="number", digits=4, unit="m") == "(none)"
    assert format_value(float("nan"), kind="number", digits=4, unit="m") == "—"
    assert format_value(float("inf"), kind="number", digits=3, unit="") == "∞"
    assert format_value(float("-inf"), kind="number", digits=3, unit="") == f"{MINUS}∞"
    assert format_value(1.0, kind="yes/no", digits=4, unit="") == "yes"
    assert format_value(0.0, kind="yes/no", digits=4, unit="") == "no"
    assert format_value(1, kind="sign", digits=4, unit="") == "+1"
    assert format_value(-1, kind="sign", digits=4, unit="") == f"{MINUS}1"
    assert format_value(None, kind="yes/no", digits=4, unit="") == "(none)"


def test_format_value_numbers_and_units() -> None:
    assert format_value(6, kind="count", digits=4, unit="") == "6"
    assert format_value(0.7024, kind="number", digits=4, unit="m") == "0.7024 m"
    assert format_value(447.83489, kind="number", digits=4, unit="rad/s") == "447.8 rad/s"
    assert format_value(5.34144, kind="number", digits=3, unit="") == "5.34"
    assert format_value(30.0, kind="number", digits=4, unit="°") == "30°"
    assert format_value(59.711, kind="number", digits=3, unit="%") == "59.7%"
    assert format_value(-2.5, kind="number", digits=4, unit="N") == f"{MINUS}2.5 N"
    assert "-" not in format_value(-1.5e-7, kind="number", digits=4, unit="")


# -- format_difference -----------------------------------------------------------------

def test_format_difference_equal_and_changed() -> None:
    assert format_difference(row(0.55, 0.55)) == "="
    assert format_difference(row(1.0, 1.00001)) == "="  # below the shown digits
    assert format_difference(row(1.0, 0.0, kind="yes/no", unit="")) == "changed"
    assert format_difference(row(1.0, 1.0, kind="yes/no", unit="")) == "="
    assert format_difference(row(1, -1, kind="sign", unit="")) == "changed"
    assert format_difference(row(float("inf"), 5.3, unit="")) == "changed"
    assert format_difference(row(None, 447.0, unit="rad/s")) == "changed"
    assert format_difference(row(447.0, None, unit="rad/s")) == "changed"
    assert format_difference(row(float("nan"), 1.0)) == "changed"
    assert format_difference(row(float("nan"), float("nan"))) == "="


def test_format_difference_numbers() -> None:
    assert format_difference(row(30.0, 40.0, unit="°")) == "+10° (+33.3 %)"
    assert format_difference(row(0.3, 0.25)) == f"{MINUS}0.05 m ({MINUS}16.7 %)"
    assert format_difference(row(6, 12, kind="count", unit="")) == "+6"
    assert format_difference(row(12, 6, kind="count", unit="")) == f"{MINUS}6"
    assert format_difference(row(30.0, 40.0, unit="°"), units=False) == "+10 (+33.3 %)"
    # A is zero: no relative part.
    assert format_difference(row(0.0, 2.0, unit="N")) == "+2 N"


def test_format_difference_of_a_share_is_in_points() -> None:
    text = format_difference(row(59.7, 61.2, digits=3, unit="%"))
    assert text == "+1.5 points"
    assert "%" not in text
    assert format_difference(row(61.2, 59.7, digits=3, unit="%")) == f"{MINUS}1.5 points"


# -- comparison_html -------------------------------------------------------------------

def test_the_table_lists_every_row_with_its_header(proto: Design) -> None:
    tilted = with_changes(proto, "airframe", tilt_deg=40.0)
    rows = compare(proto, tilted)
    text = comparison_html(proto, tilted, rows)
    cells = table_text(text)
    assert cells[0] == ["quantity", "A", "B", f"B {MINUS} A"]
    body = [c for c in cells[1:] if len(c) == 4]
    headings = [c[0] for c in cells[1:] if len(c) == 1]
    assert headings == list(GROUPS)
    assert len(body) == len(rows)
    # The quantity cell names the unit; the value cells are bare numbers.
    assert [c[0] for c in body] == [f"{r.label} ({r.unit})" if r.unit else r.label
                                    for r in rows]
    tilt_row = body[[r.key for r in rows].index("design.tilt_deg")]
    assert tilt_row[:3] == ["tilt β (°)", "30", "40"]
    assert tilt_row[3].startswith("+10") and tilt_row[3].endswith("+33.3 %")
    assert "°" not in tilt_row[3]
    same_row = body[[r.key for r in rows].index("design.mass_kg")]
    assert same_row == ["mass m (kg)", "3.188", "3.188", "="]
    differing = sum(r.differs for r in rows)
    assert f"data-differ='{differing}'" in text and f"data-rows='{len(rows)}'" in text
    assert f"{differing} of {len(rows)} numbers differ" in text
    assert "A = prototype" in text


def test_only_differences_keeps_differing_rows_and_their_headings(proto: Design) -> None:
    b = with_changes(proto, "body", mass_kg=4.0)
    rows = compare(proto, b)
    differing = [r for r in rows if r.differs]
    assert 0 < len(differing) < len(rows)
    parsed = parse(comparison_html(proto, b, rows, only_differences=True))
    body = [(attrs, cells) for attrs, cells in parsed.rows[1:] if len(cells) == 4]
    assert [attrs["data-key"] for attrs, _ in body] == [r.key for r in differing]
    assert all(attrs["data-differs"] == "yes" for attrs, _ in body)
    assert all(cells[3] != "=" for _, cells in body)
    # Each shown row sits under its own group's heading, and no heading is empty.
    expected: list[str] = []
    for r in differing:
        if not expected or expected[-1] != r.group:
            expected.append(r.group)
    sequence = [cells[0] if len(cells) == 1 else None for _, cells in parsed.rows[1:]]
    assert [s for s in sequence if s is not None] == expected
    assert all(sequence[k] is None for k in range(1, len(sequence))
               if sequence[k - 1] is not None)  # a heading is followed by a row
    # The full table also marks agreeing rows.
    full = parse(comparison_html(proto, b, rows))
    flags = [attrs.get("data-differs") for attrs, cells in full.rows[1:] if len(cells) == 4]
    assert flags.count("no") == len(rows) - len(differing)


def test_only_differences_of_equal_designs_says_they_agree(proto: Design) -> None:
    rows = compare(proto, proto)
    text = comparison_html(proto, proto, rows, only_differences=True)
    assert "<table" not in text and "agree on every number" in text
    assert "data-rows='0'" in text and f"all {len(rows)} numbers agree" in text


def test_labels_and_groups_are_escaped(proto: Design) -> None:
    rows = (row(1.0, 2.0, label="<b>&", group="<g>", key="a'b"),)
    text = comparison_html(proto, proto, rows)
    assert "&lt;b&gt;&amp;" in text and "&lt;g&gt;" in text
    assert "<b>&" not in text and "<g>" not in text
    assert "data-key='a&#x27;b'" in text
    assert table_text(text)[2][0] == "<b>& (m)"


def test_value_cells_read_as_formatted(proto: Design) -> None:
    rows = (row(float("inf"), 5.3, unit="", key="c"), row(float("nan"), 1.0, key="n"),
            row(None, 447.0, unit="rad/s", key="s"),
            row(1.0, 0.0, kind="yes/no", unit="", key="y"))
    body = [c for c in table_text(comparison_html(proto, proto, rows)) if len(c) == 4][1:]
    assert body == [["x", "∞", "5.3", "changed"], ["x (m)", "—", "1", "changed"],
                    ["x (rad/s)", "(none)", "447", "changed"], ["x", "yes", "no", "changed"]]


def test_a_twelve_rotor_a_shows_none_for_b(proto: Design) -> None:
    a, b = load_preset("dodeca-x"), load_preset("hexa-x")
    rows = compare(a, b)
    parsed = parse(comparison_html(a, b, rows))
    by_key = {attrs["data-key"]: cells for attrs, cells in parsed.rows if "data-key" in attrs}
    assert by_key["hover.speed.12"][2] == "(none)"
    assert by_key["hover.speed.12"][3] == "changed"
    assert by_key["hover.speed.1"][2] != "(none)"


# -- tables ----------------------------------------------------------------------------

COLUMNS = (Column("name"), Column("value", "right", mono=True, nowrap=True),
           Column("share", "right", width="20%"))


def test_a_row_of_the_wrong_width_is_refused() -> None:
    with pytest.raises(ValueError, match="2 cells for 3 columns"):
        html_table(COLUMNS, [("a", "b")])
    with pytest.raises(ValueError):
        html_table(COLUMNS, [("a", "b", "c", "d")])
    html_table(COLUMNS, ["a heading", ("a", "b", "c")])  # a heading is one string


def test_header_and_body_cells_of_a_column_line_up() -> None:
    parsed = parse(html_table(COLUMNS, [("a", "1", "2"), "heading", ("b", "3", "4")]))
    header = {col: s for tag, col, s in parsed.cells if tag == "th"}
    assert len(header) == len(COLUMNS)
    body = [(col, s) for tag, col, s in parsed.cells if tag == "td"]
    headings = [s for col, s in body if s.get("font-weight") == "600"]
    body = [(col, s) for col, s in body if s.get("font-weight") != "600"]
    assert len(body) == 2 * len(COLUMNS) and len(headings) == 1
    for col, s in body:
        assert s["padding"] == header[col]["padding"] == CELL_PADDING
        assert s["text-align"] == header[col]["text-align"] == COLUMNS[col].align
        assert s.get("width") == header[col].get("width")
        assert (s.get("font-family") == "monospace") == COLUMNS[col].mono
        assert (s.get("white-space") == "nowrap") == COLUMNS[col].nowrap
    for s in header.values():  # headers: grey, normal weight, one line
        assert s["white-space"] == "nowrap" and s["color"] == "#666"
    assert headings[0]["padding"] == HEADING_PADDING


def test_every_table_carries_its_style_and_no_cell_an_inline_style() -> None:
    text = html_table(COLUMNS, [("a", "1", "2"), "heading"], full_width=True)
    assert text.startswith(f"<style>{TABLE_CSS}</style><table class='{TABLE_CLASS} full'>")
    assert "table.studio-table.full{width:100%}" in TABLE_CSS
    cells = re.findall(r"<t[dh][^>]*>", text)
    assert all("style=" not in c or c.endswith("style='width:20%'>") for c in cells), cells


def test_a_column_aligns_only_left_or_right() -> None:
    with pytest.raises(ValueError, match="align='centre'"):
        Column("x", "centre")


def test_row_attrs_go_on_the_rows() -> None:
    text = html_table(COLUMNS, [("a", "1", "2"), ("b", "3", "4")],
                      row_attrs=["data-key='one'", ""])
    parsed = parse(text)
    assert parsed.rows[1][0] == {"data-key": "one"}
    assert parsed.rows[2][0] == {}
    assert table_text(html_table(COLUMNS, [], header=False)) == []


cell_text = st.text(alphabet=st.sampled_from("abcXYZ019 <>&'\"-−°µ·"), max_size=12)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(cell_text, st.tuples(cell_text, cell_text, cell_text)),
                max_size=6))
def test_table_text_reads_back_what_html_table_wrote(rows: list[str | tuple[str, ...]]
                                                     ) -> None:
    def norm(s: str) -> str:
        return " ".join(s.split())

    escaped = [html.escape(r) if isinstance(r, str) else tuple(html.escape(c) for c in r)
               for r in rows]
    back = table_text(html_table(COLUMNS, escaped))
    assert back[0] == [c.label for c in COLUMNS]
    expected = [[norm(r)] if isinstance(r, str) else [norm(c) for c in r] for r in rows]
    assert back[1:] == expected


def test_table_text_ignores_cells_outside_rows() -> None:
    assert table_text("<td>x</td><table><tr><td> a  b </td><th>c</th></tr></table>") == [
        ["a b", "c"]]
    assert re.fullmatch(r"<style>[^<]*</style><table[^>]*></table>", html_table(COLUMNS, [],
                                                                     header=False))
