"""Recovering a design from an ArduPilot 6DoF scripting frame (``Motors_6DoF:add_motor``).

The file holds, per motor, the factors F (n × 6: roll, pitch, yaw, throttle, forward,
right; FRD) that :mod:`studio.exports.factors` writes: ``F = A⁺·Cᵀ·P`` with A the
allocation matrix, C the signed permutation from FLU wrench axes to the command axes and
P a positive diagonal of unit sizes. Because A⁺ has rank 6, ``pinv(F) = P⁻¹·C·A`` exactly:
every row of A comes back up to a positive factor. So

* the force rows give each rotor's thrust axis once the forward/right unit is known
  relative to the throttle unit (ArduPilot's lean-angle assumption: equal; the studio's
  older exports say their ρ in the header, which is used when present);
* the torque rows obey, per rotor i at the studio slot u_i, ``(ρ_r·g_roll, −ρ_p·g_pitch,
  −ρ_y·g_yaw) = ℓ·(u_i × f_i) + w_i·f_i`` with w_i = q_i·d/b and ℓ = L/2 — a homogeneous
  linear system whose null vector gives the spins (signs of w_i) and d/b : L/2, hence the
  span with the base rotor's d/b — *when the null space is one-dimensional*.

For the fully-actuated S1 family it is two-dimensional: A = diag(b)·E with the same E
for all four solutions (seed Eq 3.30–3.31), so after per-axis normalisation the factors
do not depend on the span and, for β above about 2.5°, not on the spin q1. Every
candidate (spins from the null vector, the base, both alternating patterns, the yaw
signs; span from the null vector or the base) is therefore checked by exporting it with
the studio's own exporter; the report says which quantities the file fixed and which
it could not tell apart.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from studio.design import Design, DesignError
from studio.geometry import alternating, azimuths_rad, rotor_geometry
from studio.imports.free_import import SIX_COLUMNS as COLUMNS
from studio.imports.free_import import free_6dof_result
from studio.imports.lua import Script
from studio.imports.lua_calls import (
    SIX_DOF_ARGS,
    check_motors,
    frame_string,
    planar_unit,
    rest_from_base,
    script_notes,
)
from studio.imports.recover import (
    REPRODUCE_TOL,
    airframe_from_axes,
    build_design,
    factor_deviation,
    reorder,
)
from studio.imports.result import ImportResult
from studio.imports.source import refuse

Mat = NDArray[np.float64]

SPAN_SEARCH_M = (0.05, 10.0)
"""Spans tried from the drag-torque solution (m); the design's own validation decides."""

def _torque_system(g: Mat, f: Mat, order: tuple[int, ...]) -> Mat:
    """(3n, 4 + n) M with M·[ρ_r, ρ_p, ρ_y, ℓ, w_1..w_n] = 0 (module docstring); motor i
    sits at studio slot ``order[i]``."""
    n = f.shape[0]
    gamma = azimuths_rad(n)
    m = np.zeros((3 * n, 4 + n))
    for i in range(n):
        u = np.array([np.cos(gamma[order[i]]), np.sin(gamma[order[i]]), 0.0])
        m[3 * i, 0] = g[0, i]
        m[3 * i + 1, 1] = -g[1, i]
        m[3 * i + 2, 2] = -g[2, i]
        m[3 * i:3 * i + 3, 3] = -np.cross(u, f[i])
        m[3 * i:3 * i + 3, 4 + i] = -f[i]
    return m


def _null_solution(g: Mat, f: Mat, order: tuple[int, ...]) -> tuple[Mat, float, float]:
    """(spin sign per motor, relative spread of |w_i|/ℓ, median |w_i|/ℓ) of the smallest
    singular vector of :func:`_torque_system` (columns equilibrated first)."""
    n = f.shape[0]
    m = _torque_system(g, f, order)
    scale = np.maximum(np.linalg.norm(m, axis=0), 1e-300)
    _, _, vt = np.linalg.svd(m / scale)
    x = vt[-1] / scale
    if x[3] < 0:
        x = -x
    ell, w = x[3], x[4:]
    if ell <= 0:
        return np.zeros(n), float("inf"), 0.0
    ratio = np.abs(w) / ell
    med = float(np.median(ratio))
    spread = float(np.ptp(ratio) / med) if med > 0 else float("inf")
    return np.sign(w), spread, med


