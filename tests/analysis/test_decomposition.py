"""A = diag(b)·E (Eq 3.30–3.31): the four solutions, β = 0, n-rotors, the quadrotor."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from studio.allocation import allocation
from studio.analysis.bases import hexrotor_E, nrotor_basis
from studio.analysis.decomposition import (
    Decomposition,
    analytic_b,
    decomposition,
    fully_actuated_solutions,
)
from studio.design import Design, load, with_changes
from tests.strategies import SIGNS, designs

SOLUTION_PRESETS = ("fa-hex-alpha-pos-ccw", "fa-hex-alpha-pos-cw", "fa-hex-alpha-neg-ccw",
                    "fa-hex-alpha-neg-cw")


@pytest.mark.parametrize("preset", SOLUTION_PRESETS)
def test_four_solutions_factor_as_diag_b_E(preset: str) -> None:
    design = load(preset)
    a = allocation(design)
    dec = decomposition(design)
    assert isinstance(dec, Decomposition)
    np.testing.assert_allclose(dec.E, hexrotor_E(), atol=1e-15)
    np.testing.assert_allclose(np.diag(dec.b) @ hexrotor_E(), a.matrix,
                               rtol=0, atol=1e-12 * np.max(np.abs(a.matrix)))
    np.testing.assert_allclose(dec.b, analytic_b(design), rtol=1e-12, atol=0)
    assert dec.fully_actuated and a.fully_actuated
    # Then the minimum-norm inverse is Eᵀ·diag(b)⁻¹ (Eq 4.1).
    np.testing.assert_allclose(a.pinv, hexrotor_E().T / dec.b, rtol=1e-9,
                               atol=1e-12 * np.max(np.abs(a.pinv)))


def test_solution_presets_match_fig_3_2_letters() -> None:
    sols = fully_actuated_solutions(30.0)
    assert [s.letter for s in sols] == ["a", "b", "c", "d"]
    assert [(s.alpha_sign, s.spin_q1) for s in sols] == [(1, -1), (1, 1), (-1, -1), (-1, 1)]
    assert [s.rotor1_direction for s in sols] == ["ccw", "cw", "ccw", "cw"]
    for s in sols:
        a = load(s.preset).airframe
        assert (a.alpha_sign, a.spin_q1, a.tilt_deg) == (s.alpha_sign, s.spin_q1, 30.0)
        assert s.alpha_deg[0] == 90.0 * s.alpha_sign and s.alpha_deg[1] == -90.0 * s.alpha_sign
        assert s.spin == tuple(s.spin_q1 * k for k in (1, -1, 1, -1, 1, -1))
    assert sols[0].sign_relation == "sgn α = −q1" and sols[1].sign_relation == "sgn α = q1"


@given(beta=st.floats(0.5, 89.5), s=SIGNS, q1=SIGNS)
@settings(max_examples=40, deadline=None)
def test_numeric_b_equals_analytic_b_over_the_families(beta: float, s: int, q1: int) -> None:
    design = with_changes(load("prototype"), "airframe", tilt_deg=beta, alpha_sign=s, spin_q1=q1)
    dec = decomposition(design)
    assert dec is not None
    np.testing.assert_allclose(dec.b, analytic_b(design), rtol=1e-10,
                               atol=1e-12 * np.max(np.abs(dec.b)))


def test_parallel_hexrotor_has_zero_planar_rows_and_rank_4() -> None:
    design = load("hexa-x")
    a = allocation(design)
    np.testing.assert_array_equal(a.matrix[:2], 0.0)
    assert a.rank == 4 and not a.fully_actuated
    assert set(a.missing_axes) == {"Fx", "Fy"}
    dec = decomposition(design)
    assert dec is not None and not dec.fully_actuated
    np.testing.assert_array_equal(dec.b[:2], 0.0)
    np.testing.assert_allclose(dec.b, analytic_b(design), rtol=1e-12, atol=1e-20)


def test_tilted_design_at_beta_zero_is_the_parallel_design() -> None:
    flat = with_changes(load("prototype"), "airframe", tilt_deg=0.0, cross_span_m=0.55)
    np.testing.assert_allclose(allocation(flat).matrix, allocation(load("hexa-x")).matrix,
                               atol=1e-18)


def test_quadrotor_is_not_fully_actuated_and_has_no_decomposition() -> None:
    design = load("quad-x")
    assert allocation(design).rank == 4
    assert decomposition(design) is None


@given(beta=st.floats(0.01, 89.99, exclude_min=True), s=SIGNS, q1=SIGNS)
@settings(max_examples=60, deadline=None)
def test_tilted_quadrotor_is_never_fully_actuated(beta: float, s: int, q1: int) -> None:
    design = with_changes(load("quad-x"), "airframe", orientation_class="S1", tilt_deg=beta,
                          alpha_sign=s, spin_q1=q1)
    a = allocation(design)
    assert a.rank < 6 and not a.fully_actuated
    assert decomposition(design) is None


@pytest.mark.parametrize("n", [6, 8, 10, 12])
def test_decomposition_exists_for_alternating_s1_n_rotors(n: int) -> None:
    design = with_changes(load("prototype"), "airframe", rotor_count=n)
    dec = decomposition(design)
    assert dec is not None and dec.fully_actuated
    np.testing.assert_array_equal(dec.E, nrotor_basis(n))
    np.testing.assert_allclose(dec.b, analytic_b(design), rtol=1e-12)


def test_non_compliant_design_has_no_decomposition() -> None:
    # Same spin on all rotors breaks the yaw row (it is no longer ∝ (−1)^(i+1)).
    design = with_changes(load("prototype"), "airframe", orientation_class="Q3",
                          alpha_deg=(90, -90, 90, -90, 90, -90), beta_deg=(30,) * 6,
                          spin=(1,) * 6)
    assert decomposition(design) is None
    with pytest.raises(ValueError, match="orientation_class = 'Q3'"):
        analytic_b(design)


@given(design=designs())
@settings(max_examples=50, deadline=None)
def test_pinv_is_right_inverse_when_full_rank(design: Design) -> None:
    a = allocation(design)
    dec = decomposition(design)
    assert dec is not None
    # Rank 6 exactly when every b_k ≠ 0 (b_roll = 0 at tan β = L·b/(2d) for sgn α = q1,
    # b_yaw = 0 at tan β = 2d/(L·b) for sgn α = −q1).
    assert a.fully_actuated == dec.fully_actuated
    assume(a.fully_actuated)
    np.testing.assert_allclose(a.matrix @ a.pinv, np.eye(6), atol=1e-8)
    np.testing.assert_allclose(a.pinv, dec.E.T / dec.b, rtol=1e-7,
                               atol=1e-9 * np.max(np.abs(a.pinv)))


@pytest.mark.parametrize(("relation", "row"), [(1, 3), (-1, 5)])
def test_rank_drops_where_a_b_vanishes(relation: int, row: int) -> None:
    """sgn α·q1 = +1 loses roll/pitch at tan β = L/(2·d/b); = −1 loses yaw at 2·(d/b)/L."""
    base = load("prototype")
    ratio, span = base.drag_to_thrust_m, base.airframe.cross_span_m
    tan_beta = span / (2 * ratio) if relation == 1 else 2 * ratio / span
    design = with_changes(base, "airframe", tilt_deg=float(np.degrees(np.arctan(tan_beta))),
                          alpha_sign=1, spin_q1=relation)
    dec = decomposition(design)
    assert dec is not None
    assert abs(dec.b[row]) < 1e-12 * np.max(np.abs(dec.b))
    assert allocation(design).rank < 6
