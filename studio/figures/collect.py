"""Draw and render a selection of figures into named bytes (the CLI writes them atomically)."""

from __future__ import annotations

import fnmatch
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from studio.design import Design
from studio.figures.base import FigureContext, FigureInfo
from studio.figures.registry import FIGURES, build
from studio.figures.render import (
    FORMATS,
    PLOTLY_JS,
    figure_html,
    figure_images,
    index_html,
    plotly_js,
)
from studio.scenarios import ScenarioError


@dataclass(frozen=True)
class FigureSet:
    """Rendered figures: file name → bytes, plus what was drawn and what was not."""

    files: dict[str, bytes]
    """Every output file by name (the figures, ``index.html`` and, for HTML, plotly.min.js)."""
    drawn: tuple[tuple[FigureInfo, str], ...]
    """(figure, its file name) in order."""
    skipped: tuple[tuple[FigureInfo, str], ...]
    """(figure, why it could not be drawn for this design)."""


def select(patterns: Sequence[str] | None) -> list[FigureInfo]:
    """Figures whose key or number matches any shell-style pattern (all when None/empty).

    Raises ValueError naming the pattern that matches nothing and the known keys.
    """
    if not patterns:
        return list(FIGURES)
    chosen: list[FigureInfo] = []
    for pattern in patterns:
        hits = [f for f in FIGURES if fnmatch.fnmatchcase(f.key, pattern)
                or (f.number and f.number == pattern)]
        if not hits:
            raise ValueError(f"--only {pattern[:80]!r}: matches no figure; figure keys: "
                             + ", ".join(f.key for f in FIGURES))
        chosen += [f for f in hits if f not in chosen]
    return [f for f in FIGURES if f in chosen]


def render_figures(design: Design, fmt: str, *, only: Sequence[str] | None = None,
                   simulation_duration_s: float | None = None,
                   progress: Callable[[FigureInfo], None] | None = None) -> FigureSet:
    """Draw the selected figures for ``design`` and render each as ``fmt``.

    ``progress(info)`` is called after each figure. Figures whose computation refuses the
    design (e.g. a scenario that cannot fly it) are listed in ``skipped``; a missing browser
    for static formats raises :class:`studio.figures.render.FigureError`.
    """
    if fmt not in FORMATS:
        raise ValueError(f"--format {fmt[:80]!r}: one of {', '.join(FORMATS)}")
    infos = select(only)
    ctx = FigureContext(design, simulation_duration_s=simulation_duration_s)
    files: dict[str, bytes] = {}
    drawn: list[tuple[FigureInfo, str]] = []
    skipped: list[tuple[FigureInfo, str]] = []
    built: list[tuple[str, Any]] = []
    for info in infos:
        try:
            fig = build(info, ctx)
        except (ScenarioError, ValueError) as exc:
            skipped.append((info, str(exc)))
            if progress is not None:
                progress(info)
            continue
        name = f"{info.key}.{fmt}"
        drawn.append((info, name))
        if fmt == "html":
            files[name] = figure_html(fig, info).encode()
            if progress is not None:
                progress(info)
        else:
            built.append((name, fig))
    if built:
        by_name = {name: info for info, name in drawn}
        files.update(figure_images(built, fmt, progress=None if progress is None else
                                   (lambda name: progress(by_name[name]))))
    if fmt == "html" and drawn:
        files[PLOTLY_JS] = plotly_js().encode()
    files["index.html"] = index_html(design, drawn, fmt, skipped).encode()
    return FigureSet(files=files, drawn=tuple(drawn), skipped=tuple(skipped))
