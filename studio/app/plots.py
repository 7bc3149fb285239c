"""uPlot helpers: series styles and convex polygons drawn as two x-monotone chains.

uPlot (viser's fast chart) needs one ascending x array shared by all series, so
a closed convex polygon is drawn as its upper and lower boundary sampled on a
common x grid (NaN where a curve is undefined: uPlot leaves those points out).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

Mat = NDArray[np.float64]

PALETTE: tuple[str, ...] = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                            "#17becf", "#7f7f7f")


def series(label: str, colour: str, *, width: float = 1.5, dash: list[int] | None = None,
           points: bool = False, size: float = 7.0, show_line: bool = True) -> dict[str, Any]:
    """One uPlot series configuration."""
    out: dict[str, Any] = {"label": label, "stroke": colour, "width": width if show_line else 0}
    if dash:
        out["dash"] = dash
    out["points"] = ({"show": True, "size": size, "fill": colour, "stroke": colour}
                     if points else {"show": False})
    return out


def scales(*, x: tuple[float, float] | None = None,
           y: tuple[float, float] | None = None) -> dict[str, Any]:
    """uPlot scales: a numeric (not time) x axis and optional fixed ranges (rounded so an
    unchanged range compares equal and is not re-sent)."""
    out: dict[str, Any] = {"x": {"time": False}}
    if x is not None:
        out["x"]["range"] = [round(float(x[0]), 4), round(float(x[1]), 4)]
    if y is not None:
        out["y"] = {"range": [round(float(y[0]), 4), round(float(y[1]), 4)]}
    return out


def set_scales(plot: Any, new: dict[str, Any]) -> None:
    """Assign ``plot.scales`` only when it changes."""
    if plot.scales != new:
        plot.scales = new


def chains(vertices: Mat) -> tuple[Mat, Mat, Mat, Mat]:
    """Upper and lower boundary of a convex polygon: ``(x_up, y_up, x_low, y_low)``,
    each sorted by x (vertices (k, 2) in any order around the polygon)."""
    v = np.asarray(vertices, dtype=float)
    centre = v.mean(axis=0)
    order = np.argsort(np.arctan2(v[:, 1] - centre[1], v[:, 0] - centre[0]))
    v = v[order]
    i_min, i_max = int(np.argmin(v[:, 0])), int(np.argmax(v[:, 0]))
    k = len(v)
    # Counter-clockwise from the leftmost vertex to the rightmost is the lower chain.
    low = [v[(i_min + j) % k] for j in range((i_max - i_min) % k + 1)]
    up = [v[(i_max + j) % k] for j in range((i_min - i_max) % k + 1)]
    low_a, up_a = np.array(low), np.array(up)[::-1]
    return up_a[:, 0], up_a[:, 1], low_a[:, 0], low_a[:, 1]


def sample_chain(x: Mat, y: Mat, grid: Mat) -> Mat:
    """``y(x)`` of a chain on ``grid`` (NaN outside the chain's x range)."""
    out = np.interp(grid, x, y)
    span = (grid < x[0] - 1e-12) | (grid > x[-1] + 1e-12)
    out[span] = np.nan
    return out


def polygon_grid(polygons: list[Mat], circles: list[float], *, extent: float,
                 samples: int = 121) -> Mat:
    """Ascending x grid covering every polygon vertex and circle edge exactly."""
    parts = [np.linspace(-extent, extent, samples)]
    parts += [np.asarray(p, float)[:, 0] for p in polygons if p is not None and len(p)]
    parts += [np.array([-r, r]) for r in circles]
    grid = np.unique(np.concatenate(parts))
    return grid[(grid >= -extent - 1e-9) & (grid <= extent + 1e-9)]


def polygon_series(vertices: Mat, grid: Mat) -> tuple[Mat, Mat]:
    """Upper and lower boundary of a convex polygon sampled on ``grid``."""
    xu, yu, xl, yl = chains(vertices)
    return sample_chain(xu, yu, grid), sample_chain(xl, yl, grid)


def circle_series(radius: float, grid: Mat) -> tuple[Mat, Mat]:
    """Upper and lower half of a circle of ``radius`` about the origin on ``grid``."""
    inside = radius * radius - grid * grid
    y = np.where(inside >= -1e-12, np.sqrt(np.clip(inside, 0.0, None)), np.nan)
    return y, -y


def marker(grid: Mat, x: float, y: float) -> Mat:
    """A series that is NaN except ``y`` at the grid point equal to ``x``."""
    out = np.full(grid.shape, np.nan)
    idx = int(np.argmin(np.abs(grid - x)))
    out[idx] = y
    return out


def with_point(grid: Mat, x: float) -> Mat:
    """``grid`` with ``x`` inserted (sorted, unique)."""
    return np.unique(np.append(grid, x))
