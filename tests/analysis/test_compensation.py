"""Cross-span compensation: Table 6.2 spans, ε_τ = 1 at the exact span, isoclines."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings

from studio.analysis.compensation import (
    DEFAULT_SPAN_CLASSES_M,
    cross_span_compensation,
    isoclines,
)
from studio.analysis.efficiency import efficiency
from studio.design import Design, load, with_changes
from studio.design.model import SPAN_RANGE_M
from tests.strategies import designs


def table_design(alpha_sign: int, spin_q1: int) -> Design:
    base = load("prototype")
    d = with_changes(base, "rotor", drag_coeff=0.01555 * base.rotor.thrust_coeff)
    return with_changes(d, "airframe", tilt_deg=30.0, cross_span_m=0.55, comparator_span_m=0.55,
                        alpha_sign=alpha_sign, spin_q1=spin_q1)


def test_table_6_2_spans() -> None:
    c = cross_span_compensation(table_design(1, -1))
    assert abs(c.approximate_m - 0.6351) < 1e-4
    plus, minus = c.exact_m
    assert abs(plus - 0.6530) < 1e-4 and abs(minus - 0.6172) < 1e-4
    assert abs(c.epsilon_tau_at_approximate - 1.0573) <= 5e-5
    assert abs(c.epsilon_tau_at_design_span - 0.7998) <= 5e-5


def test_exact_span_for_each_sign_relation() -> None:
    anti = cross_span_compensation(table_design(1, -1))  # sgn α = −q1: the smaller span
    same = cross_span_compensation(table_design(1, 1))  # sgn α = q1: the larger span
    assert anti.sign_relation == -1 and same.sign_relation == 1
    assert anti.exact_for_design_m == anti.exact_m[1] and abs(anti.exact_m[1] - 0.61713) < 1e-5
    assert same.exact_for_design_m == same.exact_m[0] and abs(same.exact_m[0] - 0.65304) < 1e-5
    assert abs(same.epsilon_tau_at_approximate - 0.9443) <= 5e-5
    for c in (anti, same):
        lo, hi = c.epsilon_tau_bounds_at_approximate
        assert lo <= c.epsilon_tau_at_approximate <= hi
    # d/b rounded to 0.0155 m is what prints 0.6172 (SPEC-NOTES erratum 2).
    rounded = with_changes(table_design(1, -1), "rotor", drag_coeff=0.0155 * 3e-5)
    assert round(cross_span_compensation(rounded).exact_for_design_m, 4) == 0.6172
    assert round(anti.exact_for_design_m, 4) == 0.6171


@given(design=designs(tilt_deg=(0.0, 85.0)))
@settings(max_examples=60, deadline=None)
def test_exact_span_restores_unit_roll_pitch_efficiency(design: Design) -> None:
    c = cross_span_compensation(design)
    assert c.exact_for_design_m is not None
    # The exact span can lie beyond the physical range a design file accepts (steep tilts).
    assume(SPAN_RANGE_M[0] <= c.exact_for_design_m <= SPAN_RANGE_M[1])
    assume(SPAN_RANGE_M[0] <= c.approximate_m <= SPAN_RANGE_M[1])
    compensated = with_changes(design, "airframe", cross_span_m=c.exact_for_design_m)
    e = efficiency(compensated)
    assert abs(e.eps_tau_x - 1.0) < 1e-12 and abs(e.eps_tau_y - 1.0) < 1e-12
    assert abs(cross_span_compensation(compensated).epsilon_tau_at_design_span - 1.0) < 1e-12
    approx = with_changes(design, "airframe", cross_span_m=c.approximate_m)
    assert abs(efficiency(approx).eps_tau_x - c.epsilon_tau_at_approximate) < 1e-10


def test_isoclines_fig_4_29() -> None:
    beta = np.array([0.0, 30.0, 60.0])
    iso = isoclines(beta_deg=beta, drag_to_thrust_m=0.01555)
    np.testing.assert_array_equal(iso.span_classes_m, DEFAULT_SPAN_CLASSES_M)
    assert iso.approximate_m.shape == (6, 3) and iso.exact_m.shape == (2, 6, 3)
    np.testing.assert_allclose(iso.approximate_m[:, 0], DEFAULT_SPAN_CLASSES_M)
    np.testing.assert_allclose(iso.approximate_m[:, 2], 2 * np.array(DEFAULT_SPAN_CLASSES_M))
    k = DEFAULT_SPAN_CLASSES_M.index(0.55)
    assert abs(iso.exact_m[0, k, 1] - 0.65304) < 1e-5 and abs(iso.exact_m[1, k, 1] - 0.61713) < 1e-5
    assert np.all(iso.exact_m[1] <= iso.approximate_m)
    assert np.all(iso.approximate_m <= iso.exact_m[0])
    assert np.all(np.diff(isoclines().approximate_m, axis=1) >= 0)  # grows with tilt
    assert isoclines(beta_deg=beta).exact_m is None
    with pytest.raises(ValueError):
        iso.approximate_m[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"beta_deg": [10.0, 90.0]}, "beta_deg"), ({"beta_deg": [-1.0]}, "beta_deg"),
     ({"span_classes_m": [0.5, 0.0]}, "span_classes_m"),
     ({"drag_to_thrust_m": -0.01}, "drag_to_thrust_m")],
)
def test_isoclines_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        isoclines(**kwargs)


def test_zero_tilt_needs_no_compensation() -> None:
    c = cross_span_compensation(with_changes(load("prototype"), "airframe", tilt_deg=0.0))
    assert c.approximate_m == c.exact_m[0] == c.exact_m[1] == c.exact_for_design_m == 0.55
    assert math.isclose(c.epsilon_tau_at_approximate, 1.0)
