"""The n-rotor allocation bases E (seed Eq 3.31 for n = 6, Eq 4.13–4.15 for any n).

The rows of E are the rotor-speed patterns (in squared-speed space, rad²/s²)
that produce decoupled forward, lateral, throttle, roll, pitch and yaw effort
``u′`` through ``ω∘ω = Eᵀ·u′`` (Eq 3.3). They are derived from the physics of
the S1 fully-actuated solution (α_i = s_α·(−1)^(i+1)·π/2, β_i = β,
q_i = (−1)^(i+1)·q1) rather than copied from Eq 4.15, whose printed labels
swap x/y and roll/pitch (SPEC-NOTES, erratum 4). With γ_i = (1 − 2i)·π/n the
rows are proportional to

- forward  ∝ (−1)^i·sin γ_i
- lateral  ∝ −(−1)^i·cos γ_i
- throttle ∝ 1
- roll     ∝ sin γ_i
- pitch    ∝ −cos γ_i
- yaw      ∝ (−1)^(i+1)

each normalised to unit norm. For even n ≥ 6 the rows are orthonormal; for
n = 4 forward ∥ pitch and lateral ∥ roll (a quadrotor is never fully actuated).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from studio.arrays import readonly
from studio.geometry import alternating, azimuths_rad

Mat = NDArray[np.float64]

BASIS_ROWS: tuple[str, ...] = ("forward", "lateral", "throttle", "roll", "pitch", "yaw")
"""Row names of E, in order (they act on effort u′_1..u′_6)."""


def nrotor_rows_unnormalised(n: int) -> Mat:
    """(6, n) the physically derived rows before normalisation (see module docstring)."""
    if not isinstance(n, int | np.integer) or n < 4 or n % 2:
        raise ValueError(f"rotor count n = {n!r}: must be an even integer >= 4")
    gamma = azimuths_rad(int(n))
    alt = alternating(int(n)).astype(float)  # (−1)^(i+1)
    rows = np.stack([
        -alt * np.sin(gamma),   # (−1)^i·sin γ_i
        alt * np.cos(gamma),    # −(−1)^i·cos γ_i
        np.ones(n),
        np.sin(gamma),
        -np.cos(gamma),
        alt,
    ])
    return rows


@lru_cache(maxsize=16)
def nrotor_basis(n: int) -> Mat:
    """(6, n) read-only basis E of an n-rotor (rows :data:`BASIS_ROWS`, each of unit norm).

    Equal to :func:`hexrotor_E` at n = 6. Rows are orthonormal for even n ≥ 6.
    """
    rows = nrotor_rows_unnormalised(n)
    # Round-off at exact zeros (e.g. cos(−π/2)) would leave ~1e-17 entries; clean them.
    rows[np.abs(rows) < 1e-14] = 0.0
    return readonly(rows / np.linalg.norm(rows, axis=1, keepdims=True))


def row_norms(n: int) -> Mat:
    """(6,) norms of the unnormalised rows: √(n/2) for forward, lateral, roll, pitch; √n
    for throttle and yaw (√3 and √6 at n = 6, the factors of Eq 3.30)."""
    return readonly(np.linalg.norm(nrotor_rows_unnormalised(n), axis=1))


def is_orthonormal(n: int, *, tol: float = 1e-12) -> bool:
    """True when the rows of :func:`nrotor_basis` (n) are orthonormal (E·Eᵀ = I₆)."""
    e = nrotor_basis(n)
    return bool(np.max(np.abs(e @ e.T - np.eye(6))) <= tol)


@lru_cache(maxsize=1)
def hexrotor_E() -> Mat:
    """(6, 6) read-only E of the hexrotor, typed literally from SPEC-NOTES (Eq 3.31 corrected)."""
    r3, r6 = np.sqrt(3.0), np.sqrt(6.0)
    e = np.array([
        [0.5, -1.0, 0.5, 0.5, -1.0, 0.5],
        [0.5, 0.0, -0.5, 0.5, 0.0, -0.5],
        [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        [-0.5, -1.0, -0.5, 0.5, 1.0, 0.5],
        [-0.5, 0.0, 0.5, 0.5, 0.0, -0.5],
        [1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
    ])
    scale = np.array([1 / r3, 1.0, 1 / r6, 1 / r3, 1.0, 1 / r6])
    return readonly(e * scale[:, None])
