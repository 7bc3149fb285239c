"""Pure convex geometry for the constraint spaces: polygons and polytopes.

Nothing here knows about designs. Half-spaces follow scipy's convention: a row
``[a_1 … a_d, c]`` means ``a·x + c ≤ 0``; rows returned by this module have
unit normals ``a`` (so ``−c`` is the support value, the facet's distance from
the origin along ``a``).

- :class:`Polygon`, :class:`Polytope`: the frozen results (read-only arrays).
- :func:`polygon_from_halfspaces`: exact sort-by-angle half-plane intersection
  (duplicate and redundant constraints removed, vertices counter-clockwise).
- :func:`polytope_from_halfspaces`: 3-D vertices by scipy's
  ``HalfspaceIntersection``, facets (coplanar triangles merged) ordered
  counter-clockwise seen from outside.

Zonotopes (the attainable wrench set) are in :mod:`studio.analysis.zonotope`.
"""

from __future__ import annotations

import itertools
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection, QhullError, cKDTree

from studio.arrays import readonly

Mat = NDArray[np.float64]

RTOL: float = 1e-9
"""Relative tolerance of the geometric decisions (tightness, duplicates, degeneracy)."""


def _json_float(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


@dataclass(frozen=True, eq=False)
class Polygon:
    """A bounded convex polygon (arrays read-only)."""

    vertices: Mat
    """(k, 2) vertices in counter-clockwise order (no repeats)."""
    halfspaces: Mat
    """(k, 3) rows [a, b, c]: a·x + b·y + c ≤ 0 with (a, b) unit; row i is the edge from
    vertex i to vertex i + 1 (mod k). Duplicate and redundant constraints are removed."""
    axes: tuple[str, str]
    """Names of the two coordinates."""

    @property
    def edges(self) -> int:
        """Number of sides."""
        return int(self.vertices.shape[0])

    def extent(self, direction: Any) -> float:
        """Largest t with t·direction inside (the polygon must contain the origin)."""
        return _extent(self.halfspaces, direction)

    def contains(self, point: Any, *, tol: float = 1e-9) -> bool:
        """True when ``point`` satisfies every half-space within ``tol``."""
        p = np.asarray(point, dtype=float)
        return bool(np.all(self.halfspaces[:, :2] @ p + self.halfspaces[:, 2] <= tol))

    def to_json(self) -> dict[str, Any]:
        """Plain lists: ``axes``, ``vertices``, ``halfspaces``, ``edges``."""
        return {
            "axes": list(self.axes),
            "vertices": self.vertices.tolist(),
            "halfspaces": self.halfspaces.tolist(),
            "edges": self.edges,
        }


@dataclass(frozen=True, eq=False)
class Polytope:
    """A bounded convex polytope in 3-D (arrays read-only)."""

    vertices: Mat
    """(k, 3) vertices (no repeats)."""
    facets: tuple[tuple[int, ...], ...]
    """One entry per face: indices into ``vertices`` ordered counter-clockwise seen from
    outside; coplanar triangles are merged. For a full-dimensional polytope facet f lies
    on half-space f. A flat (2-D) set has its polygon as the only entry; lower: none."""
    halfspaces: Mat
    """(m, 4) rows [a, c]: a·x + c ≤ 0 with a unit (scipy convention), no duplicates or
    redundant rows. A set of lower dimension has pairs ±a for its flat directions."""
    axes: tuple[str, str, str]
    """Names of the three coordinates."""
    units: str
    """Units of the coordinates ("" when non-dimensional)."""
    dimension: int = 3
    """Affine dimension of the set (3 unless degenerate)."""

    @property
    def normals(self) -> Mat:
        """(m, 3) unit outward facet normals."""
        return self.halfspaces[:, :3]

    @property
    def offsets(self) -> Mat:
        """(m,) support values: normals·x ≤ offsets (units of the coordinates)."""
        return -self.halfspaces[:, 3]

    def extent(self, direction: Any) -> float:
        """Largest t with t·direction inside (the polytope must contain the origin)."""
        return _extent(self.halfspaces, direction)

    def contains(self, point: Any, *, tol: float = 1e-9) -> bool:
        """True when ``point`` satisfies every half-space within ``tol``."""
        p = np.asarray(point, dtype=float)
        return bool(np.all(self.normals @ p - self.offsets <= tol))

    def to_json(self) -> dict[str, Any]:
        """Plain lists: ``axes``, ``units``, ``dimension``, ``vertices``, ``facets``,
        ``normals``, ``offsets``."""
        return {
            "axes": list(self.axes),
            "units": self.units,
            "dimension": self.dimension,
            "vertices": self.vertices.tolist(),
            "facets": [list(f) for f in self.facets],
            "normals": self.normals.tolist(),
            "offsets": [_json_float(x) for x in self.offsets],
        }


def cross3(a: Mat, b: Mat) -> Mat:
    """Row-wise cross product of (K, 3) arrays (cheaper than ``np.cross`` for small K)."""
    return a[:, _R1] * b[:, _R2] - a[:, _R2] * b[:, _R1]


_R1 = np.array([1, 2, 0])
_R2 = np.array([2, 0, 1])


def _extent(halfspaces: Mat, direction: Any) -> float:
    d = np.asarray(direction, dtype=float)
    a = halfspaces[:, :-1] @ d
    pos = a > 0
    if not pos.any():
        return float("inf")
    return float(np.min(-halfspaces[pos, -1] / a[pos]))


# --------------------------------------------------------------------------- helpers


def unique_rows(x: Mat, tol: float) -> NDArray[np.intp]:
    """Indices (sorted) of the rows of ``x`` kept after dropping every row within ``tol``
    (Euclidean) of an earlier kept cluster member."""
    k = x.shape[0]
    if k < 2:
        return np.arange(k)
    if k <= 48:  # pairwise is cheaper than building a tree
        close = np.abs(x[:, None, :] - x[None, :, :]).max(axis=2) <= tol
        close &= _strictly_upper(k)
        dup = close.any(axis=0)
        return np.flatnonzero(~dup) if dup.any() else np.arange(k)
    pairs = cKDTree(x).query_pairs(tol, p=np.inf, output_type="ndarray")
    keep = np.ones(x.shape[0], dtype=bool)
    if pairs.size:
        keep[pairs.max(axis=1)] = False
    return np.flatnonzero(keep)


@lru_cache(maxsize=64)
def _strictly_upper(k: int) -> NDArray[np.bool_]:
    """(k, k) mask of i < j."""
    return readonly(np.triu(np.ones((k, k), dtype=bool), 1))


def unique_rows_grid(x: Mat, cell: float) -> NDArray[np.intp]:
    """Indices (sorted) of the first row of each ``cell``-sized grid box (fast; rows that
    straddle a cell boundary may both survive, so use it only where duplicates are harmless)."""
    q = np.round(x / cell)
    order = np.lexsort(q.T[::-1])
    qs = q[order]
    first = np.r_[True, np.any(qs[1:] != qs[:-1], axis=1)]
    return np.sort(order[first])


def normalise_halfspaces(halfspaces: Any) -> Mat | None:
    """Unit-normal copy of ``halfspaces`` (scipy convention) without duplicates (exactly for
    up to 48 rows; on a grid for more, where a rare survivor is harmless).

    Rows with a zero normal are dropped when trivially satisfied; None when such a row
    is violated (the set is empty).
    """
    h = np.asarray(halfspaces, dtype=float)
    norms = np.sqrt(np.add.reduce(h[:, :-1] * h[:, :-1], axis=1))
    flat = norms <= RTOL * max(float(norms.max(initial=0.0)), 1e-300)
    if flat.any():
        if (h[flat, -1] > 0).any():
            return None
        h, norms = h[~flat], norms[~flat]
    h = h / norms[:, None]
    tol = RTOL * max(1.0, float(np.abs(h[:, -1]).max(initial=0.0)))
    keep = unique_rows(h, tol) if h.shape[0] <= 48 else unique_rows_grid(h, 16 * tol)
    return h[keep]


def interior_point(halfspaces: Mat, *, hints: tuple[Any, ...] = (), tol: float) -> Mat | None:
    """A point strictly inside unit-normal ``halfspaces`` (margin > 1000·``tol``), or None.

    Tries ``hints`` (points, or callables returning a point or None, called only when
    reached) and the origin first; otherwise one Chebyshev-centre LP.
    """
    a, b = halfspaces[:, :-1], -halfspaces[:, -1]
    d = a.shape[1]
    for hint in (*hints, np.zeros(d)):
        x = hint() if callable(hint) else hint
        if x is not None and float(np.min(b - a @ np.asarray(x, dtype=float))) > 1e3 * tol:
            return np.asarray(x, dtype=float)
    big = 1e6 * max(1.0, float(np.max(np.abs(b))))
    res = linprog(
        np.r_[np.zeros(d), -1.0],
        A_ub=np.column_stack([a, np.ones(a.shape[0])]),
        b_ub=b,
        bounds=[(-big, big)] * d + [(0.0, big)],
        method="highs",
    )
    if res.status != 0 or res.x[-1] <= 1e3 * tol:
        return None
    return np.asarray(res.x[:d])


def _vertices(h: Mat, x0: Mat, tol: float) -> tuple[Mat, NDArray[np.intp] | None] | None:
    """Distinct vertices of the half-space intersection and, for more than 48 half-spaces,
    the indices of those through at least one vertex (the others are redundant)."""
    try:
        hsi = HalfspaceIntersection(h, x0)
    except QhullError:
        return None
    pts = hsi.intersections
    if not np.isfinite(pts).all():
        return None
    incident = None
    if h.shape[0] > 48:
        incident = np.unique(np.concatenate([np.asarray(f, dtype=np.intp)
                                             for f in hsi.dual_facets]))
    return pts[unique_rows(pts, 10 * tol)], incident


def order_facets(vertices: Mat, normals: Mat, offsets: Mat, tol: float
                 ) -> tuple[NDArray[np.intp], tuple[tuple[int, ...], ...]]:
    """Faces of a 3-D polytope: the indices of the half-spaces that are facets (≥ 3 tight
    vertices) and, for each, its vertex indices ordered counter-clockwise seen from outside."""
    tight = np.abs(normals @ vertices.T - offsets[:, None]) <= tol  # (m, k)
    count = tight.sum(axis=1)
    keep = np.flatnonzero(count >= 3)
    nrm, t, cnt = normals[keep], tight[keep], count[keep]
    centre = (t @ vertices) / cnt[:, None]
    # in-plane frame: u from the centre to a vertex of the face, v = n × u (same length)
    u = vertices[np.argmax(t, axis=1)] - centre
    v = cross3(nrm, u)
    f = nrm.shape[0]
    rel = np.concatenate([u, v]) @ vertices.T  # (2f, k)
    rel -= np.einsum("ij,ij->i", np.concatenate([u, v]), np.concatenate([centre, centre])
                     )[:, None]
    order = np.argsort(np.where(t, np.arctan2(rel[f:], rel[:f]), np.inf), axis=1).tolist()
    facets = tuple(tuple(row[:c]) for row, c in zip(order, cnt.tolist(), strict=True))
    return keep, facets


# ----------------------------------------------------------------- H-polytopes


def polygon_from_halfspaces(halfspaces: Any, *, axes: tuple[str, str]) -> Polygon | None:
    """The bounded polygon ``{x : a·x + c ≤ 0}``; None when empty, a point or a segment,
    or unbounded.

    Sort-by-angle half-plane intersection (exact, no LP, no hull): for the few constraints
    of the seed's polygons plain floats beat array calls.
    """
    lines = []
    for a, b, c in np.asarray(halfspaces, dtype=float).tolist():
        norm = math.hypot(a, b)
        if norm == 0.0:
            if c > 0:
                return None
            continue
        lines.append((math.atan2(b, a), a / norm, b / norm, c / norm))
    if len(lines) < 3:
        return None
    tol = RTOL * max(1.0, max(abs(line[3]) for line in lines))
    lines.sort()
    unique: list[tuple[float, float, float, float]] = []
    for line in lines:  # parallel, same direction: keep the tighter (larger c)
        if unique and line[0] - unique[-1][0] < 1e-12:
            if line[3] > unique[-1][3]:
                unique[-1] = line
        else:
            unique.append(line)
    if len(unique) >= 2 and unique[0][0] + 2 * math.pi - unique[-1][0] < 1e-12:
        last = unique.pop()
        if last[3] > unique[0][3]:
            unique[0] = last
    angles = [u[0] for u in unique]
    gaps = [q - p for p, q in itertools.pairwise(angles)]
    if len(unique) < 3 or max([*gaps, angles[0] + 2 * math.pi - angles[-1]]) >= math.pi - 1e-12:
        return None  # the normals do not surround the origin: unbounded

    def meet(p: tuple[float, ...], q: tuple[float, ...]) -> tuple[float, float] | None:
        det = p[1] * q[2] - p[2] * q[1]
        if abs(det) < 1e-14:
            return None
        return ((p[2] * q[3] - q[2] * p[3]) / det, (q[1] * p[3] - p[1] * q[3]) / det)

    def outside(pt: tuple[float, float] | None, line: tuple[float, ...]) -> bool:
        return pt is None or line[1] * pt[0] + line[2] * pt[1] + line[3] >= -tol

    dq: list[tuple[float, float, float, float]] = []
    for line in unique:
        while len(dq) >= 2 and outside(meet(dq[-2], dq[-1]), line):
            dq.pop()
        while len(dq) >= 2 and outside(meet(dq[0], dq[1]), line):
            dq.pop(0)
        dq.append(line)
    while len(dq) >= 3 and outside(meet(dq[-2], dq[-1]), dq[0]):
        dq.pop()
    while len(dq) >= 3 and outside(meet(dq[0], dq[1]), dq[-1]):
        dq.pop(0)
    if len(dq) < 3:
        return None
    verts = [meet(dq[k - 1], dq[k]) for k in range(len(dq))]  # edge k starts at verts[k]
    if any(v is None for v in verts):
        return None
    pts = np.array(verts)
    full = np.array([line[1:] for line in unique])
    if (pts @ full[:, :2].T + full[:, 2] > 10 * tol).any():
        return None  # empty: the kept lines meet outside the others
    x, y = pts[:, 0], pts[:, 1]
    if 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) <= tol * tol:
        return None
    h = np.array([line[1:] for line in dq])
    return Polygon(vertices=readonly(pts), halfspaces=readonly(h), axes=axes)


