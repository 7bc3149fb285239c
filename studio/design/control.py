"""The ``[control]`` section: flight-controller gains (seed §5.1, App. C, §6.5.1, §7.2).

The seed never states its gains D11…D22 (SPEC-NOTES erratum 5); the defaults are
assumptions chosen for the default rotor lag τ = 0.04 s and explained in
``assets/ASSUMPTIONS-control.md``. Every gain is a scalar applied to all three axes
(D = d·I).

Backstepping (fully-actuated designs), error x̃ = x_d − x:

- position, Eq 5.7:   a = a_d + (D11 + D12)·ṽ + (1 + D12·D11)·p̃
- with ``position_integral`` (App. C, Eq C.2.10):
  a = a_d + (D11+D12+D13)·ṽ + (2 + D12D11 + D13D11 + D13D12)·p̃ + (D11 + D13 + D13D12D11)·∫p̃
- attitude: the same two laws on the body-frame attitude error e (rotation vector of
  R⁻¹R_d) and rate error ω̃, with D21, D22 (and D23 when ``attitude_integral``).

Cascaded controller (parallel designs, STABILIZE-style): position PID → tilt-limited
thrust vector → attitude P → body-rate PI.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from studio.design.fields import spec_field

BACKSTEPPING_GAIN_RANGE = (0.01, 1000.0)
"""D11…D23 (1/s): 100 s to 1 ms time scales."""
POSITION_INTEGRAL_LIMIT_RANGE_M_S2 = (0.01, 1000.0)
"""Anti-windup clamp of the position integral (m/s²)."""
ATTITUDE_INTEGRAL_LIMIT_RANGE_RAD_S2 = (0.01, 10_000.0)
"""Anti-windup clamp of the attitude integral (rad/s²)."""
CASCADE_GAIN_RANGE = (0.01, 10_000.0)
"""Proportional and derivative gains of the cascaded controller (1/s, 1/s²)."""
CASCADE_INTEGRAL_GAIN_RANGE = (0.0, 10_000.0)
"""Integral gains of the cascaded controller (1/s², 1/s³); 0 disables."""
ADAPTIVE_GAIN_RANGE = (1e-9, 100.0)
"""G of the CoG-offset MRAC law (Eq 7.11)."""


def _tilt(v: float) -> bool:
    return 0 < v < 90


def _gain(default: float, what: str, rng: tuple[float, float]) -> Any:
    """A float gain field (a dataclass field) with its documented range."""
    lo, hi = rng
    return spec_field(default, kind="float", low=lo, high=hi,
                      allowed=f"{what}, from {lo:g} to {hi:g}")


@dataclass(frozen=True)
class ControlGains:
    """Controller gains; all scalars (the same on x, y, z)."""

    position_d1: float = _gain(2.0, "D11 in 1/s", BACKSTEPPING_GAIN_RANGE)
    """D11 (1/s): first backstepping gain of the position loop (Eq 5.7)."""
    position_d2: float = _gain(2.0, "D12 in 1/s", BACKSTEPPING_GAIN_RANGE)
    """D12 (1/s): second backstepping gain of the position loop (Eq 5.7)."""
    position_d3: float = _gain(2.0, "D13 in 1/s", BACKSTEPPING_GAIN_RANGE)
    """D13 (1/s): third gain, used when ``position_integral`` (Eq C.2.10)."""
    position_integral: bool = spec_field(True, kind="bool", allowed="true or false")
    """Integral action on position (App. C) so unknown constant forces leave no offset."""
    attitude_d1: float = _gain(6.0, "D21 in 1/s", BACKSTEPPING_GAIN_RANGE)
    """D21 (1/s): first backstepping gain of the attitude loop (Eq 5.7)."""
    attitude_d2: float = _gain(6.0, "D22 in 1/s", BACKSTEPPING_GAIN_RANGE)
    """D22 (1/s): second backstepping gain of the attitude loop (Eq 5.7)."""
    attitude_d3: float = _gain(6.0, "D23 in 1/s", BACKSTEPPING_GAIN_RANGE)
    """D23 (1/s): third gain, used when ``attitude_integral`` (Eq C.2.10)."""
    attitude_integral: bool = spec_field(True, kind="bool", allowed="true or false")
    """Integral action on attitude (App. C, Eq C.2.10)."""
    position_integral_limit_m_s2: float = _gain(
        4.0, "an acceleration in m/s²", POSITION_INTEGRAL_LIMIT_RANGE_M_S2)
    """Anti-windup: the position integral's share of the commanded acceleration is clamped
    to ±this per axis (m/s²), in both the backstepping and the cascaded controller."""
    attitude_integral_limit_rad_s2: float = _gain(
        30.0, "an angular acceleration in rad/s²", ATTITUDE_INTEGRAL_LIMIT_RANGE_RAD_S2)
    """Anti-windup: the attitude (or body-rate) integral's share of the commanded angular
    acceleration is clamped to ±this per axis (rad/s²)."""
    cascade_position_kp: float = _gain(12.0, "kp in 1/s²", CASCADE_GAIN_RANGE)
    """Cascaded controller: position error → acceleration (1/s²)."""
    cascade_position_kd: float = _gain(6.0, "kd in 1/s", CASCADE_GAIN_RANGE)
    """Cascaded controller: velocity error → acceleration (1/s)."""
    cascade_position_ki: float = _gain(8.0, "ki in 1/s³", CASCADE_INTEGRAL_GAIN_RANGE)
    """Cascaded controller: ∫ position error → acceleration (1/s³); 0 disables."""
    cascade_attitude_kp: float = _gain(6.0, "kp in 1/s", CASCADE_GAIN_RANGE)
    """Cascaded controller: attitude error (rad) → body-rate command (rad/s)."""
    cascade_rate_kp: float = _gain(15.0, "kp in 1/s", CASCADE_GAIN_RANGE)
    """Cascaded controller: rate error (rad/s) → angular acceleration (rad/s²)."""
    cascade_rate_ki: float = _gain(5.0, "ki in 1/s²", CASCADE_INTEGRAL_GAIN_RANGE)
    """Cascaded controller: ∫ rate error → angular acceleration (1/s²); 0 disables."""
    cascade_max_tilt_deg: float = spec_field(
        35.0, kind="float", allowed="an angle in degrees, 0 < tilt < 90", check=_tilt)
    """Cascaded controller: largest tilt the position loop may command (deg)."""
    adaptive_gain: float = _gain(0.005, "G", ADAPTIVE_GAIN_RANGE)
    """G of the CoG-offset MRAC law (Eq 7.11), used when the estimator is enabled.

    The seed's G = 0.1 destabilises the loop with τ = 0.04 s and J = 0.075 kg·m² (its
    effective rate G·(m g)²/J is ~1300 s⁻²); see assets/ASSUMPTIONS-control.md."""
