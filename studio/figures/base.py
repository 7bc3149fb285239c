"""The figure record shared by every figure module: a plotly figure plus what the seed says.

A figure module exposes pure builders ``build(context) -> go.Figure``; the registry
(:mod:`studio.figures.registry`) pairs each with its :class:`FigureInfo` (the seed's
caption, the studio's reading, the equation numbers and, where the studio's reading
differs from the printed figure, a note naming the erratum).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

from studio.design import Design

if TYPE_CHECKING:
    from studio.scenarios.base import ScenarioResult

COLOURS: tuple[str, ...] = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                            "#17becf", "#7f7f7f", "#bcbd22", "#e377c2", "#393b79", "#637939")
"""Trace colours (the app's palette, extended to 12 rotors)."""

SPIN_COLOURS: dict[int, str] = {-1: "#1f77b4", 1: "#d62728"}
"""Spin q → colour: −1 (counter-clockwise seen from above) blue, +1 (clockwise) red."""

WIDTH_PX: int = 900
"""Width of the static images (px)."""
HEIGHT_PX: int = 650
"""Height of the static images (px)."""


class FigureContext:
    """What the builders share for one ``studio figures`` run: the design and lazy results.

    The seed-6.3 simulation runs once, on first use, and is shared by Figs 6.12–6.14.
    """

    def __init__(self, design: Design, *, simulation_duration_s: float | None = None) -> None:
        self.design: Design = design
        """The design the design-dependent figures are drawn for."""
        self.simulation_duration_s: float | None = simulation_duration_s
        """Duration of the seed-6.3 run (s); None = the scenario's default."""

    @cached_property
    def seed63(self) -> ScenarioResult:
        """The ``seed-6.3`` scenario flown on :attr:`design` (run once)."""
        from studio.scenarios import run_scenario

        return run_scenario(self.design, "seed-6.3", duration_s=self.simulation_duration_s)


Builder = Callable[[FigureContext], Any]
"""``build(context) -> plotly.graph_objects.Figure``."""


@dataclass(frozen=True)
class FigureInfo:
    """One reproduced figure of the seed (or a studio figure built on the seed's equations)."""

    key: str
    """File stem, e.g. ``fig-4.01-force-polygon-n6`` (unique; the files are ``<key>.<fmt>``)."""
    number: str
    """The seed's figure number(s), e.g. ``"4.1"`` or ``"4.5–4.7"``; "" for a studio figure."""
    title: str
    """Short title (shown as the plot title)."""
    seed_caption: str
    """The seed's caption, verbatim apart from LaTeX (empty for studio figures)."""
    caption: str
    """What the studio draws and from which of its own functions."""
    equations: tuple[str, ...]
    """Equation numbers of the seed behind the figure, e.g. ``("4.9", "4.13")``."""
    note: str
    """Where the studio's reading differs from the printed figure or its text (errata
    numbers of the README); empty when it does not."""
    build: Builder
    """The pure builder."""
    design_dependent: bool = True
    """False when the figure depends on the rotor count only (Chapter 4 constraint spaces)."""

    def caption_line(self) -> str:
        """One line: number, title, equations."""
        eqs = ", ".join(f"Eq {e}" for e in self.equations)
        head = f"Fig {self.number}" if self.number else "Studio figure"
        return f"{head}: {self.title}" + (f" ({eqs})" if eqs else "")