def polytope_from_halfspaces(halfspaces: Any, *, axes: tuple[str, str, str], units: str = "",
                             hints: tuple[Any, ...] = ()) -> Polytope | None:
    """The bounded polytope ``{x : a·x + c ≤ 0}`` in 3-D; None when empty, flat or unbounded.

    Vertices from scipy's ``HalfspaceIntersection`` (``hints`` are candidate interior
    points, or callables returning one, tried after the origin and before a Chebyshev LP).
    Facets are the half-spaces tight at three or more vertices, each with its vertices in
    order.
    """
    raw = np.asarray(halfspaces, dtype=float)
    h = normalise_halfspaces(raw)
    if h is None or h.shape[0] < 4:
        return None
    tol = RTOL * max(1.0, float(np.abs(h[:, 3]).max()))
    x0 = interior_point(h, hints=hints, tol=tol)
    found = None if x0 is None else _vertices(h, x0, tol)
    if found is None or found[0].shape[0] < 4:
        return None
    pts, incident = found
    if incident is not None:  # drop the half-spaces Qhull found redundant
        h = h[incident]
    keep, facets = order_facets(pts, h[:, :3], -h[:, 3], 10 * tol)
    hk = h[keep]
    if raw.shape[0] > 48:  # de-duplicated on a grid: a twin of a facet may remain
        exact = unique_rows(hk, tol)
        if exact.size < hk.shape[0]:
            hk, facets = hk[exact], tuple(facets[i] for i in exact)
    if len(facets) < 4:
        return None
    return Polytope(vertices=readonly(pts), facets=facets, halfspaces=readonly(hk),
                    axes=axes, units=units)


