"""The design: one immutable object, the single source of truth of the studio.

Everything else (geometry, allocation, metrics, polytopes, simulations, exports)
is a pure function of a :class:`Design`. Edits build a new design with
:func:`dataclasses.replace` and pass it through :func:`validate`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from studio.design.control import ControlGains
from studio.design.fields import DesignError, Problem, check_section, spec_field
from studio.design.manipulator import Manipulator

ORIENTATION_CLASSES: tuple[str, ...] = ("J", "K1", "K2", "Q1", "Q2", "Q3", "Q4", "S1", "S2")
"""Rotor-frame classes of the seed's Table 2.1."""

SCHEMA_VERSION = 1
"""Version of the design-file schema written by this studio."""


def _pos(v: float) -> bool:
    return v > 0


@dataclass(frozen=True)
class Airframe:
    """Rotor layout: count, orientation class, tilt and spin pattern, spans."""

    rotor_count: int = spec_field(kind="int", allowed="an even integer from 4 to 12",
                                  check=lambda n: 4 <= n <= 12 and n % 2 == 0)
    """Number of rotors n (even, 4–12); rotor i sits at γ_i = (1−2i)π/n."""
    orientation_class: str = spec_field(
        kind="str", allowed="one of " + ", ".join(ORIENTATION_CLASSES),
        check=lambda s: s in ORIENTATION_CLASSES)
    """Rotor-frame class of Table 2.1 (S1 is the seed's)."""
    tilt_deg: float = spec_field(kind="float", allowed="a number of degrees with 0 <= β < 90",
                                 check=lambda b: 0.0 <= b < 90.0)
    """Design tilt β (deg), the same for every rotor in the fully-actuated solution."""
    alpha_sign: int = spec_field(kind="sign", allowed="+1 or -1")
    """s_α: α_i = s_α·(−1)^(i+1)·90° in the fully-actuated solution."""
    spin_q1: int = spec_field(kind="sign", allowed="+1 (rotor 1 CW) or -1 (rotor 1 CCW)")
    """Spin of rotor 1: q = −1 is CCW seen from above; q_i = (−1)^(i+1)·q1."""
    cross_span_m: float = spec_field(kind="float", allowed="a length in metres > 0", check=_pos)
    """Cross-span L (m), rotor-to-opposite-rotor distance; the design's L_i."""
    comparator_span_m: float = spec_field(kind="float", allowed="a length in metres > 0",
                                          check=_pos)
    """Span L_j (m) of the parallel airframe the efficiencies compare against."""
    alpha_deg: tuple[float, ...] | None = spec_field(
        None, kind="floats", allowed="a list of rotor_count angles in degrees", optional=True)
    """Per-rotor α_i (deg) overriding the fully-actuated solution (classes other than S1)."""
    beta_deg: tuple[float, ...] | None = spec_field(
        None, kind="floats", allowed="a list of rotor_count angles in degrees", optional=True)
    """Per-rotor β_i (deg) overriding the tilt (classes other than S1)."""
    spin: tuple[int, ...] | None = spec_field(
        None, kind="signs", allowed="a list of rotor_count values, each +1 (CW) or -1 (CCW)",
        optional=True)
    """Per-rotor spin q_i overriding the alternating pattern (classes other than S1)."""


@dataclass(frozen=True)
class Rotor:
    """Propeller/motor model shared by all rotors (seed Eq 2.1, Eq 6.1)."""

    thrust_coeff: float = spec_field(kind="float", allowed="b in N·s²/rad², > 0", check=_pos)
    """b: thrust = b·ω² (N·s²/rad²)."""
    drag_coeff: float = spec_field(kind="float", allowed="d in N·m·s²/rad², > 0", check=_pos)
    """d: drag torque = d·ω² (N·m·s²/rad²)."""
    max_speed_rad_s: float = spec_field(kind="float", allowed="ω_max in rad/s, > 0", check=_pos)
    """Saturation ω_max (rad/s); speeds are limited to 0 ≤ ω ≤ ω_max."""
    time_constant_s: float = spec_field(kind="float", allowed="a time in seconds > 0", check=_pos)
    """First-order motor lag τ (s)."""
    inertia_kg_m2: float = spec_field(kind="float", allowed="J_r in kg·m², > 0", check=_pos)
    """Rotor + propeller inertia J_r about its axis (kg·m²), for the gyroscopic torque."""


