"""Hypothesis strategy: designs drawn anywhere inside the documented ranges, corners included.

Every float is drawn from its range in ``studio.design`` (the constants, not copies),
log-uniformly over ranges spanning decades and with a strong bias to the two end
points, so the corner cases (the lightest micro-drone with the stiffest rotor, the
1,000 kg airframe with a 1 rad/s rotor, …) are drawn often.
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

from studio.design import ORIENTATION_CLASSES, Design, load_preset, model, with_changes
from studio.design import manipulator as arm

_TILT_MAX_DEG = math.nextafter(90.0, 0.0)
"""The largest tilt accepted (β < 90)."""


def ranged(lo: float, hi: float) -> st.SearchStrategy[float]:
    """A float in [lo, hi]: the end points, values next to them, or spread over the range."""
    ends = st.sampled_from([lo, hi])
    if lo > 0 and hi / lo > 100:
        inner = st.floats(math.log10(lo), math.log10(hi)).map(
            lambda e: min(hi, max(lo, 10.0 ** e)))
    else:
        inner = st.floats(lo, hi, allow_nan=False, allow_infinity=False)
    return st.one_of(ends, ends, inner)


@st.composite
def _airframe(draw: st.DrawFn) -> dict[str, object]:
    n = draw(st.sampled_from((4, 6, 8, 10, 12)))
    cls = draw(st.sampled_from(ORIENTATION_CLASSES))
    out: dict[str, object] = {
        "rotor_count": n,
        "orientation_class": cls,
        "tilt_deg": draw(st.one_of(st.sampled_from([0.0, _TILT_MAX_DEG]),
                                   st.floats(0.0, _TILT_MAX_DEG))),
        "alpha_sign": draw(st.sampled_from((-1, 1))),
        "spin_q1": draw(st.sampled_from((-1, 1))),
        "cross_span_m": draw(ranged(*model.SPAN_RANGE_M)),
        "comparator_span_m": draw(ranged(*model.SPAN_RANGE_M)),
        "alpha_deg": None, "beta_deg": None, "spin": None,
    }
    if cls != "S1" and draw(st.booleans()):
        out["alpha_deg"] = draw(st.lists(ranged(*model.ROTOR_ANGLE_RANGE_DEG),
                                         min_size=n, max_size=n))
        out["beta_deg"] = draw(st.lists(
            st.one_of(st.sampled_from([0.0, math.nextafter(180.0, 0.0)]), st.floats(0.0, 179.9)),
            min_size=n, max_size=n))
        out["spin"] = draw(st.lists(st.sampled_from((-1, 1)), min_size=n, max_size=n))
    return out


@st.composite
def _rotor(draw: st.DrawFn) -> dict[str, float]:
    b = draw(ranged(*model.THRUST_COEFF_RANGE))
    d_lo, d_hi = model.DRAG_COEFF_RANGE
    r_lo, r_hi = model.DRAG_TO_THRUST_RANGE_M
    lo, hi = max(d_lo, b * r_lo * (1 + 1e-9)), min(d_hi, b * r_hi * (1 - 1e-9))
    d = draw(ranged(lo, hi)) if lo < hi else lo
    return {"thrust_coeff": b, "drag_coeff": min(hi, max(lo, d)),
            "max_speed_rad_s": draw(ranged(*model.MAX_SPEED_RANGE_RAD_S)),
            "time_constant_s": draw(ranged(*model.TIME_CONSTANT_RANGE_S)),
            "inertia_kg_m2": draw(ranged(*model.ROTOR_INERTIA_RANGE_KG_M2))}


@st.composite
def _body(draw: st.DrawFn) -> dict[str, object]:
    diag = [draw(ranged(*model.BODY_INERTIA_RANGE_KG_M2)) for _ in range(3)]
    off = 0.3 * min(diag) * draw(st.sampled_from([0.0, 1.0, -1.0]))
    inertia = [[diag[0], off, 0.0], [off, diag[1], 0.0], [0.0, 0.0, diag[2]]]
    cog = [draw(ranged(*model.COG_OFFSET_RANGE_M)) for _ in range(3)]
    return {"mass_kg": draw(ranged(*model.MASS_RANGE_KG)), "inertia_kg_m2": inertia,
            "cog_offset_m": cog}


@st.composite
def _link_inertia(draw: st.DrawFn) -> list[float]:
    """Principal moments of a rigid body (triangle inequality), no products."""
    top = arm.LINK_INERTIA_LIMIT_KG_M2
    a = draw(st.one_of(st.just(0.0), ranged(1e-9, top)))
    b = draw(st.one_of(st.just(0.0), ranged(1e-9, top)))
    c = draw(st.floats(abs(a - b), min(top, a + b)))
    return [a, b, c, 0.0, 0.0, 0.0]


@st.composite
def _manipulator(draw: st.DrawFn) -> dict[str, object] | None:
    kind = draw(st.sampled_from(("none", "seed", "random")))
    if kind == "none":
        return None
    if kind == "seed":
        return {}
    k = draw(st.integers(1, arm.MAX_DH_ROWS))
    length, angle = ranged(*arm.ARM_LENGTH_RANGE_M), ranged(*arm.ARM_ANGLE_RANGE_DEG)
    rows = sorted(draw(st.sets(st.integers(1, k), min_size=1, max_size=k)))
    lo_j, hi_j = arm.JOINT_ANGLE_RANGE_DEG
    mins, maxs, pos = [], [], []
    for _ in rows:
        lo = draw(st.floats(lo_j, hi_j - 1.0))
        hi = draw(st.floats(lo + 1e-3, min(hi_j, lo + 720.0)))
        mins.append(lo)
        maxs.append(hi)
        pos.append(draw(st.floats(lo, hi)))
    masses = [draw(st.one_of(st.just(0.0), ranged(1e-6, arm.LINK_MASS_RANGE_KG[1])))
              for _ in range(k)]
    masses[draw(st.integers(0, k - 1))] = draw(ranged(1e-6, arm.LINK_MASS_RANGE_KG[1]))
    return {
        "mount_position_m": [draw(length) for _ in range(3)],
        "mount_rpy_deg": [draw(angle) for _ in range(3)],
        "dh_alpha_deg": [draw(angle) for _ in range(k)],
        "dh_a_m": [draw(length) for _ in range(k)],
        "dh_d_m": [draw(length) for _ in range(k)],
        "dh_theta_deg": [draw(angle) for _ in range(k)],
        "joint_rows": rows, "joint_min_deg": mins, "joint_max_deg": maxs,
        "joint_positions_deg": pos,
        "link_mass_kg": masses,
        "link_com_m": [draw(length) for _ in range(3 * k)],
        "link_inertia_kg_m2": [x for _ in range(k) for x in draw(_link_inertia())],
        "payload_kg": draw(ranged(*arm.PAYLOAD_RANGE_KG)),
    }


@st.composite
def wide_designs(draw: st.DrawFn) -> Design:
    """A valid design anywhere inside the documented ranges (built through validation)."""
    base = load_preset("prototype")
    design = with_changes(base, "airframe", **draw(_airframe()))
    design = with_changes(design, "rotor", **draw(_rotor()))
    design = with_changes(design, "body", **draw(_body()))
    section = draw(_manipulator())
    if section is None:
        return with_changes(design, None, manipulator=None)
    return with_changes(design, None, manipulator=arm.Manipulator(
        **{key: tuple(v) if isinstance(v, list) else v for key, v in section.items()}))
