"""Efficiency metrics: Tables 6.2/6.3, Eq 4.10, Fig 4.1, and general = analytic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.allocation import allocation
from studio.analysis.efficiency import (
    RELATIONS,
    analytic_efficiency,
    comparator_design,
    efficiency,
    efficiency_curves,
    power_factors,
    table63_reading,
)
from studio.design import Design, load, with_changes
from tests.strategies import SIGNS, designs

RATIO = 0.01555  # d/b (m), SPEC-NOTES erratum 2
L_J = 0.55
TOL4 = 5e-5  # half a unit in the 4th printed decimal
# Table pairs are (sgn α = −q1, sgn α = q1); (s_α, q1) choices realising each relation.
RELATION_SIGNS = {-1: ((1, -1), (-1, 1)), 1: ((1, 1), (-1, -1))}


def table_design(*, beta_deg: float, span_m: float, alpha_sign: int, spin_q1: int) -> Design:
    base = load("prototype")
    d = with_changes(base, "rotor", drag_coeff=RATIO * base.rotor.thrust_coeff)
    return with_changes(d, "airframe", tilt_deg=beta_deg, cross_span_m=span_m,
                        comparator_span_m=L_J, alpha_sign=alpha_sign, spin_q1=spin_q1)


def eps_tau(beta_deg: float, span_m: float, relation: int) -> list[float]:
    out = []
    for s, q1 in RELATION_SIGNS[relation]:
        e = efficiency(table_design(beta_deg=beta_deg, span_m=span_m, alpha_sign=s, spin_q1=q1))
        assert e.eps_tau_x is not None and e.eps_tau_y is not None
        assert abs(e.eps_tau_x - e.eps_tau_y) < 1e-12
        out.append(e.eps_tau_x)
    return out


@pytest.mark.parametrize(
    ("span", "anti", "same"),
    [(L_J, 0.7998, 0.7018), (L_J / math.cos(math.pi / 6), 1.0573, 0.9443)],
)
def test_table_6_2(span: float, anti: float, same: float) -> None:
    for v in eps_tau(30.0, span, -1):
        assert abs(v - anti) <= TOL4
    for v in eps_tau(30.0, span, 1):
        assert abs(v - same) <= TOL4


def test_table_6_2_exact_spans_give_unity() -> None:
    t = math.tan(math.pi / 6)
    base = L_J / math.cos(math.pi / 6)
    # sgn α = −q1 needs the smaller span, sgn α = q1 the larger (Eq 4.16, ∓ = −s_α).
    for v in eps_tau(30.0, base - 2 * RATIO * t, -1) + eps_tau(30.0, base + 2 * RATIO * t, 1):
        assert abs(v - 1.0) < 1e-12


@pytest.mark.parametrize(
    ("beta_deg", "eq416", "table", "yaw"),
    [(30.0, (1.2866, 1.1615), (1.2727, 1.1747), (108.7, 147.8)),
     (45.0, (0.8893, 0.7449), (0.8730, 0.7599), (233.0, 278.1))],
)
def test_table_6_3(beta_deg: float, eq416: tuple[float, float], table: tuple[float, float],
                   yaw: tuple[float, float]) -> None:
    for k, relation in enumerate((-1, 1)):
        for v in eps_tau(beta_deg, 0.7024, relation):
            assert abs(v - eq416[k]) <= TOL4
        for s, q1 in RELATION_SIGNS[relation]:
            e = efficiency(table_design(beta_deg=beta_deg, span_m=0.7024, alpha_sign=s,
                                        spin_q1=q1))
            assert e.eps_tau_z is not None and abs(e.eps_tau_z - yaw[k]) <= 0.05
            reading = table63_reading(beta_rad=math.radians(beta_deg), alpha_sign=s, spin_q1=q1,
                                      span_m=0.7024, comparator_span_m=L_J,
                                      drag_to_thrust_m=RATIO)
            assert abs(reading.eps_tau_xy - table[k]) <= TOL4
            assert abs(reading.eps_tau_z - e.eps_tau_z) < 1e-9 * e.eps_tau_z
            # The table prints the yaw values under swapped headers.
            assert abs(reading.eps_tau_z_printed - yaw[1 - k]) <= 0.05


def test_table_6_3_configurations_trade_roll_against_yaw() -> None:
    anti = efficiency(table_design(beta_deg=30.0, span_m=0.7024, alpha_sign=1, spin_q1=-1))
    same = efficiency(table_design(beta_deg=30.0, span_m=0.7024, alpha_sign=1, spin_q1=1))
    assert anti.eps_tau_x > same.eps_tau_x and anti.eps_tau_z < same.eps_tau_z


def test_planar_point_efficiencies_eq_4_10_and_erratum_1() -> None:
    e = efficiency(load("prototype"))
    t2 = math.tan(math.pi / 6) ** 2
    assert abs(e.eps_n_x_plus - 0.0833) <= TOL4 and abs(e.eps_n_x_plus - t2 / 4) < 1e-12
    assert abs(e.eps_n_lateral - t2 / 3) < 1e-12
    assert abs(e.eps_n_x_minus - t2) < 1e-12
    measured = (3.15 / 11.2) ** 2  # §6.4.2: 3.15 N forward at 11.2 N vertical
    assert abs(measured - 0.0791) <= TOL4
    assert abs((1 - measured / e.eps_n_x_plus) - 0.0508) <= 5e-4
    assert abs(e.eps_n_x_plus - 0.06501) > 0.01  # the text's 0.06501 is not the theory


def test_alpha_sign_swaps_forward_and_backward() -> None:
    pos, neg = efficiency(load("fa-hex-alpha-pos-ccw")), efficiency(load("fa-hex-alpha-neg-cw"))
    assert abs(neg.eps_n_x_plus - pos.eps_n_x_minus) < 1e-12
    assert abs(neg.eps_n_x_minus - pos.eps_n_x_plus) < 1e-12
    assert abs(neg.eps_n_lateral - pos.eps_n_lateral) < 1e-12


def test_hexrotor_power_factors_fig_4_1() -> None:
    cp = power_factors(6)
    assert abs(cp["x_plus"] - 0.5) < 1e-12
    assert abs(cp["y_plus"] - 2 / 3) < 1e-12 and abs(cp["y_minus"] - 2 / 3) < 1e-12
    assert abs(cp["lateral"] - 2 / 3) < 1e-12
    assert abs(cp["x_minus"] - 2.0) < 1e-12


@pytest.mark.parametrize(("n", "value"), [(8, 2 - math.sqrt(2)), (12, 4 - 2 * math.sqrt(3))])
def test_mod4_rotor_counts_have_direction_independent_power_factors(n: int, value: float) -> None:
    cp = power_factors(n)
    for key in ("x_plus", "y_plus", "y_minus", "x_minus"):
        assert abs(cp[key] - value) < 1e-12


def test_parallel_designs_are_their_own_comparator() -> None:
    for preset in ("hexa-x", "octa-x", "quad-x"):
        e = efficiency(load(preset))
        for v in (e.eps_z, e.eps_tau_x, e.eps_tau_y, e.eps_tau_z):
            assert v is not None and abs(v - 1.0) < 1e-12
        assert e.eps_n_x_plus is None and e.eps_n_lateral is None and e.eps_n_x_minus is None


def test_comparator_is_parallel_class_j_at_l_j() -> None:
    design = load("prototype")
    c = comparator_design(design)
    assert c.airframe.orientation_class == "J" and c.airframe.tilt_deg == 0.0
    assert c.airframe.cross_span_m == design.airframe.comparator_span_m
    assert c.rotor == design.rotor and c.airframe.spin_q1 == design.airframe.spin_q1
    hexa = with_changes(load("hexa-x"), "airframe", cross_span_m=0.55)
    np.testing.assert_allclose(allocation(c).matrix, allocation(hexa).matrix, atol=1e-18)


def test_unproducible_axis_is_none() -> None:
    base = load("prototype")
    # b_roll = 0 at tan β = L_i/(2·d/b) for sgn α = q1: roll/pitch not producible.
    beta = math.degrees(math.atan(base.airframe.cross_span_m / (2 * base.drag_to_thrust_m)))
    e = efficiency(with_changes(base, "airframe", tilt_deg=beta, spin_q1=1))
    assert e.eps_tau_x is None and e.eps_tau_y is None and e.eps_tau_z is not None


def _close(general: float | None, analytic: float, scale: float = 1.0) -> None:
    if general is None:  # the axis vanished: analytic value must be ~0
        assert abs(analytic) < 1e-9 * scale
    else:
        assert abs(general - analytic) <= 1e-9 * max(1.0, abs(analytic))


@given(design=designs())
@settings(max_examples=60, deadline=None)
def test_general_definition_equals_eq_4_5_and_4_16(design: Design) -> None:
    a = design.airframe
    e = efficiency(design)
    ae = analytic_efficiency(
        beta_rad=math.radians(a.tilt_deg), alpha_sign=a.alpha_sign, spin_q1=a.spin_q1,
        span_m=a.cross_span_m, comparator_span_m=a.comparator_span_m,
        drag_to_thrust_m=design.drag_to_thrust_m, rotor_count=a.rotor_count)
    _close(e.eps_z, ae.eps_z)
    _close(e.eps_tau_x, ae.eps_tau_x)
    _close(e.eps_tau_y, ae.eps_tau_y)
    _close(e.eps_tau_z, ae.eps_tau_z)
    _close(e.eps_n_x_plus, ae.eps_n_x_plus)
    _close(e.eps_n_lateral, ae.eps_n_lateral)
    _close(e.eps_n_x_minus, ae.eps_n_x_minus)


@given(beta=st.floats(0.0, 89.0), s=SIGNS, q1=SIGNS, li=st.floats(0.2, 1.5))
@settings(max_examples=40, deadline=None)
def test_eps_z_and_yaw_do_not_depend_on_comparator_span(beta: float, s: int, q1: int,
                                                        li: float) -> None:
    kw = {"beta_rad": math.radians(beta), "alpha_sign": s, "spin_q1": q1, "span_m": li,
          "drag_to_thrust_m": RATIO}
    a, b = analytic_efficiency(comparator_span_m=0.3, **kw), analytic_efficiency(
        comparator_span_m=0.9, **kw)
    assert a.eps_z == b.eps_z and a.eps_tau_z == b.eps_tau_z
    assert abs(a.eps_z - math.cos(math.radians(beta)) ** 2) < 1e-15


def test_efficiency_curves_match_general_efficiency() -> None:
    design = load("prototype")
    curves = efficiency_curves(design)
    assert curves.beta_deg.shape == (361,)
    assert curves.beta_deg[0] == 0 and curves.beta_deg[-1] == 180
    assert curves.eps_tau_x.shape == (2, 361) and curves.relations == RELATIONS
    np.testing.assert_array_equal(curves.alpha_sign, [1, -1])  # q1 = −1: (−q1, +q1)
    for j in (10, 45, 60, 90, 150):  # β = 5°, 22.5°, 30°, 45°, 75°
        for row, s in enumerate(curves.alpha_sign):
            d = with_changes(design, "airframe", tilt_deg=float(curves.beta_deg[j]),
                             alpha_sign=int(s))
            e = efficiency(d)
            assert abs(curves.eps_z[j] - e.eps_z) < 1e-12
            for name in ("eps_tau_x", "eps_tau_y", "eps_tau_z", "eps_n_x_plus"):
                general = getattr(e, name)
                value = getattr(curves, name)[row, j]
                assert abs(value - general) <= 1e-9 * max(1.0, abs(general)), (name, j, row)
    assert not curves.eps_tau_x.flags.writeable


def test_efficiency_curves_cover_beyond_ninety_degrees() -> None:
    curves = efficiency_curves(load("prototype"), beta_deg=np.array([120.0, 179.0]))
    assert np.all(np.isfinite(curves.eps_tau_x)) and np.all(curves.eps_tau_z > 0)
    np.testing.assert_allclose(curves.eps_z, np.cos(np.radians([120.0, 179.0])) ** 2)
