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
from numpy.typing import NDArray

from studio.arrays import readonly
from studio.conventions import rot_x, rot_y, rot_z
from studio.design import Design

Mat = NDArray[np.float64]

_CLASS_ROTATIONS: dict[str, Callable[[float, float, float], Mat]] = {
    # Table 2.1 (the "respectively" list of §2.2: Q1 ZXY, Q2 ZXZ, Q3 ZYX, Q4 ZYZ).
    "J": lambda g, a, b: rot_z(g),
    "K1": lambda g, a, b: rot_z(g) @ rot_x(a),
    "K2": lambda g, a, b: rot_z(g) @ rot_y(a),
    "Q1": lambda g, a, b: rot_z(g) @ rot_x(a) @ rot_y(b),
    "Q2": lambda g, a, b: rot_z(g) @ rot_x(a) @ rot_z(b),
    "Q3": lambda g, a, b: rot_z(g) @ rot_y(a) @ rot_x(b),
    "Q4": lambda g, a, b: rot_z(g) @ rot_y(a) @ rot_z(b),
    "S1": lambda g, a, b: rot_z(g + a) @ rot_y(b),
    "S2": lambda g, a, b: rot_z(g + a) @ rot_x(b),
}
"""Rotor-frame rotation ``B_R_M(γ_i, α_i, β_i)`` of every class in Table 2.1."""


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


@lru_cache(maxsize=256)
def rotor_geometry(design: Design) -> RotorGeometry:
    """Geometry of every rotor of ``design`` (pure, cached by design)."""
    a = design.airframe
    n = a.rotor_count
    gamma = azimuths_rad(n)
    alt = alternating(n)
    alpha = (
        np.radians(np.asarray(a.alpha_deg, dtype=float))
        if a.alpha_deg is not None
        else a.alpha_sign * alt * (np.pi / 2)
    )
    beta = (
        np.radians(np.asarray(a.beta_deg, dtype=float))
        if a.beta_deg is not None
        else np.full(n, np.radians(a.tilt_deg))
    )
    spin = np.asarray(a.spin, dtype=np.int64) if a.spin is not None else (alt * a.spin_q1)
    rot = _CLASS_ROTATIONS[a.orientation_class]
    rotations = np.stack([rot(g, al, be) for g, al, be in zip(gamma, alpha, beta, strict=True)])
    radius = a.cross_span_m / 2
    positions = np.stack([radius * np.cos(gamma), radius * np.sin(gamma), np.zeros(n)], axis=1)
    return RotorGeometry(
        gamma_rad=readonly(gamma),
        alpha_rad=readonly(np.asarray(alpha, dtype=float)),
        beta_rad=readonly(beta),
        positions_m=readonly(positions),
        rotations=readonly(rotations),
        axes=readonly(np.ascontiguousarray(rotations[:, :, 2])),
        spin=readonly(spin.astype(np.int64)),
    )
