"""Pure convex geometry for the constraint spaces: polygons, polytopes and zonotopes.

Nothing here knows about designs. Half-spaces follow scipy's convention: a row
``[a_1 … a_d, c]`` means ``a·x + c ≤ 0``; rows returned by this module have
unit normals ``a`` (so ``−c`` is the support value, the facet's distance from
the origin along ``a``).

- :func:`polygon_from_halfspaces`, :func:`polytope_from_halfspaces`: vertex and
  facet enumeration of a bounded H-polytope (scipy ``HalfspaceIntersection``),
  with duplicate and redundant constraints removed.
- :func:`zonotope_halfspaces`: exact facet enumeration of a full-dimensional
  zonotope ``{c + G·t : −½ ≤ t ≤ ½}`` in any dimension d (each facet normal is
  the generalised cross product of d − 1 generators; its offset is the support
  function), vectorised, no LP.
- :func:`zonotope3`: the same in 3-D plus exact combinatorial vertex and facet
  enumeration (every vertex is ``c + G·σ/2`` for a sign vector σ).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection, QhullError, cKDTree

Mat = NDArray[np.float64]

RTOL: float = 1e-9
"""Relative tolerance of the geometric decisions (tightness, duplicates, degeneracy)."""


def _frozen(a: NDArray[Any]) -> NDArray[Any]:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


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
    if not np.any(pos):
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
    return _frozen(np.triu(np.ones((k, k), dtype=bool), 1))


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
    norms = np.sqrt(np.einsum("ij,ij->i", h[:, :-1], h[:, :-1]))
    flat = norms <= RTOL * max(float(norms.max(initial=0.0)), 1e-300)
    if flat.any():
        if np.any(h[flat, -1] > 0):
            return None
        h, norms = h[~flat], norms[~flat]
    h = h / norms[:, None]
    tol = RTOL * max(1.0, float(np.abs(h[:, -1]).max(initial=0.0)))
    keep = unique_rows(h, tol) if h.shape[0] <= 48 else unique_rows_grid(h, 16 * tol)
    return h[keep]


def interior_point(halfspaces: Mat, *, hints: tuple[Any, ...] = (), tol: float) -> Mat | None:
    """A point strictly inside unit-normal ``halfspaces`` (margin > 1000·``tol``), or None.

    Tries the origin and ``hints`` first (points, or callables returning a point or None,
    called only when reached); otherwise one Chebyshev-centre LP.
    """
    a, b = halfspaces[:, :-1], -halfspaces[:, -1]
    d = a.shape[1]
    for hint in (np.zeros(d), *hints):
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


def _vertices(h: Mat, x0: Mat, tol: float) -> Mat | None:
    try:
        pts = HalfspaceIntersection(h, x0).intersections
    except QhullError:
        return None
    if not np.all(np.isfinite(pts)):
        return None
    return pts[unique_rows(pts, 10 * tol)]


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
    if np.any(pts @ full[:, :2].T + full[:, 2] > 10 * tol):
        return None  # empty: the kept lines meet outside the others
    x, y = pts[:, 0], pts[:, 1]
    if 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) <= tol * tol:
        return None
    h = np.array([line[1:] for line in dq])
    return Polygon(vertices=_frozen(pts), halfspaces=_frozen(h), axes=axes)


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
    pts = None if x0 is None else _vertices(h, x0, tol)
    if pts is None or pts.shape[0] < 4:
        return None
    keep, facets = order_facets(pts, h[:, :3], -h[:, 3], 10 * tol)
    hk = h[keep]
    if raw.shape[0] > 48:  # de-duplicated on a grid: a twin of a facet may remain
        exact = unique_rows(hk, tol)
        if exact.size < hk.shape[0]:
            hk, facets = hk[exact], tuple(facets[i] for i in exact)
    if len(facets) < 4:
        return None
    return Polytope(vertices=_frozen(pts), facets=facets, halfspaces=_frozen(hk),
                    axes=axes, units=units)


# ------------------------------------------------------------------- zonotopes


_CHUNK = 256
"""Subsets per block in :func:`hyperplane_normals`."""


@lru_cache(maxsize=64)
def _combinations(n: int, k: int) -> NDArray[np.intp]:
    return _frozen(np.array(list(itertools.combinations(range(n), k)), dtype=np.intp)
                   .reshape(-1, k))


@lru_cache(maxsize=16)
def _laplace_tables(d: int) -> tuple[tuple[NDArray[np.intp], NDArray[np.intp], Mat], ...]:
    """Per level k = 2..d−1: for each k-row subset R of range(d) the rows R_p, the index of
    the (k−1)-subset R∖R_p and the Laplace sign (expansion along column k−1)."""
    tables = []
    for k in range(2, d):
        prev = {r: i for i, r in enumerate(itertools.combinations(range(d), k - 1))}
        rows, sub, sign = [], [], []
        for r in itertools.combinations(range(d), k):
            rows.append(r)
            sub.append([prev[r[:p] + r[p + 1:]] for p in range(k)])
            sign.append([(-1.0) ** (p + k - 1) for p in range(k)])
        tables.append((np.array(rows, dtype=np.intp), np.array(sub, dtype=np.intp),
                       np.array(sign)))
    return tuple(tables)


def hyperplane_normals(generators: Mat) -> Mat:
    """(K, d) generalised cross products of every (d − 1)-subset of the columns of the
    (d, n) ``generators`` (zero rows for dependent subsets), by Laplace expansion."""
    d, n = generators.shape
    if d == 1:
        return np.ones((1, 1))
    combos = _combinations(n, d - 1)
    if d == 3:
        return cross3(generators[:, combos[:, 0]].T, generators[:, combos[:, 1]].T)
    tables = _laplace_tables(d)
    chunks = []
    for start in range(0, combos.shape[0], _CHUNK):  # small temporaries: no page faults
        m = np.ascontiguousarray(generators[:, combos[start:start + _CHUNK].T])  # (d, d−1, K)
        minors = np.ascontiguousarray(m[:, 0, :])  # 1×1 minors, rows = 1-subsets in order
        for k, (rows, sub, sign) in enumerate(tables, start=2):
            minors = (m[rows, k - 1, :] * minors[sub] * sign[:, :, None]).sum(axis=1)
        chunks.append(minors)
    minors = np.concatenate(chunks, axis=1)
    # minors[j] is the (d−1)-row subset missing row d−1−j (lexicographic order).
    missing = d - 1 - np.arange(d)
    normals = np.empty((combos.shape[0], d))
    normals[:, missing] = (minors * ((-1.0) ** missing)[:, None]).T
    return normals


def _facet_planes(g: Mat) -> tuple[Mat, Mat]:
    """Distinct facet planes of the zonotope of the (d, n) generators ``g`` (one unit normal
    per plane, either orientation) and the projections normals·g (K, n)."""
    d = g.shape[0]
    if d == 1:
        unit = np.ones((1, 1))
        return unit, unit @ g
    if g.shape[1] == d:  # a parallelotope: the facet normals are the rows of G⁻¹
        try:
            raw = np.linalg.inv(g)
        except np.linalg.LinAlgError:
            raw = np.zeros((d, d))
    else:
        raw = hyperplane_normals(g)
    norm = np.sqrt(np.einsum("ij,ij->i", raw, raw))
    ok = norm > RTOL * float(norm.max(initial=0.0))
    if not np.any(ok):
        raise ValueError(f"generators of rank < {d}: the zonotope is not full-dimensional")
    unit = raw[ok] / norm[ok, None]
    if unit.shape[0] <= 256:  # duplicates up to sign, pairwise
        same = np.abs(unit @ unit.T) > 1.0 - 1e-12
        if same.sum() > unit.shape[0]:  # some plane found twice: keep its first normal
            unit = unit[~np.triu(same, 1).any(axis=0)]
    else:  # canonical orientation, then a grid (a rare surviving twin is harmless)
        lead = np.argmax(np.abs(unit) > 1e-6, axis=1)
        unit *= np.sign(unit[np.arange(unit.shape[0]), lead])[:, None]
        unit = unit[unique_rows_grid(unit, 1e-9)]
    return unit, unit @ g


def zonotope_halfspaces(generators: Any, centre: Any) -> tuple[Mat, Mat]:
    """Exact facets of the full-dimensional zonotope ``{centre + G·t : −½ ≤ t_i ≤ ½}``.

    Returns unit ``normals (m, d)`` and ``offsets (m,)`` with ``normals·x ≤ offsets``
    (both orientations of every distinct facet plane; parallel generator pairs and
    duplicate planes removed). Raises ValueError when G does not have rank d.
    """
    g = np.asarray(generators, dtype=float)
    unit, proj = _facet_planes(g)
    support = 0.5 * np.abs(proj).sum(axis=1)
    mid = unit @ np.asarray(centre, dtype=float)
    return np.concatenate([unit, -unit]), np.concatenate([mid + support, support - mid])


def merge_parallel(generators: Mat) -> Mat:
    """(d, p) generators with parallel (or anti-parallel) columns summed and zeros dropped:
    the same zonotope (the segments are centred)."""
    g = np.asarray(generators, dtype=float)
    col = np.sqrt(np.einsum("ij,ij->j", g, g))
    nz = col > RTOL * float(col.max(initial=0.0))
    if not nz.all():
        g, col = g[:, nz], col[nz]
    unit = g / col
    parallel = np.abs(unit.T @ unit) > 1.0 - 1e-12
    rep = np.argmax(parallel, axis=0)  # first parallel column (itself at the latest)
    if np.array_equal(rep, np.arange(rep.size)):
        return g
    keep, label = np.unique(rep, return_inverse=True)
    return unit[:, keep] * np.bincount(label, weights=col)


@lru_cache(maxsize=16)
def _powers(p: int) -> Mat:
    """(p,) 2^k as floats (exact): sign vector → integer key."""
    return _frozen(np.ldexp(1.0, np.arange(p)))


_CORNER_A = np.array([0, 1, 1, 0])
_CORNER_B = np.array([0, 0, 1, 1])


def zonotope3(generators: Any, centre: Any, *, axes: tuple[str, str, str],
              units: str) -> Polytope:
    """The 3-D zonotope ``{centre + G·t : −½ ≤ t ≤ ½}`` with exact vertices, ordered facets
    and half-spaces (combinatorial, no hull computation). Degenerate ranks give the flat
    polygon, segment or point.

    Every vertex is ``c + G·σ/2`` for a sign vector σ; the face with outward normal n has
    σ_k = sign(n·g_k) off the plane and runs through the zonogon of the in-plane generators.
    """
    g = merge_parallel(np.asarray(generators, dtype=float))
    c = np.asarray(centre, dtype=float)
    try:
        unit, proj = _facet_planes(g)
    except ValueError:
        scale = float(np.abs(g).max(initial=0.0))
        rank = int(np.linalg.matrix_rank(g, tol=RTOL * scale)) if scale > 0 else 0
        return _flat_zonotope(g, c, rank, axes=axes, units=units)
    p = g.shape[1]
    pw = _powers(p)
    normals = np.concatenate([unit, -unit])
    proj = np.concatenate([proj, -proj])  # (m, p)
    tight = np.abs(proj) <= 1e-9 * np.sqrt(np.einsum("ij,ij->j", g, g))
    sig = np.sign(proj)
    sig[tight] = 0.0
    offsets = normals @ c + np.abs(proj).sum(axis=1) * 0.5
    count = tight.sum(axis=1)
    generic = np.flatnonzero(count == 2)
    ij = np.nonzero(tight[generic])[1].reshape(-1, 2)
    i, j = ij[:, 0], ij[:, 1]
    s = sig[generic]
    gi, gj = g[:, i].T, g[:, j].T
    ccw = (np.einsum("kj,kj->k", cross3(gi, gj), normals[generic]) > 0)[:, None]
    ca = np.where(ccw, _CORNER_A, _CORNER_A[::-1])  # (Kg, 4): corner order around the face
    cb = np.where(ccw, _CORNER_B, _CORNER_B[::-1])
    keys = [(np.maximum(s, 0.0) @ pw)[:, None] + ca * pw[i][:, None] + cb * pw[j][:, None]]
    base = c + 0.5 * (s @ g.T)
    pos = [base[:, None, :] + (ca[:, :, None] - 0.5) * gi[:, None, :]
           + (cb[:, :, None] - 0.5) * gj[:, None, :]]
    order = [generic]
    for f in np.flatnonzero(count > 2):  # faces with ≥ 3 coplanar generators: zonogons
        signs = _zonogon_signs(g, normals[f], sig[f], np.flatnonzero(tight[f]))
        keys.append(np.maximum(signs, 0.0) @ pw)
        pos.append(c + 0.5 * (signs @ g.T))
        order.append(np.array([f]))
    flat_keys = np.concatenate([k.ravel() for k in keys]).astype(np.intp)
    flat_pos = np.concatenate([q.reshape(-1, 3) for q in pos])
    # each sign vector (bit pattern) is one vertex: number them through a table of 2^p
    present = np.zeros(1 << p, dtype=bool)
    present[flat_keys] = True
    first_of = np.empty(1 << p, dtype=np.intp)
    first_of[flat_keys[::-1]] = np.arange(flat_keys.size - 1, -1, -1)
    number = np.cumsum(present) - 1
    inverse, first = number[flat_keys], first_of[present]
    facets = tuple(map(tuple, inverse[:4 * generic.size].reshape(-1, 4).tolist()))
    start = 4 * generic.size
    for k in keys[1:]:
        facets += (tuple(inverse[start:start + k.size].tolist()),)
        start += k.size
    idx = np.concatenate(order)
    halfspaces = np.column_stack([normals[idx], -offsets[idx]])
    return Polytope(vertices=_frozen(flat_pos[first]), facets=facets,
                    halfspaces=_frozen(halfspaces), axes=axes, units=units, dimension=3)


def _zonogon_signs(g: Mat, normal: Mat, sig: Mat, inplane: NDArray[np.intp]) -> Mat:
    """Sign vectors of the vertices of the face with outward ``normal`` whose in-plane
    generators are ``inplane``, counter-clockwise seen from outside."""
    u = g[:, inplane[0]] / np.linalg.norm(g[:, inplane[0]])
    v = np.cross(normal, u)
    theta = np.arctan2(v @ g[:, inplane], u @ g[:, inplane])
    theta[0] = 0.0  # u is that generator (parallel ones were merged)
    flip = (theta < 0) | (theta >= np.pi)
    orient = np.where(flip, -1.0, 1.0)
    theta = np.where(flip, theta + np.pi, theta) % np.pi
    seq = inplane[np.argsort(theta, kind="stable")]
    state = sig.copy()
    state[inplane] = -orient
    out = [state.copy()]
    for k in [*seq, *seq][:-1]:
        state[k] = -state[k]
        out.append(state.copy())
    return np.array(out)


def _flat_zonotope(g: Mat, c: Mat, rank: int, *, axes: tuple[str, str, str],
                   units: str) -> Polytope:
    """A zonotope of rank < 3 embedded in 3-D (polygon, segment or point)."""
    if rank == 0:
        basis = np.eye(3)
        vertices = c[None, :]
        flat_dirs, inplane, facets = basis, np.zeros((0, 3)), ()
    elif rank == 1:
        d = g[:, 0] / np.linalg.norm(g[:, 0])
        length = float(np.abs(d @ g).sum())
        vertices = np.stack([c - 0.5 * length * d, c + 0.5 * length * d])
        q = np.linalg.svd(d[None, :])[2][1:]
        flat_dirs, inplane, facets = q, d[None, :], ()
    else:
        u = g[:, 0] / np.linalg.norm(g[:, 0])
        m = np.linalg.svd(g.T)[2][2]
        v = np.cross(m, u)
        theta = np.arctan2(v @ g, u @ g)
        theta[0] = 0.0
        flip = (theta < 0) | (theta >= np.pi)
        gh = np.where(flip, -g, g)
        seq = np.argsort(np.where(flip, theta + np.pi, theta) % np.pi, kind="stable")
        start = c - 0.5 * gh.sum(axis=1)
        steps = np.concatenate([gh[:, seq].T, -gh[:, seq].T])[:-1]
        vertices = np.vstack([start, start + np.cumsum(steps, axis=0)])
        edge_n = np.cross(gh[:, seq].T, m)
        edge_n /= np.linalg.norm(edge_n, axis=1, keepdims=True)
        flat_dirs, inplane = m[None, :], np.concatenate([edge_n, -edge_n])
        facets = (tuple(range(vertices.shape[0])),)
    normals = np.concatenate([flat_dirs, -flat_dirs, inplane]) if inplane.size else \
        np.concatenate([flat_dirs, -flat_dirs])
    offsets = normals @ c + 0.5 * np.abs(normals @ g).sum(axis=1)
    return Polytope(vertices=_frozen(vertices), facets=facets,
                    halfspaces=_frozen(np.column_stack([normals, -offsets])),
                    axes=axes, units=units, dimension=rank)