COMBINATION_CACHE_BYTES = 32 * 1024 * 1024
"""Most bytes :func:`combinations` keeps cached (least recently used tables go first; a table
larger than this is built each time, never kept: C(48, 5) alone is 68 MB)."""

_combination_cache: OrderedDict[tuple[int, int], NDArray[np.intp]] = OrderedDict()
_combination_lock = threading.Lock()


def combinations(n: int, k: int) -> NDArray[np.intp]:
    """(C(n, k), k) read-only index table of all k-subsets of range(n), lexicographic (as
    ``itertools.combinations``), built with numpy and cached up to
    :data:`COMBINATION_CACHE_BYTES`."""
    key = (int(n), int(k))
    with _combination_lock:
        table = _combination_cache.get(key)
        if table is not None:
            _combination_cache.move_to_end(key)
            return table
    table = readonly(_combination_table(*key))
    if table.nbytes <= COMBINATION_CACHE_BYTES:
        with _combination_lock:
            _combination_cache[key] = table
            total = sum(t.nbytes for t in _combination_cache.values())
            while total > COMBINATION_CACHE_BYTES:
                _, dropped = _combination_cache.popitem(last=False)
                total -= dropped.nbytes
    return table


def _combination_table(n: int, k: int) -> NDArray[np.intp]:
    """All k-subsets of range(n) in lexicographic order, one column at a time: each row is
    extended by every index above its last one (no Python tuple per subset)."""
    if k < 0:
        raise ValueError(f"combinations: k = {k} must be >= 0")
    if k == 0:
        return np.zeros((1, 0), dtype=np.intp)
    if k > n:
        return np.zeros((0, k), dtype=np.intp)
    table = np.arange(n - k + 1, dtype=np.intp)[:, None]
    for column in range(1, k):
        last = table[:, -1]
        # room for this column: the rest of the row must still fit below n
        counts = (n - k + column) - last
        rows = np.repeat(np.arange(table.shape[0]), counts)
        offsets = np.arange(rows.size) - np.repeat(np.cumsum(counts) - counts, counts)
        table = np.column_stack([table[rows], last[rows] + 1 + offsets])
    return table
