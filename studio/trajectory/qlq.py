"""The quartic–linear–quartic reference of seed Eq 6.2 (coefficients re-derived, erratum 3).

With Δ = ξ_f − ξ_0, t₁ = ηT, t₂ = (1 − η)T and cruise speed v = Δ/((1 − η)T), the
conditions (ξ, ξ̇, ξ̈ continuous at t₁ and t₂; ξ̇ = ξ̈ = 0 at 0 and T; linear middle)
give, in powers of t as Table 6.1 lays them out::

    0 ≤ t < t₁:   ξ = a₀ + a₃t³ + a₄t⁴,  a₀ = ξ₀,  a₄ = −v/(2t₁³),  a₃ = −2a₄t₁  (a₁ = a₂ = 0)
    t₁ ≤ t < t₂:  ξ = b₀ + b₁t,          b₁ = v,   b₀ = ξ₀ − v·t₁/2
    t₂ ≤ t < T:   ξ = ξ_f − a₃(T − t)³ − a₄(T − t)⁴   (expanded into c₀…c₄)
    t ≥ T:        ξ = ξ_f

The first quartic ends with ξ̈(t₁) = 0 and ξ̇(t₁) = v, covering v·t₁/2; the last
mirrors it. η must satisfy 0 < η ≤ ½ (η = ½ leaves no linear segment).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class QLQCoefficients:
    """Table 6.1 re-derived: coefficients in powers of t, one row per component."""

    a: Vec
    """(m, 5) a₀…a₄ of the first quartic."""
    b: Vec
    """(m, 2) b₀, b₁ of the linear segment."""
    c: Vec
    """(m, 5) c₀…c₄ of the last quartic."""


@dataclass(frozen=True, eq=False)
class QuarticLinearQuartic:
    """A quartic–linear–quartic move from ``start`` to ``end`` over ``duration_s``."""

    start: Vec
    """(m,) ξ_d,0."""
    end: Vec
    """(m,) ξ_d,f."""
    eta: float
    """η: fraction of T spent in each quartic blend (0 < η ≤ ½)."""
    duration_s: float
    """T (s): the move ends at T and holds ξ_f afterwards."""
    t0_s: float = 0.0
    """Start time of the move (s); ξ = ξ_0 before it."""

    def __post_init__(self) -> None:
        start = np.atleast_1d(np.asarray(self.start, dtype=float)).copy()
        end = np.atleast_1d(np.asarray(self.end, dtype=float)).copy()
        if start.shape != end.shape or start.ndim != 1:
            raise ValueError(f"start and end must be vectors of one length, got {start.shape} "
                             f"and {end.shape}")
        if not 0.0 < self.eta <= 0.5:
            raise ValueError(f"eta = {self.eta}: must satisfy 0 < eta <= 0.5")
        if not self.duration_s > 0:
            raise ValueError(f"duration_s = {self.duration_s}: must be > 0")
        start.setflags(write=False)
        end.setflags(write=False)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)

    @property
    def cruise_speed(self) -> Vec:
        """(m,) v = Δ/((1 − η)T), the speed of the linear segment."""
        return (self.end - self.start) / ((1.0 - self.eta) * self.duration_s)

    def _quartic(self) -> tuple[Vec, Vec]:
        t1 = self.eta * self.duration_s
        a4 = -self.cruise_speed / (2.0 * t1**3)
        return -2.0 * a4 * t1, a4

    def coefficients(self) -> QLQCoefficients:
        """The coefficients of Eq 6.2 in powers of (t − t0)."""
        t_end = self.duration_s
        t1 = self.eta * t_end
        a3, a4 = self._quartic()
        v = self.cruise_speed
        zero = np.zeros_like(v)
        a = np.stack([self.start, zero, zero, a3, a4], axis=1)
        b = np.stack([self.start - v * t1 / 2.0, v], axis=1)
        # ξ_f − a₃(T − t)³ − a₄(T − t)⁴ expanded in powers of t
        c0 = self.end - a3 * t_end**3 - a4 * t_end**4
        c1 = 3 * a3 * t_end**2 + 4 * a4 * t_end**3
        c2 = -3 * a3 * t_end - 6 * a4 * t_end**2
        c3 = a3 + 4 * a4 * t_end
        c4 = -a4
        c = np.stack([c0, c1, c2, c3, c4], axis=1)
        return QLQCoefficients(a=a, b=b, c=c)

    def evaluate(self, t: Vec) -> tuple[Vec, Vec, Vec]:
        """Position, velocity, acceleration ``(N, m)`` each at times ``t`` (N,) s."""
        t = np.atleast_1d(np.asarray(t, dtype=float)) - self.t0_s
        t_end = self.duration_s
        t1 = self.eta * t_end
        t2 = t_end - t1
        a3, a4 = self._quartic()
        v = self.cruise_speed
        tt = t[:, None]
        s = np.clip(tt, 0.0, None)
        u = np.clip(t_end - tt, 0.0, None)  # time to go, for the mirrored last quartic
        first = (self.start + a3 * s**3 + a4 * s**4, 3 * a3 * s**2 + 4 * a4 * s**3,
                 6 * a3 * s + 12 * a4 * s**2)
        shape = (t.shape[0], v.shape[0])
        middle = (self.start + v * (tt - t1 / 2.0), np.broadcast_to(v, shape), np.zeros(shape))
        last = (self.end - a3 * u**3 - a4 * u**4, 3 * a3 * u**2 + 4 * a4 * u**3,
                -(6 * a3 * u + 12 * a4 * u**2))
        seg1 = tt < t1
        seg3 = tt >= t2
        out = []
        for k in range(3):
            value = np.where(seg1, first[k], np.where(seg3, last[k], middle[k]))
            if k == 0:
                value = np.where(tt < 0.0, self.start, np.where(tt >= t_end, self.end, value))
            else:
                value = np.where((tt < 0.0) | (tt >= t_end), 0.0, value)
            out.append(np.ascontiguousarray(value, dtype=float))
        return out[0], out[1], out[2]
