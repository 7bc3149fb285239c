"""Recovering a studio design from what a firmware file says about its rotors.

The studio places rotor i at ``γ_i = (1 − 2i)·π/n`` on one circle (rotor 1 front-right,
clockwise seen from above). A file's motors are matched to those slots
(:func:`assign_slots`, :func:`order_from_roll_pitch`); their thrust axes and spins become
an :class:`~studio.design.Airframe` (:func:`airframe_from_axes`): class S1 with
``tilt_deg``/``alpha_sign``/``spin_q1`` when they follow the fully-actuated pattern
(Eq 3.21, 3.25, 3.27), J for level rotors with another spin pattern, otherwise S2 with
per-rotor α_i, β_i and spins (S2's axis is tilted by β_i toward azimuth γ_i + α_i − 90°,
so every direction is representable). Whether a candidate design *is* what the file
says is decided by the studio's own exporter: :func:`factor_deviation` rebuilds the
candidate's firmware factors with :func:`studio.exports.factors.mixer_factors` and
compares them with the file's.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from studio.design import Airframe, Design, DesignError, validate
from studio.exports.factors import COMMANDS, mixer_factors
from studio.geometry import alternating, azimuths_rad

Mat = NDArray[np.float64]

ANGLE_TOL_DEG = 0.01
"""Recovered angles within this of a pattern value are snapped to it (deg)."""

ROUND_DEG = 6
"""Decimals kept of recovered angles (deg)."""

ROUND_M = 5
"""Decimals kept of recovered lengths (m)."""

REPRODUCE_TOL = 2e-4
"""A candidate reproduces a file when its normalised factors differ by at most this
(files print six decimals; factors are at most 1)."""


def wrap_deg(a: Mat | float) -> Mat:
    """Angles wrapped to (−180, 180] (deg)."""
    w = np.mod(np.asarray(a, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


def assign_slots(angles_rad: Mat) -> tuple[tuple[int, ...], float]:
    """Match motors at azimuths ``angles_rad`` (FLU, counter-clockwise from forward) to the
    studio's slots γ_i: (0-based rotor index of each motor, largest mismatch in rad)."""
    n = len(angles_rad)
    gamma = azimuths_rad(n)
    diff = np.angle(np.exp(1j * (np.asarray(angles_rad)[:, None] - gamma[None, :])))
    rows, cols = linear_sum_assignment(diff ** 2)
    order = [0] * n
    for r, c in zip(rows, cols, strict=True):
        order[int(r)] = int(c)
    return tuple(order), float(np.max(np.abs(diff[rows, cols]))) if n else 0.0


def order_from_roll_pitch(roll: Mat, pitch: Mat) -> tuple[tuple[int, ...], float]:
    """Match motors to slots by their roll/pitch factors (FRD): a rotor at azimuth γ has
    roll ∝ sin γ and pitch ∝ cos γ (each column normalised to its largest |value|), exactly
    for level and S1 designs. Returns (0-based rotor of each motor, largest mismatch)."""
    n = len(roll)
    gamma = azimuths_rad(n)
    want = np.stack([_unit_max(np.sin(gamma)), _unit_max(np.cos(gamma))], axis=1)
    have = np.stack([_unit_max(np.asarray(roll)), _unit_max(np.asarray(pitch))], axis=1)
    cost = np.sum((have[:, None, :] - want[None, :, :]) ** 2, axis=2)
    rows, cols = linear_sum_assignment(cost)
    order = [0] * n
    for r, c in zip(rows, cols, strict=True):
        order[int(r)] = int(c)
    return tuple(order), float(np.sqrt(np.max(cost[rows, cols])))


def _unit_max(v: Mat) -> Mat:
    peak = float(np.max(np.abs(v))) if v.size else 0.0
    return v / peak if peak > 0 else np.zeros_like(v, dtype=float)


def reorder(values: Mat, order: tuple[int, ...]) -> Mat:
    """Rows of per-motor ``values`` rearranged into studio rotor order."""
    out = np.empty_like(np.asarray(values))
    for motor, rotor in enumerate(order):
        out[rotor] = values[motor]
    return out


