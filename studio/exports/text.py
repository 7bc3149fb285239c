"""Deterministic number and table formatting shared by the exporters (bytes never vary)."""

from __future__ import annotations

from collections.abc import Sequence

from studio import __version__
from studio.design import Design, short_hash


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
    """One line naming the design, its short hash and the studio version."""
    return f"design '{design.name}' ({short_hash(design)}), studio {__version__}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table (numbers right-aligned)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