@dataclass(frozen=True)
class _Trial:
    """One candidate design checked against the file."""

    order: tuple[int, ...]
    """Studio rotor (0-based) of each motor."""
    spins: tuple[int, ...]
    """Spins in studio rotor order."""
    spin_from: str
    """``null``, ``base``, ``alternating`` or ``yaw``."""
    span: float
    """Cross-span (m)."""
    span_from: str
    """``null`` or ``base``."""
    deviation: float
    """Largest normalised factor difference from the file."""
    design: Design
    """The candidate."""
    kind: str
    """How its airframe represents the axes."""
    file_factors: Mat
    """(n, 6) the file's factors in studio rotor order."""


_SPIN_SOURCE = {"null": "the drag-torque solution's", "base": "the base design's",
                "alternating": "the alternating pattern", "yaw": "the yaw factors' signs"}


def _span_free(trial: _Trial, base: Design, name: str, desc: str, r: float) -> bool:
    """True when another span gives the same factors (the file cannot say the span)."""
    span = trial.design.airframe.cross_span_m
    other = span * 1.25 if span * 1.25 <= SPAN_SEARCH_M[1] else span / 1.25
    af = dataclasses.replace(trial.design.airframe, cross_span_m=round(other, 5))
    try:
        design = build_design(base, af, name=name, description=desc)
    except DesignError:
        return False
    return factor_deviation(design, trial.file_factors, COLUMNS,
                            file_planar_per_throttle=r) <= REPRODUCE_TOL


