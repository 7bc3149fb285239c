"""HTML tables of the page, built one way so their columns line up.

Every cell of a column — its header included — gets the same padding and alignment
from the column's :class:`Column`, so a header sits exactly over its numbers (numbers
are right-aligned in a monospace font; hand-written rows that gave the body cells a
padding the header lacked put the "+"/"−" headers of the hover margins beside their
columns). Cells are HTML the caller has escaped.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass
from html.parser import HTMLParser

CELL_PADDING = "1px 6px"
"""Padding of every cell (header and body)."""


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

    def style(self, *, header: bool) -> str:
        """The CSS of this column's cells (the header gets the same padding and alignment)."""
        parts = [f"padding:{CELL_PADDING}", f"text-align:{self.align}"]
        if self.mono and not header:
            parts.append("font-family:monospace")
        if self.width is not None:
            parts.append(f"width:{self.width}")
        if self.nowrap or header:
            parts.append("white-space:nowrap")
        if header:
            parts.append("color:#666;font-weight:normal")
        return ";".join(parts)


Row = Sequence[str] | str
"""A row: one HTML cell per column, or one string — a heading across every column."""


def html_table(columns: Sequence[Column], rows: Sequence[Row], *, header: bool = True,
               full_width: bool = False, row_attrs: Sequence[str] | None = None) -> str:
    """``rows`` under ``columns`` as one ``<table>``; ``row_attrs`` (one per row): extra HTML
    attributes of each ``<tr>`` (e.g. ``data-key='…'``, already escaped)."""
    width = "width:100%;" if full_width else ""
    out = [f"<table style='{width}border-collapse:collapse'>"]
    if header:
        out.append("<tr>" + "".join(
            f"<th style='{c.style(header=True)}'>{html.escape(c.label)}</th>" for c in columns)
            + "</tr>")
    for k, row in enumerate(rows):
        attrs = "" if row_attrs is None else (" " + row_attrs[k] if row_attrs[k] else "")
        if isinstance(row, str):
            out.append(f"<tr{attrs}><td colspan='{len(columns)}' style='padding:4px 6px 1px;"
                       f"font-weight:600'>{row}</td></tr>")
            continue
        if len(row) != len(columns):
            raise ValueError(f"a row has {len(row)} cells for {len(columns)} columns")
        out.append(f"<tr{attrs}>" + "".join(
            f"<td style='{c.style(header=False)}'>{cell}</td>"
            for c, cell in zip(columns, row, strict=True)) + "</tr>")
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