def _spd(m: tuple[tuple[float, ...], ...]) -> bool:
    a = np.asarray(m, dtype=float)
    if not np.allclose(a, a.T, rtol=1e-9, atol=1e-12):
        return False
    return bool(np.all(np.linalg.eigvalsh(a) > 0))


@dataclass(frozen=True)
class Body:
    """Rigid-body properties of the airframe without the arm."""

    mass_kg: float = spec_field(kind="float", allowed="a mass in kg > 0", check=_pos)
    """m* (kg)."""
    inertia_kg_m2: tuple[tuple[float, ...], ...] = spec_field(
        kind="matrix3", allowed="a 3×3 symmetric positive-definite matrix in kg·m²", check=_spd)
    """J* (3, 3) about the body origin, FLU (kg·m²)."""
    cog_offset_m: tuple[float, ...] = spec_field(
        (0.0, 0.0, 0.0), kind="floats", length=3, allowed="a list of 3 lengths in metres")
    """P_C (3,) centre of gravity relative to the body origin, FLU (m)."""


@dataclass(frozen=True)
class Design:
    """A complete multirotor design (schema version 1)."""

    name: str
    """Human name; also used in export folder names."""
    airframe: Airframe
    """Rotor layout."""
    rotor: Rotor
    """Rotor model."""
    body: Body
    """Rigid body."""
    description: str = ""
    """One-line description (shown by ``studio presets``)."""
    schema_version: int = SCHEMA_VERSION
    """Design-file schema version."""
    manipulator: Manipulator | None = None
    """Arm under the body (``[manipulator]``; an empty table is the seed's arm), or none."""
    control: ControlGains = dataclasses.field(default_factory=ControlGains)
    """Flight-controller gains (``[control]``; defaults in assets/ASSUMPTIONS-control.md)."""

    @property
    def drag_to_thrust_m(self) -> float:
        """d/b (m)."""
        return self.rotor.drag_coeff / self.rotor.thrust_coeff


def _name_ok(name: object) -> bool:
    return isinstance(name, str) and bool(name.strip()) and len(name) <= 80


def cross_check(design: Design) -> list[Problem]:
    """Checks that involve more than one field."""
    problems: list[Problem] = []
    a = design.airframe
    n = a.rotor_count
    for key in ("alpha_deg", "beta_deg", "spin"):
        value = getattr(a, key)
        if value is None:
            continue
        if a.orientation_class == "S1":
            problems.append(Problem(
                f"airframe.{key}", list(value),
                "per-rotor overrides apply to classes other than S1; S1 uses the fully-actuated "
                "solution set by tilt_deg, alpha_sign and spin_q1"))
        elif isinstance(n, int) and len(value) != n:
            problems.append(Problem(f"airframe.{key}", list(value),
                                    f"must list exactly rotor_count = {n} values"))
    if a.beta_deg is not None and not all(0.0 <= b < 180.0 for b in a.beta_deg):
        problems.append(Problem("airframe.beta_deg", list(a.beta_deg),
                                "each angle must satisfy 0 <= β_i < 180"))
    return problems


def validate(design: Design) -> Design:
    """Return ``design`` if valid, else raise :class:`DesignError` listing every problem."""
    problems: list[Problem] = []
    if not _name_ok(design.name):
        problems.append(Problem("name", design.name, "a non-empty text of at most 80 characters"))
    if design.schema_version != SCHEMA_VERSION:
        problems.append(Problem("schema_version", design.schema_version,
                                f"this studio reads schema_version = {SCHEMA_VERSION}"))
    for f in dataclasses.fields(design):
        section = getattr(design, f.name)
        if dataclasses.is_dataclass(section):
            problems += check_section(section, f.name)
    if not problems:
        problems += cross_check(design)
    if problems:
        raise DesignError(problems)
    return design


def with_changes(design: Design, section: str | None = None, **changes: object) -> Design:
    """A validated copy of ``design`` with ``changes`` applied to ``section`` (or the top level).

    Raises :class:`DesignError` (the original design is untouched).
    """
    changes = {k: _freeze(v) for k, v in changes.items()}
    if section is None:
        return validate(dataclasses.replace(design, **changes))
    current = getattr(design, section)
    updated = dataclasses.replace(current, **changes)
    return validate(dataclasses.replace(design, **{section: updated}))


def _freeze(value: object) -> object:
    """Lists (from a UI or JSON) become tuples so designs stay hashable."""
    if isinstance(value, list | tuple):
        return tuple(_freeze(v) for v in value)
    return value