def import_6dof(script: Script, *, base: Design, name: str, source: str) -> ImportResult:
    """Recover the design of a 6DoF scripting frame."""
    motors = check_motors(script, "Motors_6DoF", "add_motor", SIX_DOF_ARGS, slice(1, 7))
    factors = motors.values
    n = factors.shape[0]
    sv = np.linalg.svd(factors, compute_uv=False)
    if sv[-1] <= 1e-9 * sv[0]:
        raise refuse("Motors_6DoF:add_motor factors", f"rank {int(np.sum(sv > 1e-9 * sv[0]))}",
                     "six independent columns (roll, pitch, yaw, throttle, forward, right): "
                     "a 6DoF frame must command all six axes; import a 4-DOF frame as a "
                     "scripting matrix (MotorsMatrix) instead")
    r, r_note = planar_unit(script)
    g = np.linalg.pinv(factors)  # (6, n): rows ∝ the command rows of A
    f = np.stack([r * g[4], -r * g[5], g[3]], axis=1)  # (n, 3) ∝ b·thrust axis (FLU)
    norms = np.linalg.norm(f, axis=1)
    if np.any(norms <= 1e-9 * np.max(norms)):
        raise refuse("Motors_6DoF:add_motor factors", "a motor without thrust",
                     "every motor must produce force (its throttle/forward/right rows)")
    axes = f / norms[:, None]
    thrust_spread = float(np.ptp(norms) / np.mean(norms))
    identity = tuple(range(n))
    reversible = [k for k, fl in enumerate(motors.flags) if fl and fl[0] is True]
    # a layout of the seed's classes only when it keeps the file's numbering and one-way rotors
    orders = [identity] if (n % 2 == 0 and 4 <= n <= 12 and not reversible
                            and not base.free) else []
    kappa = base.drag_to_thrust_m
    base_span = base.airframe.cross_span_m
    base_spins = (tuple(int(v) for v in rotor_geometry(base).spin)
                  if base.airframe.rotor_count == n else None)
    desc = f"Imported from {source} (ArduPilot 6DoF scripting frame) by studio import"
    trials: list[_Trial] = []
    for order in orders:
        null_spin, spread, ratio = _null_solution(g, f, order)
        spins_null = tuple(int(v) for v in reorder(null_spin, order))
        span_null = 2 * kappa / ratio if ratio > 0 else float("inf")
        spin_options: list[tuple[tuple[int, ...], str]] = []
        if 0 not in spins_null:
            spin_options.append((spins_null, "null"))
        if base_spins is not None:
            spin_options.append((base_spins, "base"))
        for q1 in (-1, 1):
            spin_options.append((tuple(int(v) for v in alternating(n) * q1), "alternating"))
        yaw = reorder(np.where(factors[:, 2] > 0, -1, 1), order)
        spin_options.append((tuple(int(v) for v in yaw), "yaw"))
        spans = [(base_span, "base")]
        if SPAN_SEARCH_M[0] <= span_null <= SPAN_SEARCH_M[1] and spread < 0.05:
            spans.insert(0, (span_null, "null"))
        ordered_f = reorder(factors, order)
        ordered_axes = reorder(axes, order)
        seen: set[tuple[tuple[int, ...], float]] = set()
        for spins, spin_from in spin_options:
            for span, span_from in spans:
                key = (spins, round(span, 5))
                if key in seen:
                    continue
                seen.add(key)
                try:
                    af, kind = airframe_from_axes(ordered_axes, np.array(spins), span_m=span,
                                                  base=base.airframe)
                    design = build_design(base, af, name=name, description=desc)
                except DesignError:
                    continue
                dev = factor_deviation(design, ordered_f, COLUMNS, file_planar_per_throttle=r)
                trials.append(_Trial(order, spins, spin_from, span, span_from, dev, design,
                                     kind, ordered_f))
    good = [t for t in trials if t.deviation <= REPRODUCE_TOL]
    if not good:
        best = min((t.deviation for t in trials), default=float("inf"))
        note = (None if not trials else
                f"no layout of the seed's classes gives these factors back in the file's motor "
                f"numbering (closest: largest difference {best:.2g}); written as a free layout")
        return free_6dof_result(motors, script, base=base, name=name, source=source,
                                planar_per_throttle=r, planar_note=r_note, class_note=note)
    pool = good or [min(trials, key=lambda t: t.deviation)]
    pool = [t for t in pool if t.order == pool[0].order]
    spin_sets = list(dict.fromkeys(t.spins for t in pool))
    preferred = next((t for t in pool if t.spins == base_spins), None) \
        if len(spin_sets) > 1 else None
    chosen = preferred or pool[0]
    span_free = bool(good) and _span_free(chosen, base, name, desc, r)
    if span_free:
        chosen = next((t for t in pool if t.spins == chosen.spins and t.span_from == "base"),
                      chosen)
    spins_chosen = chosen.spins
    design = chosen.design
    dev = chosen.deviation
    order = chosen.order
    a = design.airframe
    recovered = [f"rotor count n = {n}",
                 "motor order: " + ("motor k is studio rotor k+1 (the studio's numbering)"
                                    if order == identity else
                                    "from the roll/pitch factors (where each motor sits)"),
                 f"thrust axis of every rotor: {chosen.kind}"
                 + (f" (β = {a.tilt_deg:g}°, s_α = {a.alpha_sign:+d})"
                    if a.orientation_class == "S1" else "")]
    cannot = [f"the size of the forward/right unit: {r_note}"]
    if len(spin_sets) == 1 and good:
        recovered.append("propeller spins: only one spin pattern gives these factors")
    elif good:
        cannot.append(
            f"the propeller spins: {len(spin_sets)} spin patterns give exactly these factors "
            "(the fully-actuated solutions share one E, and a tilted frame's yaw factors "
            "follow its tilt, not its spin); kept "
            + ("the base design's" if preferred else _SPIN_SOURCE[chosen.spin_from])
            + f" (rotor 1 {'CW' if spins_chosen[0] > 0 else 'CCW'}, q1 = {spins_chosen[0]:+d})")
    if span_free or not good:
        cannot.append(f"the cross-span: the factors do not fix it (a 25 % different span gives "
                      f"the same factors); the base design's L = {a.cross_span_m:g} m was kept")
    else:
        recovered.append(f"cross-span L = {a.cross_span_m:g} m, from the drag-to-lever-arm "
                         f"ratio of the factors with the base rotor's d/b = {kappa:.5g} m")
    cannot.append("rotor positions as such: a 6DoF frame holds factors only; the studio's "
                  "layout (rotor i at γ_i on one circle) is assumed")
    cannot.append(rest_from_base(base))
    notes = script_notes(script, {("Motors_6DoF", "add_motor"), ("Motors_6DoF", "init")})
    if thrust_spread > 1e-3:
        notes.append(f"the rotors' thrust scales recovered from the factors differ by "
                     f"{100 * thrust_spread:.2g} % (the studio's rotors are identical)")
    fs = frame_string(script)
    if fs:
        notes.append(f"frame string: {fs!r}")
    if not good:
        notes.append(f"no studio design gives exactly these factors (largest difference "
                     f"{dev:.2g}); the closest is written — the studio places identical "
                     "one-way rotors evenly on one circle")
    details = {"planar_unit_over_throttle_unit": r, "spin_patterns_consistent": len(spin_sets)
               if good else 0, "span_from_file": bool(good and not span_free),
               "thrust_scale_spread": thrust_spread}
    return ImportResult(design=design, format="apm-6dof", source=source, base_name=base.name,
                        motor_to_rotor=tuple(k + 1 for k in order), recovered=tuple(recovered),
                        cannot_say=tuple(cannot), notes=tuple(notes),
                        reproduced=bool(good), max_deviation=dev if np.isfinite(dev) else 1e9,
                        details=details)
