"""The wrench → rotor speeds demonstrator's pure logic (studio.analysis.demonstrator)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.allocation import allocation
from studio.analysis.demonstrator import (
    BACKWARDS,
    FEASIBLE,
    LIMIT_TOL,
    SATURATES,
    UNREACHABLE,
    design_response,
    respond,
    slider_ranges,
)
from studio.analysis.efficiency import comparator_design
from studio.analysis.wrench_set import hover_wrench
from studio.design import load

from ..strategies import designs


@settings(max_examples=40, deadline=None)
@given(design=designs(), x=st.lists(st.floats(-1.0, 1.0), min_size=12, max_size=12))
def test_a_times_pinv_w_is_w_inside_the_column_space(design, x):
    alloc = allocation(design)
    n = alloc.rotor_count
    w = alloc.matrix @ (np.asarray(x[:n]) * design.rotor.max_speed_rad_s ** 2)
    r = respond(alloc, w, max_speed_rad_s=design.rotor.max_speed_rad_s)
    assert r.in_column_space and r.status != UNREACHABLE
    np.testing.assert_allclose(alloc.matrix @ r.squared_speeds, w,
                               atol=1e-9 * max(np.linalg.norm(w), 1.0))
    np.testing.assert_allclose(r.achieved, w, atol=1e-9 * max(np.linalg.norm(w), 1.0))


@settings(max_examples=60, deadline=None)
@given(design=designs(rotor_counts=(6,)),
       x=st.lists(st.floats(-0.5, 1.5), min_size=6, max_size=6))
def test_classification_matches_the_speed_limits(design, x):
    """n = 6 and rank 6: A⁺·(A·x) = x, so the verdict must follow 0 ≤ x_i ≤ ω_max²."""
    wmax2 = design.rotor.max_speed_rad_s ** 2
    squared = np.asarray(x) * wmax2
    alloc = allocation(design)
    r = respond(alloc, alloc.matrix @ squared, max_speed_rad_s=design.rotor.max_speed_rad_s)
    np.testing.assert_allclose(r.squared_speeds, squared, rtol=1e-6, atol=1e-6 * wmax2)
    # compare against the limits of the computed ω² (x near a limit may round either way)
    s = r.squared_speeds
    assert r.backwards == tuple(int(i) + 1 for i in np.flatnonzero(s < -LIMIT_TOL * wmax2))
    assert r.saturated == tuple(int(i) + 1 for i in
                                np.flatnonzero(s > (1 + LIMIT_TOL) * wmax2))
    inside = bool(np.all((s >= -LIMIT_TOL * wmax2) & (s <= (1 + LIMIT_TOL) * wmax2)))
    assert r.feasible == inside
    assert (r.margin_rad_s >= 0) == inside or abs(r.margin_rad_s) < 1e-3
    if not inside:
        assert r.status == (BACKWARDS if r.backwards else SATURATES)
        assert "Not feasible" in r.text()
    else:
        assert r.text().startswith("Feasible")


def test_hover_is_feasible_at_the_seed_hover_speed():
    proto = load("prototype")
    r = design_response(proto, hover_wrench(proto))
    assert r.status == FEASIBLE
    np.testing.assert_allclose(r.speeds_rad_s, 447.8348901, rtol=1e-8)  # hover, all equal
    assert r.margin_rad_s == pytest.approx(750 - 447.8348901, rel=1e-8)
    assert "Margin 302 rad/s" in r.text()


def test_saturation_and_backwards_name_the_rotor():
    proto = load("prototype")
    wmax = proto.rotor.max_speed_rad_s
    alloc = allocation(proto)
    squared = np.full(6, 400.0 ** 2)
    squared[2] = (wmax + 20) ** 2
    r = respond(alloc, alloc.matrix @ squared, max_speed_rad_s=wmax)
    assert r.status == SATURATES and r.saturated == (3,)
    assert "rotor 3 saturates at ω_max (needs 770 > 750 rad/s)" in r.text()
    assert r.margin_rad_s == pytest.approx(-20.0, abs=1e-6) and r.critical_rotor == 3
    squared[2] = 400.0 ** 2
    squared[4] = -(50.0 ** 2)
    r = respond(alloc, alloc.matrix @ squared, max_speed_rad_s=wmax)
    assert r.status == BACKWARDS and r.backwards == (5,)
    assert "rotor 5 would have to spin backwards" in r.text()
    assert r.speeds_rad_s[4] == pytest.approx(-50.0, rel=1e-6)
    assert r.margin_rad_s == pytest.approx(-50.0, rel=1e-6)


def test_lateral_force_is_outside_the_parallel_comparators_column_space():
    proto = load("prototype")
    w = np.asarray(hover_wrench(proto)) + np.array([0.0, 3.0, 0.0, 0.0, 0.0, 0.0])
    tilted = design_response(proto, w)
    assert tilted.feasible
    parallel = design_response(proto, w, parallel=True)
    assert comparator_design(proto).airframe.tilt_deg == 0.0
    assert parallel.status == UNREACHABLE and parallel.rank == 4
    assert not parallel.feasible
    np.testing.assert_allclose(parallel.residual, [0, 3.0, 0, 0, 0, 0], atol=1e-9)
    text = parallel.text()
    assert "outside the column space of A" in text and "Fy = +3 N" in text
    assert "Fx and Fy rows of A are zero" in text
    # hover alone is inside the parallel frame's column space
    assert design_response(proto, hover_wrench(proto), parallel=True).status == FEASIBLE


def test_bad_input_is_refused_with_the_value():
    alloc = allocation(load("prototype"))
    with pytest.raises(ValueError, match=r"wrench = .*nan"):
        respond(alloc, [0, 0, float("nan"), 0, 0, 0], max_speed_rad_s=750.0)
    with pytest.raises(ValueError, match="max_speed_rad_s = -1"):
        respond(alloc, np.zeros(6), max_speed_rad_s=-1.0)


def test_slider_ranges_cover_hover_and_are_readable():
    proto = load("prototype")
    force, torque = slider_ranges(proto)
    assert force >= hover_wrench(proto)[2] and torque > 0
    assert slider_ranges(comparator_design(proto))[0] >= hover_wrench(proto)[2]
    for value in (force, torque):
        mantissa = value / 10 ** np.floor(np.log10(value))
        assert round(mantissa, 9) in (1.0, 2.0, 2.5, 5.0)
