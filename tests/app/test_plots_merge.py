"""Two sources' series on one x grid (studio.app.plots.merge_on_grid).

uPlot shares one x array between every series, so the Efficiency charts put A's curves
and markers on B's grid. The laws: the grid is the sorted union of both x arrays; each
series keeps its own values at its own x; a marker series is NaN wherever the other
source added a point (a marker must not be drawn as a line); a curve takes linearly
interpolated values there within its own x range (NaN, not drawn, outside it), which
for monotone data lie between its neighbours.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.app.plots import merge_on_grid

coord = st.floats(-50.0, 50.0, allow_nan=False).map(lambda v: round(v, 3))
value = st.floats(-1e3, 1e3, allow_nan=False)


@st.composite
def source(draw: st.DrawFn, n_series: int) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    xs = draw(st.lists(coord, min_size=1, max_size=15, unique=True))
    x = np.array(sorted(xs), dtype=float)
    ys = tuple(np.array(draw(st.lists(value, min_size=len(x), max_size=len(x))))
               for _ in range(n_series))
    return x, ys


@st.composite
def case(draw: st.DrawFn) -> tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray,
                                   tuple[np.ndarray, ...], frozenset[int]]:
    x1, ys1 = draw(source(draw(st.integers(1, 3))))
    x2, ys2 = draw(source(draw(st.integers(1, 3))))
    total = len(ys1) + len(ys2)
    marks = frozenset(draw(st.sets(st.integers(0, total - 1), max_size=total)))
    return x1, ys1, x2, ys2, marks


@settings(max_examples=60, deadline=None)
@given(case())
def test_grid_own_values_and_markers(args: tuple[np.ndarray, tuple[np.ndarray, ...],
                                                 np.ndarray, tuple[np.ndarray, ...],
                                                 frozenset[int]]) -> None:
    x1, ys1, x2, ys2, marks = args
    out = merge_on_grid(x1, ys1, x2, ys2, marks=marks)
    grid, series = out[0], out[1:]
    assert len(series) == len(ys1) + len(ys2)
    assert grid.tolist() == sorted(set(x1.tolist()) | set(x2.tolist()))
    position = {x: i for i, x in enumerate(grid.tolist())}
    sources = [(x1, y) for y in ys1] + [(x2, y) for y in ys2]
    for k, ((x, y), s) in enumerate(zip(sources, series, strict=True)):
        assert s.shape == grid.shape
        own = [position[v] for v in x.tolist()]
        # Own values at own points, exactly.
        np.testing.assert_array_equal(s[own], y)
        others = sorted(set(range(len(grid))) - set(own))
        if k in marks:
            assert np.isnan(s[others]).all()
        else:  # finite within its own x range, not drawn (NaN) outside it
            inside = (grid >= x.min()) & (grid <= x.max())
            assert np.isfinite(s[inside]).all() and np.isnan(s[~inside]).all()


@settings(max_examples=60, deadline=None)
@given(case(), st.booleans())
def test_interpolated_curve_values_lie_between_neighbours(
        args: tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray, tuple[np.ndarray, ...],
                    frozenset[int]], ascending: bool) -> None:
    x1, ys1, x2, ys2, _ = args
    ys1 = tuple(np.sort(y) if ascending else np.sort(y)[::-1] for y in ys1)  # monotone
    out = merge_on_grid(x1, ys1, x2, ys2)
    grid = out[0]
    for y, s in zip(ys1, out[1:1 + len(ys1)], strict=True):
        diffs = np.diff(s[np.isfinite(s)])
        assert (diffs >= -1e-9).all() if ascending else (diffs <= 1e-9).all()
        for g, v in zip(grid, s, strict=True):
            j = int(np.searchsorted(x1, g))
            if j < len(x1) and x1[j] == g:
                assert v == y[j]
            elif j == 0 or j == len(x1):  # outside the curve's own points: not drawn
                assert np.isnan(v)
            else:
                lo, hi = sorted((y[j - 1], y[j]))
                assert lo - 1e-9 <= v <= hi + 1e-9
                # Linear in x between the neighbours.
                t = (g - x1[j - 1]) / (x1[j] - x1[j - 1])
                expected = y[j - 1] + t * (y[j] - y[j - 1])
                assert abs(v - expected) <= 1e-9 * (1.0 + abs(expected))


def test_a_worked_example() -> None:
    x1 = np.array([0.0, 1.0, 2.0])
    x2 = np.array([0.5, 2.0, 3.0])
    curve1, mark1 = np.array([0.0, 10.0, 20.0]), np.array([1.0, 2.0, 3.0])
    curve2, mark2 = np.array([5.0, 6.0, 7.0]), np.array([np.nan, 9.0, np.nan])
    grid, c1, m1, c2, m2 = merge_on_grid(x1, (curve1, mark1), x2, (curve2, mark2),
                                         marks=frozenset({1, 3}))
    np.testing.assert_array_equal(grid, [0.0, 0.5, 1.0, 2.0, 3.0])
    np.testing.assert_array_equal(c1, [0.0, 5.0, 10.0, 20.0, np.nan])
    np.testing.assert_array_equal(m1, [1.0, np.nan, 2.0, 3.0, np.nan])
    np.testing.assert_allclose(c2, [np.nan, 5.0, 5.0 + 1.0 / 3.0, 6.0, 7.0], rtol=1e-15)
    np.testing.assert_array_equal(m2, [np.nan, np.nan, np.nan, 9.0, np.nan])


def test_a_one_point_marker_of_the_other_source() -> None:
    x1 = np.linspace(0.0, 1.0, 5)
    grid, c1, m2 = merge_on_grid(x1, (x1 ** 2,), np.array([0.3]), (np.array([7.0]),),
                                 marks=frozenset({1}))
    assert grid.tolist() == [0.0, 0.25, 0.3, 0.5, 0.75, 1.0]
    assert c1[2] == 0.0625 + (0.25 - 0.0625) * (0.3 - 0.25) / 0.25
    assert np.isnan(m2[[0, 1, 3, 4, 5]]).all() and m2[2] == 7.0
