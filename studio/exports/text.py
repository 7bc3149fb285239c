"""Deterministic number and table formatting shared by the exporters (bytes never vary).

Design text never goes into a file from here unescaped: :func:`provenance` quotes the
name through :func:`studio.exports.escape.display_name` (one clean line, capped), and
every exporter then passes the whole line through its language's function of
:mod:`studio.exports.escape`.
"""

from __future__ import annotations

from collections.abc import Sequence

from studio import __version__
from studio.design import Design, short_hash
from studio.exports.escape import display_name


def num(value: float, digits: int = 6) -> str:
    """Fixed-point text with ``digits`` decimals; never ``-0.000000``."""
    text = f"{float(value):.{digits}f}"
    if text.lstrip("-").strip("0.") == "":
        text = text.lstrip("-")
    return text


def sig(value: float, digits: int = 7) -> str:
    """Significant-digit text (``%g``), never ``-0``."""
    text = f"{float(value):.{digits}g}"
    return "0" if text in ("-0", "0", "-0.0") else text


def provenance(design: Design) -> str:
    """One line naming the design, its short hash and the studio version.

    Language-neutral (the name is cleaned and capped, not escaped): wrap the line in the
    output language's function of :mod:`studio.exports.escape`.
    """
    return f"design '{display_name(design.name)}' ({short_hash(design)}), studio {__version__}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table (numbers right-aligned) of fixed texts and numbers.

    Cells are written as given: design text must go through
    :func:`studio.exports.escape.markdown_text` first.
    """
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
