"""uPlot helpers: series styles and convex polygons drawn as two x-monotone chains.

uPlot (viser's fast chart) needs one ascending x array shared by all series, so
a closed convex polygon is drawn as two series on a common x grid: one up its left
edge, along the top and down its right edge (each end x appears twice in the grid
so the vertical end edges are drawn), the other along the bottom. NaN marks where a
series is undefined; uPlot leaves those points out.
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


NICE_STEPS: tuple[float, ...] = (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)
"""Mantissas of :func:`nice_ceil`: at most a third of headroom above the value, and few
enough steps that a range seldom changes while a design is edited."""


def nice_ceil(value: float) -> float:
    """The smallest ``m·10^k ≥ value`` with ``m`` in :data:`NICE_STEPS` (0 for ``value ≤ 0``).

    Chart ranges go through it so they change only when the data cross a step: a new
    ``scales`` makes viser's client tear the uPlot chart down and build it again, which
    costs far more in the page than new data."""
    if not value > 0 or not np.isfinite(value):
        return 0.0
    exponent = np.floor(np.log10(value))
    base = 10.0 ** exponent
    for m in NICE_STEPS:
        if m * base >= value * (1 - 1e-12):
            return float(f"{m * base:.6g}")
    return float(f"{10.0 * base:.6g}")


def set_scales(plot: Any, new: dict[str, Any]) -> None:
    """Assign ``plot.scales`` only when it changes (a change rebuilds the chart in the page:
    derive ranges with :func:`nice_ceil`)."""
    if plot.scales != new:
        plot.scales = new


def _walk(v: Mat, start: int, stop: int) -> Mat:
    k = len(v)
    return np.array([v[(start + j) % k] for j in range((stop - start) % k + 1)])


def chains(vertices: Mat, *, tol: float = 1e-9) -> tuple[Mat, Mat, tuple[float, float],
                                                         tuple[float, float]]:
    """Boundary of a convex polygon as two x-monotone chains.

    Returns ``(upper, lower, left, right)``: ``upper`` and ``lower`` are (m, 2) point
    arrays with strictly increasing x from the left to the right end of the polygon;
    ``left`` and ``right`` are the (low y, high y) of the vertical edge at each end (equal
    when the end is a single vertex). Vertices (k, 2) may come in any order.
    """
    v = np.asarray(vertices, dtype=float)
    centre = v.mean(axis=0)
    v = v[np.argsort(np.arctan2(v[:, 1] - centre[1], v[:, 0] - centre[0]))]  # CCW
    span = max(float(np.ptp(v[:, 0])), float(np.ptp(v[:, 1])), 1.0)
    x0, x1 = float(v[:, 0].min()), float(v[:, 0].max())
    at_left = np.flatnonzero(v[:, 0] <= x0 + tol * span)
    at_right = np.flatnonzero(v[:, 0] >= x1 - tol * span)
    bottom_left = int(at_left[np.argmin(v[at_left, 1])])
    top_left = int(at_left[np.argmax(v[at_left, 1])])
    bottom_right = int(at_right[np.argmin(v[at_right, 1])])
    top_right = int(at_right[np.argmax(v[at_right, 1])])
    lower = _walk(v, bottom_left, bottom_right)  # counter-clockwise along the bottom
    upper = _walk(v, top_right, top_left)[::-1]  # and back along the top
    left = (float(v[bottom_left, 1]), float(v[top_left, 1]))
    right = (float(v[bottom_right, 1]), float(v[top_right, 1]))
    return upper, lower, left, right


def _sample(chain: Mat, grid: Mat) -> Mat:
    out = np.interp(grid, chain[:, 0], chain[:, 1])
    out[(grid < chain[0, 0]) | (grid > chain[-1, 0])] = np.nan
    return out


def polygon_grid(polygons: list[Mat], circles: list[float], *, extent: float,
                 samples: int = 121) -> Mat:
    """Ascending x grid over ±``extent`` holding every polygon vertex and circle edge, with
    each polygon's leftmost and rightmost x twice (for its vertical end edges)."""
    parts = [np.linspace(-extent, extent, samples)]
    ends = []
    for p in polygons:
        if p is not None and len(p):
            xs = np.asarray(p, float)[:, 0]
            parts.append(xs)
            ends += [float(xs.min()), float(xs.max())]
    parts += [np.array([-r, r]) for r in circles]
    grid = np.unique(np.concatenate(parts))
    grid = np.sort(np.concatenate([grid, np.unique(ends)]))
    return grid[(grid >= -extent - 1e-9) & (grid <= extent + 1e-9)]


def polygon_series(vertices: Mat, grid: Mat) -> tuple[Mat, Mat]:
    """The outline of a convex polygon on ``grid`` as two series (NaN outside it).

    The first series runs up the left edge, along the top and down the right edge
    (using the doubled end points of :func:`polygon_grid`); the second along the bottom.
    """
    upper, lower, left, right = chains(vertices)
    up, low = _sample(upper, grid), _sample(lower, grid)
    # (x, y at its first grid copy, y at the second, bottom y): up the left edge, down the right.
    for x, first, second, bottom in ((upper[0, 0], left[0], left[1], left[0]),
                                     (upper[-1, 0], right[1], right[0], right[0])):
        idx = np.flatnonzero(np.abs(grid - x) <= 1e-12 * max(1.0, abs(x)))
        if idx.size:
            up[idx] = second
            up[idx[0]] = first
            low[idx] = bottom
    return up, low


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


def merge_on_grid(x1: Mat, ys1: tuple[Mat, ...], x2: Mat, ys2: tuple[Mat, ...], *,
                  marks: frozenset[int] = frozenset()) -> tuple[Mat, ...]:
    """Series of two sources on one ascending x grid (uPlot shares one x array): ``(grid,
    *ys1, *ys2)`` with ``grid`` the union of ``x1`` and ``x2`` (each ascending). Curves are
    interpolated linearly at the other source's points within their own x range and NaN
    (not drawn) outside it; a marker series (its index in ``ys1 + ys2`` in ``marks``) stays
    NaN at every point but its own."""
    grid = np.union1d(x1, x2)
    out: list[Mat] = []
    for k, (x, y) in enumerate([(x1, y) for y in ys1] + [(x2, y) for y in ys2]):
        y = np.asarray(y, dtype=float)
        if k in marks:
            series = np.full(grid.shape, np.nan)
            series[np.searchsorted(grid, x)] = y
        else:
            series = np.interp(grid, x, y, left=np.nan, right=np.nan)
        out.append(series)
    return (grid, *out)
