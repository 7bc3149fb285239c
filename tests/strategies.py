"""Hypothesis strategies shared by the test suite.

``designs()`` draws valid class-S1 fully-actuated designs by editing a preset with
:func:`studio.design.with_changes` (so every drawn design passed validation).
"""

from __future__ import annotations

from collections.abc import Sequence

from hypothesis import strategies as st

from studio.design import Design, load, with_changes

SIGNS = st.sampled_from((-1, 1))
"""s_α or q1."""


@st.composite
def designs(
    draw: st.DrawFn,
    *,
    preset: str = "prototype",
    rotor_counts: Sequence[int] = (6, 8, 10, 12),
    tilt_deg: tuple[float, float] = (1.0, 89.0),
    span_m: tuple[float, float] = (0.2, 1.5),
    drag_to_thrust_m: tuple[float, float] | None = (0.005, 0.05),
) -> Design:
    """A valid S1 design from ``preset`` with random n, β, s_α, q1, L_i, L_j (and d/b).

    ``drag_to_thrust_m=None`` keeps the preset's rotor drag.
    """
    base = load(preset)
    design = with_changes(
        base, "airframe",
        orientation_class="S1",
        rotor_count=draw(st.sampled_from(tuple(rotor_counts))),
        tilt_deg=draw(st.floats(*tilt_deg)),
        alpha_sign=draw(SIGNS),
        spin_q1=draw(SIGNS),
        cross_span_m=draw(st.floats(*span_m)),
        comparator_span_m=draw(st.floats(*span_m)),
        alpha_deg=None, beta_deg=None, spin=None,
    )
    if drag_to_thrust_m is not None:
        ratio = draw(st.floats(*drag_to_thrust_m))
        design = with_changes(design, "rotor", drag_coeff=ratio * design.rotor.thrust_coeff)
    return design
