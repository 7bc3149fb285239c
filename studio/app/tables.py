"""HTML tables of the page, built one way so their columns line up.

Every cell of a column — its header included — gets the same padding and alignment
from the column's :class:`Column`, so a header sits exactly over its numbers (numbers
are right-aligned in a monospace font; hand-written rows that gave the body cells a
padding the header lacked put the "+"/"−" headers of the hover margins beside their
columns). Cells are HTML the caller has escaped.

The cells' style comes from classes defined once per table (:data:`TABLE_CSS`, in a
``<style>`` at the table's head) rather than an inline ``style`` on every cell: a redraw
of the page sends and parses a third of the bytes (the comparison table of a pinned design:
25 kB → 9 kB per change, issue 21), and each fragment still carries its own style.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass
from html.parser import HTMLParser

CELL_PADDING = "1px 6px"
"""Padding of every cell (header and body)."""
HEADING_PADDING = "4px 6px 1px"
"""Padding of a heading row's cell (a row given as one string)."""

TABLE_CLASS = "studio-table"
"""Class of every table :func:`html_table` writes (its rules are scoped under it)."""
TABLE_CSS = (
    f"table.{TABLE_CLASS}{{border-collapse:collapse}}"
    f"table.{TABLE_CLASS}.full{{width:100%}}"
    f".{TABLE_CLASS} th,.{TABLE_CLASS} td{{padding:{CELL_PADDING};text-align:left}}"
    f".{TABLE_CLASS} th{{color:#666;font-weight:normal;white-space:nowrap}}"
    f".{TABLE_CLASS} .r{{text-align:right}}"
    f".{TABLE_CLASS} .m{{font-family:monospace}}"
    f".{TABLE_CLASS} .nw{{white-space:nowrap}}"
    f".{TABLE_CLASS} td.h{{padding:{HEADING_PADDING};font-weight:600}}")
"""The rules of the cell classes: ``r`` right-aligned, ``m`` monospace, ``nw`` on one line,
``h`` a heading row; header cells are grey, normal weight and on one line."""


@dataclass(frozen=True)
class Column:
    """One column of a table."""

    label: str
    """Header text (plain text; escaped here). ``""``: an empty header cell."""
    align: str = "left"
    """``"left"`` or ``"right"`` (numbers)."""
    mono: bool = False
    """Monospace body cells (numbers, so digits line up)."""
    width: str | None = None
    """CSS width of the column (e.g. ``"40%"``), or ``None``."""
    nowrap: bool = False
    """Keep each body cell on one line."""

    def __post_init__(self) -> None:
        if self.align not in ("left", "right"):
            raise ValueError(f"Column {self.label!r}: align={self.align!r}; "
                             "allowed: 'left' or 'right'")

    def attrs(self, *, header: bool) -> str:
        """The HTML attributes of this column's cells (`` class='…'`` and the width); the
        header gets the same alignment and width as the body."""
        classes = ["r"] if self.align == "right" else []
        if self.mono and not header:
            classes.append("m")
        if self.nowrap and not header:
            classes.append("nw")
        out = f" class='{' '.join(classes)}'" if classes else ""
        if self.width is not None:
            out += f" style='width:{html.escape(self.width, quote=True)}'"
        return out


Row = Sequence[str] | str
"""A row: one HTML cell per column, or one string — a heading across every column."""


def html_table(columns: Sequence[Column], rows: Sequence[Row], *, header: bool = True,
               full_width: bool = False, row_attrs: Sequence[str] | None = None) -> str:
    """``rows`` under ``columns`` as one ``<table>`` (after a ``<style>`` with
    :data:`TABLE_CSS`); ``row_attrs`` (one per row): extra HTML attributes of each ``<tr>``
    (e.g. ``data-key='…'``, already escaped)."""
    full = " full" if full_width else ""
    out = [f"<style>{TABLE_CSS}</style><table class='{TABLE_CLASS}{full}'>"]
    if header:
        out.append("<tr>" + "".join(
            f"<th{c.attrs(header=True)}>{html.escape(c.label)}</th>" for c in columns)
            + "</tr>")
    body = [c.attrs(header=False) for c in columns]
    for k, row in enumerate(rows):
        attrs = "" if row_attrs is None else (" " + row_attrs[k] if row_attrs[k] else "")
        if isinstance(row, str):
            out.append(f"<tr{attrs}><td colspan='{len(columns)}' class='h'>{row}</td></tr>")
            continue
        if len(row) != len(columns):
            raise ValueError(f"a row has {len(row)} cells for {len(columns)} columns")
        out.append(f"<tr{attrs}>" + "".join(
            f"<td{a}>{cell}</td>" for a, cell in zip(body, row, strict=True)) + "</tr>")
    out.append("</table>")
    return "".join(out)


class _Cells(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "br" and self._cell is not None:
            self._cell.append(" ")  # a line break separates words
        elif tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th") and self.rows:
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append(" ".join("".join(self._cell).split()))
            self._cell = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def table_text(fragment: str) -> list[list[str]]:
    """The text of every cell of every table row in the HTML ``fragment``, row by row (the
    inverse of :func:`html_table`, for tests and for reading a table back)."""
    parser = _Cells()
    parser.feed(fragment)
    return parser.rows
