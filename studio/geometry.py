"""Rotor geometry of a design: positions, rotor frames, thrust axes and spins (seed §2.2).

Rotor i = 1..n sits at ``γ_i = (1 − 2i)·π/n`` on a circle of radius L/2
(Eq 2.4): rotor 1 is front-right, numbering runs clockwise seen from above.
Each class of Table 2.1 defines the rotor frame ``R_i`` from γ_i, α_i, β_i;
the thrust axis is ``R_i·ẑ``.

The fully-actuated solution (Eq 3.21, 3.25, 3.27) fills α, β and q when the
design does not override them: ``β_i = β``, ``α_i = s_α·(−1)^(i+1)·π/2``,
``q_i = (−1)^(i+1)·q1``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.arrays import readonly
from studio.design import Design

Mat = NDArray[np.float64]

def _axis_rotation(axis: int, angle_rad: ArrayLike) -> Mat:
    """(..., 3, 3) rotations about body axis 0 (x), 1 (y) or 2 (z), vectorised over angles."""
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def _rx(a: ArrayLike) -> Mat:
    return _axis_rotation(0, a)


def _ry(a: ArrayLike) -> Mat:
    return _axis_rotation(1, a)


def _rz(a: ArrayLike) -> Mat:
    return _axis_rotation(2, a)


_CLASS_ROTATIONS: dict[str, Callable[[Mat, Mat, Mat], Mat]] = {
    # Table 2.1 (the "respectively" list of §2.2: Q1 ZXY, Q2 ZXZ, Q3 ZYX, Q4 ZYZ).
    "J": lambda g, a, b: _rz(g),
    "K1": lambda g, a, b: _rz(g) @ _rx(a),
    "K2": lambda g, a, b: _rz(g) @ _ry(a),
    "Q1": lambda g, a, b: _rz(g) @ _rx(a) @ _ry(b),
    "Q2": lambda g, a, b: _rz(g) @ _rx(a) @ _rz(b),
    "Q3": lambda g, a, b: _rz(g) @ _ry(a) @ _rx(b),
    "Q4": lambda g, a, b: _rz(g) @ _ry(a) @ _rz(b),
    "S1": lambda g, a, b: _rz(g + a) @ _ry(b),
    "S2": lambda g, a, b: _rz(g + a) @ _rx(b),
}
"""Rotor-frame rotation ``B_R_M(γ_i, α_i, β_i)`` of every class in Table 2.1 (vectorised)."""


def class_rotations(orientation_class: str, gamma_rad: ArrayLike, alpha_rad: ArrayLike,
                    beta_rad: ArrayLike) -> Mat:
    """(..., 3, 3) rotor frames ``B_R_M`` of ``orientation_class`` (Table 2.1) for arrays of
    γ_i, α_i, β_i (rad) broadcast together — one rotor, one design's rotors ``(n,)`` or a
    batch of designs ``(B, n)``. The only definition of the class rotations."""
    g, a, b = np.broadcast_arrays(np.asarray(gamma_rad, dtype=float),
                                  np.asarray(alpha_rad, dtype=float),
                                  np.asarray(beta_rad, dtype=float))
    return _CLASS_ROTATIONS[orientation_class](g, a, b)


def rotor_positions_m(rotor_count: int, cross_span_m: ArrayLike) -> Mat:
    """(..., n, 3) hub positions ``(L/2)·(cos γ_i, sin γ_i, 0)`` for cross-spans L (m) of
    any shape (Eq 2.4)."""
    gamma = azimuths_rad(rotor_count)
    unit = np.stack([np.cos(gamma), np.sin(gamma), np.zeros(rotor_count)], axis=1)
    radius = 0.5 * np.asarray(cross_span_m, dtype=float)
    return radius[..., None, None] * unit


@dataclass(frozen=True, eq=False)
class RotorGeometry:
    """Where each rotor is and where it points (all arrays read-only, FLU body frame)."""

    gamma_rad: Mat
    """(n,) azimuth γ_i of each rotor arm (rad)."""
    alpha_rad: Mat
    """(n,) α_i (rad)."""
    beta_rad: Mat
    """(n,) β_i (rad)."""
    positions_m: Mat
    """(n, 3) rotor hub positions (m)."""
    rotations: Mat
    """(n, 3, 3) rotor frames ``B_R_M`` (columns: rotor x, y, z axes in the body frame)."""
    axes: Mat
    """(n, 3) unit thrust axes ``B_Z_M`` (thrust = b·ω² along it)."""
    spin: NDArray[np.int64]
    """(n,) q_i: −1 CCW seen from above, +1 CW; drag torque q_i·d·ω² along the axis."""

    @property
    def rotor_count(self) -> int:
        """n."""
        return int(self.gamma_rad.shape[0])

    @property
    def z_projection(self) -> Mat:
        """(n,) z_M = |Z_M·Z| (Eq 2.14)."""
        return np.abs(self.axes[:, 2])

    @property
    def planar_projection(self) -> Mat:
        """(n,) n_M = ‖(Z_M·X, Z_M·Y)‖ (Eq 2.15)."""
        return np.hypot(self.axes[:, 0], self.axes[:, 1])


def azimuths_rad(n: int) -> Mat:
    """(n,) γ_i = (1 − 2i)·π/n for i = 1..n."""
    i = np.arange(1, n + 1)
    return (1 - 2 * i) * np.pi / n


def alternating(n: int) -> NDArray[np.int64]:
    """(n,) (−1)^(i+1) for i = 1..n: [1, −1, 1, …]."""
    return np.where(np.arange(1, n + 1) % 2 == 1, 1, -1)


def fully_actuated_pattern(n: int, alpha_sign: ArrayLike, spin_q1: ArrayLike
                           ) -> tuple[Mat, NDArray[np.int64]]:
    """α_i = s_α·(−1)^(i+1)·π/2 (rad) and q_i = (−1)^(i+1)·q1 (Eq 3.21, 3.25, 3.27) for
    s_α, q1 of any shape: ``(..., n)`` arrays."""
    alt = alternating(n)
    s = np.asarray(alpha_sign)[..., None]
    q = np.asarray(spin_q1)[..., None]
    return s * alt * (np.pi / 2), (alt * q).astype(np.int64)


@lru_cache(maxsize=256)
def rotor_geometry(design: Design) -> RotorGeometry:
    """Geometry of every rotor of ``design`` (pure, cached by design)."""
    a = design.airframe
    n = a.rotor_count
    gamma = azimuths_rad(n)
    pattern_alpha, pattern_spin = fully_actuated_pattern(n, a.alpha_sign, a.spin_q1)
    alpha = (
        np.radians(np.asarray(a.alpha_deg, dtype=float))
        if a.alpha_deg is not None
        else pattern_alpha
    )
    beta = (
        np.radians(np.asarray(a.beta_deg, dtype=float))
        if a.beta_deg is not None
        else np.full(n, np.radians(a.tilt_deg))
    )
    spin = np.asarray(a.spin, dtype=np.int64) if a.spin is not None else pattern_spin
    rotations = class_rotations(a.orientation_class, gamma, alpha, beta)
    positions = rotor_positions_m(n, a.cross_span_m)
    return RotorGeometry(
        gamma_rad=readonly(gamma),
        alpha_rad=readonly(np.asarray(alpha, dtype=float)),
        beta_rad=readonly(beta),
        positions_m=readonly(positions),
        rotations=readonly(rotations),
        axes=readonly(np.ascontiguousarray(rotations[:, :, 2])),
        spin=readonly(spin.astype(np.int64)),
    )