def airframe_from_axes(axes_flu: Mat, spins: Mat, *, span_m: float,
                       base: Airframe) -> tuple[Airframe, str]:
    """The airframe whose rotors (studio order) have these unit thrust axes (FLU) and spins;
    also a short description of the representation chosen."""
    axes = np.asarray(axes_flu, dtype=float)
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    q = np.asarray(spins, dtype=int)
    n = len(q)
    gamma_deg = np.degrees(azimuths_rad(n))
    beta = np.degrees(np.arccos(np.clip(axes[:, 2], -1.0, 1.0)))
    azimuth = np.degrees(np.arctan2(axes[:, 1], axes[:, 0]))
    alt = alternating(n)
    span = round(float(span_m), ROUND_M)
    common = {"rotor_count": n, "cross_span_m": span,
              "comparator_span_m": base.comparator_span_m,
              "alpha_deg": None, "beta_deg": None, "spin": None}
    alternates = bool(np.all(q == alt * q[0]))
    if np.all(beta < ANGLE_TOL_DEG):
        if alternates:
            return Airframe(orientation_class="S1", tilt_deg=0.0, alpha_sign=base.alpha_sign,
                            spin_q1=int(q[0]), **common), "S1, level (β = 0)"
        return dataclasses.replace(
            Airframe(orientation_class="J", tilt_deg=0.0, alpha_sign=base.alpha_sign,
                     spin_q1=int(q[0]), **common), spin=tuple(int(v) for v in q)), \
            "J (level rotors, per-rotor spins)"
    tilt = float(np.mean(beta))
    alpha = wrap_deg(azimuth - gamma_deg)
    if np.ptp(beta) < ANGLE_TOL_DEG and tilt < 90.0 and alternates:
        for s in (1, -1):
            if np.all(np.abs(wrap_deg(alpha - s * alt * 90.0)) < ANGLE_TOL_DEG):
                return Airframe(orientation_class="S1", tilt_deg=round(tilt, ROUND_DEG),
                                alpha_sign=s, spin_q1=int(q[0]), **common), \
                    "S1, fully-actuated pattern"
    alpha_s2 = np.where(beta < ANGLE_TOL_DEG, 0.0, wrap_deg(azimuth - gamma_deg + 90.0))
    beta_s2 = np.minimum(np.round(beta, ROUND_DEG), 179.9999)
    af = Airframe(orientation_class="S2", tilt_deg=min(round(tilt, ROUND_DEG), 89.9999),
                  alpha_sign=base.alpha_sign, spin_q1=int(q[0]), **common)
    return dataclasses.replace(
        af, alpha_deg=tuple(float(round(v, ROUND_DEG)) for v in alpha_s2),
        beta_deg=tuple(float(v) for v in beta_s2), spin=tuple(int(v) for v in q)), \
        "S2 with per-rotor α_i, β_i and spins"


_NAME_CHARS = re.compile(r"[^A-Za-z0-9._ -]+")


def design_name(stem: str) -> str:
    """A valid design name from a file stem (letters, digits, '.', '_', '-', space)."""
    name = _NAME_CHARS.sub("-", stem).strip(" -._")[:60].rstrip(" ")
    return name or "imported"


def build_design(base: Design, airframe: Airframe, *, name: str, description: str,
                 cog_offset_m: tuple[float, float, float] | None = None) -> Design:
    """``base`` with the recovered airframe (and CoG), validated (raises DesignError)."""
    body = base.body
    if cog_offset_m is not None:
        body = dataclasses.replace(body, cog_offset_m=tuple(float(v) for v in cog_offset_m))
    return validate(dataclasses.replace(base, name=name, description=description,
                                        airframe=airframe, body=body))


def normalised_columns(factors: Mat, columns: tuple[str, ...], *,
                       planar_per_throttle: float = 1.0) -> Mat:
    """(n, k) factor columns scaled the way a file can be compared: throttle by its largest
    value, forward/right by the same number times ``planar_per_throttle`` (their unit's size
    over the throttle unit's), roll/pitch/yaw each by its own largest |value|."""
    f = np.asarray(factors, dtype=float)
    out = np.zeros_like(f)
    thr_peak = float(np.max(f[:, columns.index("throttle")])) if "throttle" in columns else 1.0
    thr_peak = thr_peak if thr_peak > 0 else 1.0
    for k, name in enumerate(columns):
        col = f[:, k]
        if name == "throttle":
            out[:, k] = col / thr_peak
        elif name in ("forward", "right"):
            out[:, k] = col / (thr_peak * planar_per_throttle)
        else:
            out[:, k] = _unit_max(col)
    return out


def design_columns(design: Design, columns: tuple[str, ...]) -> tuple[Mat, float]:
    """(n, k) the studio's own firmware factors of ``design`` for ``columns`` and the size of
    its forward/right unit over its throttle unit."""
    f = mixer_factors(design)
    idx = [COMMANDS.index(c) for c in columns]
    ratio = f.scales["forward_N"] / f.scales["throttle_N"] if f.scales["throttle_N"] else 0.0
    return np.asarray(f.factors)[:, idx], float(ratio)


def factor_deviation(design: Design, file_columns: Mat, columns: tuple[str, ...], *,
                     file_planar_per_throttle: float = 1.0) -> float:
    """Largest difference between the file's normalised factors (studio rotor order) and
    those the studio exports for ``design`` (∞ when it has none); relative to the column's
    largest value where that exceeds 1 (forward/right of a slightly tilted frame)."""
    try:
        mine, ratio = design_columns(design, columns)
    except (ValueError, DesignError, np.linalg.LinAlgError):
        return float("inf")
    if any(c in columns for c in ("forward", "right")) and ratio <= 0:
        return float("inf")
    a = normalised_columns(mine, columns, planar_per_throttle=ratio or 1.0)
    b = normalised_columns(file_columns, columns, planar_per_throttle=file_planar_per_throttle)
    if not a.size:
        return 0.0
    scale = np.maximum(1.0, np.max(np.abs(b), axis=0))
    return float(np.max(np.abs(a - b) / scale))
