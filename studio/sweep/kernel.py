"""Compiled kernel of the batch engine: hover margins on the exact facets of W, many designs.

For each design the attainable wrench set W = {A·s : 0 ≤ s ≤ ω_max²} is the zonotope of
the generators G = ω_max²·A inside range(A) (orthonormal basis U, rank r). Every
(r − 1)-subset of generators spans a candidate facet plane; its unit normal ν (the
null vector of the subset, by Gauss–Jordan elimination) and support value
Σ_i max(ν·g_i, 0) give a half-space containing W, and the true facets are among them
(directions of dependent subsets are skipped; any extra supporting half-space leaves
the minima below unchanged). From the slacks at the hover wrench h the kernel takes

- the margins along ±e_k (:func:`studio.analysis.wrench_set.hover_margins`),
- the radius of the largest disk in the (Fx, Fy) slice and of the largest ball in the
  torque slice around h (:mod:`studio.analysis.metrics`),

without storing the facets. numba pays here: up to C(12, 5) = 792 planes per design.
The kernels release the GIL (``nogil``), so a search on a thread of the app's server
does not stall the other sessions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from studio.numba_cache import njit

Mat = NDArray[np.float64]


@njit(cache=True, nogil=True)
def _null_vector(a: Mat, r: int, out: Mat, piv: NDArray[np.int64]
                 ) -> bool:  # pragma: no cover - compiled
    """Unit null vector of the (r − 1, r) matrix ``a`` (overwritten) into ``out``; False if
    rank < r − 1. ``piv`` is (max(r − 1, 1),) work space."""
    rows = r - 1
    scale = 0.0
    for i in range(rows):
        for j in range(r):
            scale = max(scale, abs(a[i, j]))
    eps = 1e-12 * scale
    free = -1
    row = 0
    for col in range(r):
        best = row
        bv = 0.0
        if row < rows:
            bv = abs(a[row, col])
            for k in range(row + 1, rows):
                if abs(a[k, col]) > bv:
                    best = k
                    bv = abs(a[k, col])
        if row >= rows or bv <= eps:
            if free >= 0:
                return False
            free = col
            continue
        if best != row:
            for j in range(r):
                t = a[row, j]
                a[row, j] = a[best, j]
                a[best, j] = t
        p = a[row, col]
        for k in range(rows):
            if k != row:
                f = a[k, col] / p
                if f != 0.0:
                    for j in range(r):
                        a[k, j] -= f * a[row, j]
        piv[row] = col
        row += 1
    if free < 0:
        return False
    for j in range(r):
        out[j] = 0.0
    out[free] = 1.0
    for k in range(rows):
        out[piv[k]] = -a[k, free] / a[k, piv[k]]
    norm = 0.0
    for j in range(r):
        norm += out[j] * out[j]
    norm = np.sqrt(norm)
    for j in range(r):
        out[j] /= norm
    return True


@njit(cache=True, nogil=True)
def _supports(nu: Mat, g: Mat, h: Mat, r: int, n: int) -> tuple[float, float, float, float]:
    """``(offp, offm, sp, sm)`` of the plane pair ±ν: the support values Σ max(±ν·g_i, 0)
    of the generators ``g (r, n)`` and the slacks of ``h (r,)`` in both half-spaces."""
    offp = 0.0
    offm = 0.0
    for i in range(n):
        p = 0.0
        for j in range(r):
            p += nu[j] * g[j, i]
        if p > 0.0:
            offp += p
        else:
            offm -= p
    nh = 0.0
    for j in range(r):
        nh += nu[j] * h[j]
    return offp, offm, offp - nh, offm + nh


@njit(cache=True, nogil=True)
def _tighten(t: Mat, k: int, v: float, spc: float, smc: float, tol: float) -> None:
    """Lower the margins ``t[k]`` (+e_k) and ``t[6 + k]`` (−e_k) by the plane pair whose
    normal has component ``v`` along e_k and clipped slacks ``spc``, ``smc``."""
    if v > tol:
        t[k] = min(t[k], spc / v)
        t[6 + k] = min(t[6 + k], smc / v)
    elif v < -tol:
        t[6 + k] = min(t[6 + k], spc / -v)
        t[k] = min(t[k], smc / -v)


@njit(cache=True, nogil=True)
def hover_set_kernel(generators: Mat, basis: Mat, hover: Mat, combos: NDArray[np.int64],
                     tol: float, margins: Mat, disk: Mat, ball: Mat,
                     inside: NDArray[np.bool_]) -> None:  # pragma: no cover - compiled
    """Fill ``margins (B, 12)`` (+e_k then −e_k), ``disk (B,)``, ``ball (B,)`` and
    ``inside (B,)`` for generators ``(B, 6, n)`` (ω_max²·A), range bases ``(B, 6, r)``, the
    hover wrench ``(6,)`` and the ``(C, r − 1)`` generator subsets. Raw minima: the
    caller applies the range rules and NaN outside W."""
    nb, _, n = generators.shape
    r = basis.shape[2]
    m = np.empty((max(r - 1, 1), r))
    nu = np.empty(r)
    nu6 = np.empty(6)
    piv = np.empty(max(r - 1, 1), dtype=np.int64)
    for b in range(nb):
        u = basis[b]
        g = u.T @ generators[b]  # (r, n)
        hr = u.T @ hover
        resid = hover - u @ hr
        off_range = np.sqrt(np.sum(resid * resid))
        t = np.full(12, np.inf)
        dmin = np.inf
        bmin = np.inf
        slack_min = np.inf
        scale = 0.0
        for c in range(combos.shape[0]):
            for k in range(r - 1):
                col = combos[c, k]
                for j in range(r):
                    m[k, j] = g[j, col]
            if not _null_vector(m, r, nu, piv):
                continue
            for i in range(6):
                acc = 0.0
                for j in range(r):
                    acc += u[i, j] * nu[j]
                nu6[i] = acc
            offp, offm, sp, sm = _supports(nu, g, hr, r, n)
            slack_min = min(slack_min, sp, sm)
            scale = max(scale, offp, offm)
            spc = max(sp, 0.0)
            smc = max(sm, 0.0)
            for k in range(6):
                _tighten(t, k, nu6[k], spc, smc, tol)
            nxy = np.sqrt(nu6[0] * nu6[0] + nu6[1] * nu6[1])
            if nxy > tol:
                dmin = min(dmin, min(spc, smc) / nxy)
            nt = np.sqrt(nu6[3] * nu6[3] + nu6[4] * nu6[4] + nu6[5] * nu6[5])
            if nt > tol:
                bmin = min(bmin, min(spc, smc) / nt)
        tol_s = tol * max(scale, 1.0)
        inside[b] = off_range <= tol_s and slack_min >= -tol_s
        for k in range(12):
            margins[b, k] = t[k]
        disk[b] = dmin
        ball[b] = bmin


@njit(cache=True, nogil=True)
def hover_set_kernel_symmetric(generators: Mat, hover: Mat, reps: NDArray[np.int64],
                               cos_k: Mat, sin_k: Mat, tol: float, margins: Mat, disk: Mat,
                               ball: Mat, inside: NDArray[np.bool_]
                               ) -> None:  # pragma: no cover - compiled
    """:func:`hover_set_kernel` for full-rank designs of the symmetric family at a hover
    wrench h = (0, 0, F_z, 0, 0, 0). W and h are invariant under the rotor shift i → i + 2
    (generator g_{i+2} = R·g_i, R = R_z(−4π/n) on force and torque) and the mirror
    i → n + 1 − i (g = T·g_i, T = diag(1, −1, 1, −1, 1, −1): y-reflection of the force,
    the axial torque reflected with the spins swapped). An orthogonal symmetry L keeps the
    slack of every supporting half-space (h_W(L·ν) = h_W(ν), L·ν·h = ν·h), so one subset
    per orbit (``reps (C', 5)``) is solved and its images R^k·ν, T·R^k·ν only re-read;
    ``cos_k``, ``sin_k`` (n/2,) are those of −4πk/n."""
    nb, _, n = generators.shape
    r = 6
    m = np.empty((r - 1, r))
    nu = np.empty(r)
    piv = np.empty(r - 1, dtype=np.int64)
    orbit = cos_k.shape[0]
    for b in range(nb):
        g = generators[b]
        t = np.full(12, np.inf)
        dmin = np.inf
        bmin = np.inf
        slack_min = np.inf
        scale = 0.0
        for c in range(reps.shape[0]):
            for k in range(r - 1):
                col = reps[c, k]
                for j in range(r):
                    m[k, j] = g[j, col]
            if not _null_vector(m, r, nu, piv):
                continue
            offp, offm, sp, sm = _supports(nu, g, hover, r, n)
            slack_min = min(slack_min, sp, sm)
            scale = max(scale, offp, offm)
            spc = max(sp, 0.0)
            smc = max(sm, 0.0)
            nxy = np.sqrt(nu[0] * nu[0] + nu[1] * nu[1])
            if nxy > tol:
                dmin = min(dmin, min(spc, smc) / nxy)
            nt = np.sqrt(nu[3] * nu[3] + nu[4] * nu[4] + nu[5] * nu[5])
            if nt > tol:
                bmin = min(bmin, min(spc, smc) / nt)
            for q in range(orbit):
                co = cos_k[q]
                si = sin_k[q]
                for mirror in range(2):
                    for k in range(6):
                        if k == 0 or k == 3:
                            v = co * nu[k] - si * nu[k + 1]
                        elif k == 1 or k == 4:
                            v = si * nu[k - 1] + co * nu[k]
                        else:
                            v = nu[k]
                        if mirror == 1 and (k == 1 or k == 3 or k == 5):
                            v = -v
                        _tighten(t, k, v, spc, smc, tol)
        tol_s = tol * max(scale, 1.0)
        inside[b] = slack_min >= -tol_s
        for k in range(12):
            margins[b, k] = t[k]
        disk[b] = dmin
        ball[b] = bmin


@njit(cache=True, nogil=True)
def volume3_kernel(generators: Mat) -> Mat:  # pragma: no cover - compiled
    """(B,) Σ_{i<j<k} |det(g_i, g_j, g_k)| for ``(B, 3, n)`` generators: the volume of the
    zonotope Σ[0, g_i] (:func:`studio.analysis.metrics.zonotope_volume3`, compiled)."""
    nb, _, n = generators.shape
    out = np.zeros(nb)
    for b in range(nb):
        g = generators[b]
        acc = 0.0
        for j in range(n):
            for k in range(j + 1, n):
                cx = g[1, j] * g[2, k] - g[2, j] * g[1, k]
                cy = g[2, j] * g[0, k] - g[0, j] * g[2, k]
                cz = g[0, j] * g[1, k] - g[1, j] * g[0, k]
                for i in range(j):
                    acc += abs(g[0, i] * cx + g[1, i] * cy + g[2, i] * cz)
        out[b] = acc
    return out
