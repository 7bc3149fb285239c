"""The ``manipulator`` block of ``studio report --json``.

:func:`manipulator_report` is a pure, cached function of the design returning
plain JSON types. Keys (contract of issue 6): ``base_wrench`` — the static,
gravity-only wrench the posed arm (with its payload) puts on the body at the body
origin, FLU, ``[Fx, Fy, Fz, Mx, My, Mz]`` in N and N·m — and ``hover_feasible``
with ``hover_margin`` (see :mod:`studio.manipulator.hover`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from studio.arrays import readonly
from studio.design import Design
from studio.design.manipulator import Manipulator
from studio.manipulator.arm import arm_model, link_frames
from studio.manipulator.hover import hover_check, payload_limit
from studio.manipulator.newton_euler import static_base_wrench
from studio.manipulator.workspace import mass_points

Vec = NDArray[np.float64]


def _r(x: float) -> float:
    return float(round(float(x), 9)) + 0.0


def _rs(v: Any) -> list[float]:
    return [_r(x) for x in np.asarray(v, dtype=float).ravel()]


@lru_cache(maxsize=64)
def _arm_statics(section: Manipulator) -> tuple[Vec, Vec, Vec, Vec]:
    """What the posed arm alone implies, independent of the airframe (cached by section).

    (base wrench (6,) N/N·m, its change per kg of payload (6,), the arm's mass moment
    Σ m_i·p_i (3,) kg·m, tool position (3,) m) — so a tilt or span edit re-runs only hover.
    """
    arm = arm_model(section)
    q = arm.q_default
    wrench = static_base_wrench(arm, q)
    per_kg = -(static_base_wrench(arm, q, payload_kg=1.0) - static_base_wrench(arm, q,
                                                                               payload_kg=0.0))
    moment, tool = mass_points(arm, q[None, :])
    return (readonly(wrench, float), readonly(per_kg, float), readonly(moment[0], float),
            readonly(tool[0], float))


@lru_cache(maxsize=64)
def manipulator_report(design: Design) -> dict[str, Any]:
    """JSON-ready summary of the design's arm and of hover with it.

    Always has ``present``, ``base_wrench`` (zeros without an arm),
    ``hover_feasible`` and ``hover_margin``; with an arm also its mass, pose, tool
    position, composite mass and CoG, hover rotor speeds and the largest payload
    the airframe can hold at this pose (``max_payload_kg``).
    """
    check_bare = hover_check(design)
    if design.manipulator is None:
        return {
            "present": False,
            "base_wrench": [0.0] * 6,
            "hover_feasible": check_bare.feasible,
            "hover_margin": _r(check_bare.margin),
            "hover_speeds_rad_s": _rs(check_bare.speeds),
        }
    arm = arm_model(design)
    q = arm.q_default
    wrench, per_kg, moment, tool = _arm_statics(design.manipulator)
    check = hover_check(design, wrench)
    body = design.body
    total = body.mass_kg + arm.mass_kg + arm.payload_kg
    cog = (body.mass_kg * np.asarray(body.cog_offset_m) + moment + arm.payload_kg * tool)
    extra = payload_limit(design, check.required_wrench, per_kg)
    return {
        "present": True,
        "arm_mass_kg": _r(arm.mass_kg),
        "payload_kg": _r(arm.payload_kg),
        "joint_positions_deg": _rs(np.degrees(q)),
        "tool_position_m": _rs(link_frames(arm, q)[-1, :3, 3]),
        "composite_mass_kg": _r(total),
        "composite_cog_m": _rs(cog / total),
        "base_wrench": _rs(wrench),
        "base_wrench_frame": "FLU body frame at the body origin; wrench of the arm on the body "
                             "[Fx, Fy, Fz, Mx, My, Mz] in N and N·m (static, gravity only)",
        "hover_feasible": check.feasible,
        "hover_margin": _r(check.margin),
        "hover_margin_definition": "min over rotors of min(ω², ω_max² − ω²)/ω_max²; < 0 is "
                                   "infeasible",
        "hover_speeds_rad_s": _rs(check.speeds),
        "hover_limiting_rotor": check.limiting_rotor,
        "max_payload_kg": _r(arm.payload_kg + extra) if np.isfinite(extra) else None,
    }
