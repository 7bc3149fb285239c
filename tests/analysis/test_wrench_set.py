"""The attainable wrench set W = {A·s : 0 ≤ s ≤ ω_max²} and what is derived from it."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from studio.allocation import WRENCH_AXES, allocation
from studio.analysis.hull import unique_rows
from studio.analysis.polytopes import force_polygon
from studio.analysis.wrench_set import (
    force_projection,
    force_set_at_zero_torque,
    hover_margins,
    hover_wrench,
    torque_set_at_hover,
    wrench_set,
)
from studio.analysis.zonotope import zonotope3, zonotope_halfspaces
from studio.conventions import GRAVITY_M_S2
from studio.design import load, with_changes

PROTO = load("prototype")
W_MAX = PROTO.rotor.max_speed_rad_s ** 2


def tilted(n: int, **airframe: object):
    return with_changes(PROTO, "airframe", rotor_count=n, **airframe)


def with_body(design, **body: object):
    return with_changes(design, "body", **body)


DODECA = tilted(12)
OFFSET = with_body(PROTO, cog_offset_m=(0.04, -0.03, 0.0))


# ----------------------------------------------------------------- LP references


def lp_feasible(a: np.ndarray, h: np.ndarray, w: float) -> bool:
    """Some 0 ≤ s ≤ w with A·s = h (an LP, independent of the facet enumeration)."""
    res = linprog(np.zeros(a.shape[1]), A_eq=a, b_eq=h, bounds=[(0, w)] * a.shape[1],
                  method="highs")
    return res.status == 0


def lp_margin(a: np.ndarray, h: np.ndarray, w: float, e: np.ndarray) -> float:
    """max t with A·s = h + t·e, 0 ≤ s ≤ w."""
    n = a.shape[1]
    res = linprog(np.r_[np.zeros(n), -1.0], A_eq=np.column_stack([a, -e]), b_eq=h,
                  bounds=[(0, w)] * n + [(0, None)], method="highs")
    assert res.status == 0
    return -res.fun


def lp_support(obj: np.ndarray, a_eq: np.ndarray, b_eq: np.ndarray, w: float,
               d: np.ndarray) -> float:
    """max d·(obj·s) with a_eq·s = b_eq, 0 ≤ s ≤ w."""
    res = linprog(-(d @ obj), A_eq=a_eq, b_eq=b_eq, bounds=[(0, w)] * obj.shape[1],
                  method="highs")
    assert res.status == 0
    return -res.fun


def corner_images(g: np.ndarray) -> np.ndarray:
    corners = np.array(list(itertools.product([0.0, 1.0], repeat=g.shape[1])))
    return corners @ g.T


def hull_planes(points: np.ndarray) -> np.ndarray:
    eq = ConvexHull(points).equations  # triangulated: one row per simplex
    return eq[unique_rows(eq, 1e-7)]


def same_rows(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    if a.shape != b.shape:
        return False
    d = np.abs(a[:, None, :] - b[None, :, :]).max(axis=2)
    return bool(np.all(d.min(axis=1) < tol) and np.all(d.min(axis=0) < tol))


# ------------------------------------------------------------- zonotope geometry


def q1_design(n: int, seed: int):
    """An irregular design: class Q1 with random per-rotor α, β and spins."""
    rng = np.random.default_rng(seed)
    return with_changes(
        PROTO, "airframe", rotor_count=n, orientation_class="Q1",
        alpha_deg=tuple(rng.uniform(-90, 90, n)), beta_deg=tuple(rng.uniform(0, 50, n)),
        spin=tuple(int(x) for x in rng.choice([-1, 1], n)))


@pytest.mark.parametrize("design", [tilted(4), PROTO, tilted(8), q1_design(6, 1),
                                    q1_design(8, 2), tilted(8, tilt_deg=55, alpha_sign=-1)],
                         ids=["quad", "hexa", "octo", "q1-6", "q1-8", "octo-55"])
def test_force_projection_matches_the_hull_of_all_box_corner_images(design) -> None:
    g = allocation(design).matrix[:3] * W_MAX
    pts = corner_images(g)
    ref_planes = hull_planes(pts)
    ours = force_projection(design)
    scale = float(np.abs(pts).max())
    assert same_rows(ours.halfspaces / [1, 1, 1, scale], ref_planes / [1, 1, 1, scale], 1e-7)
    hv = pts[ConvexHull(pts).vertices]
    hv = hv[unique_rows(hv, 1e-6 * scale)]
    assert same_rows(ours.vertices / scale, hv / scale, 1e-9)
    assert len(ours.facets) == ours.halfspaces.shape[0]
    for face, h in zip(ours.facets, ours.halfspaces, strict=True):
        v = ours.vertices[list(face)]
        assert np.allclose(v @ h[:3] + h[3], 0, atol=1e-9 * scale)
        turn = sum(np.cross(v[i], v[(i + 1) % len(v)]) for i in range(len(v)))
        assert turn @ h[:3] > 0  # counter-clockwise seen from outside


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 8), st.integers(0, 2**31), st.sampled_from(["free", "parallel", "coplanar"]))
def test_zonotope3_matches_the_corner_hull_for_random_generators(n: int, seed: int,
                                                                 kind: str) -> None:
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(3, n))
    if kind == "parallel":
        g[:, 1] = -2.5 * g[:, 0]
    elif kind == "coplanar" and n >= 4:
        g[:, 2] = 0.7 * g[:, 0] - 1.3 * g[:, 1]
    c = rng.normal(size=3)
    pts = c + corner_images(g) - 0.5 * g.sum(axis=1)
    assume(np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-6) == 3)
    z = zonotope3(g, c, axes=("x", "y", "z"), units="")
    assert same_rows(z.halfspaces, hull_planes(pts), 1e-7)
    hv = pts[ConvexHull(pts).vertices]
    assert same_rows(z.vertices, hv[unique_rows(hv, 1e-7)], 1e-7)
    edges = sum(len(f) for f in z.facets) // 2
    assert z.vertices.shape[0] - edges + len(z.facets) == 2


@pytest.mark.parametrize(("n", "seed"), [(6, 0), (7, 1), (8, 2)])
def test_six_dimensional_facets_match_the_corner_hull(n: int, seed: int) -> None:
    g = np.random.default_rng(seed).normal(size=(6, n))
    pts = corner_images(g)
    normals, offsets = zonotope_halfspaces(g, 0.5 * g.sum(axis=1))
    ours = np.column_stack([normals, -offsets])
    assert same_rows(ours, hull_planes(pts), 1e-7)


def test_parallel_rotors_give_a_vertical_segment() -> None:
    design = load("hexa-x")
    seg = force_projection(design)
    assert seg.dimension == 1 and seg.facets == ()
    top = 6 * design.rotor.thrust_coeff * design.rotor.max_speed_rad_s ** 2
    assert same_rows(seg.vertices, np.array([[0, 0, 0], [0, 0, top]]), 1e-9)
    assert seg.contains([0, 0, top / 2]) and not seg.contains([1e-3, 0, top / 2])


# ------------------------------------------------------------------ hover


def test_hover_wrench_cancels_gravity_at_the_cog() -> None:
    h = hover_wrench(OFFSET)
    mg = OFFSET.body.mass_kg * GRAVITY_M_S2
    gravity_torque = np.cross(OFFSET.body.cog_offset_m, [0, 0, -mg])
    assert h[:3] == pytest.approx([0, 0, mg])
    assert h[3:] + gravity_torque == pytest.approx(np.zeros(3), abs=1e-12)


def test_prototype_hovers_at_equal_speeds_below_the_limit() -> None:
    hm = hover_margins(PROTO)
    assert hm.feasible and hm.in_attainable_set
    assert np.allclose(hm.speed_fraction, hm.speed_fraction[0])
    b, beta = PROTO.rotor.thrust_coeff, math.radians(30)
    omega = math.sqrt(PROTO.body.mass_kg * GRAVITY_M_S2 / (6 * b * math.cos(beta)))
    assert hm.speed_fraction[0] == pytest.approx(omega / PROTO.rotor.max_speed_rad_s)


@pytest.mark.parametrize("design", [PROTO, DODECA, OFFSET, load("hexa-x"), tilted(4)],
                         ids=["prototype", "dodeca", "cog-offset", "hexa-x", "quad"])
def test_hover_margins_match_an_independent_lp(design) -> None:
    hm = hover_margins(design)
    a, h = allocation(design).matrix, hover_wrench(design)
    w = design.rotor.max_speed_rad_s ** 2
    for k, axis in enumerate(WRENCH_AXES):
        for sign in (1, -1):
            e = sign * np.eye(6)[k]
            expected = lp_margin(a, h, w, e)
            assert hm.margin(axis, sign) == pytest.approx(expected, rel=1e-6, abs=1e-6), axis


def test_prototype_lateral_margins_follow_the_force_polygon() -> None:
    # below saturation the hover margins are the polygon's extents in physical units:
    # F/Fz = (b_1/b_3)·(u1/u3) with b_1/b_3 = tan β/√2 for the hexrotor
    hm, poly = hover_margins(PROTO), force_polygon(PROTO)
    assert poly is not None
    mg, ratio = PROTO.body.mass_kg * GRAVITY_M_S2, math.tan(math.radians(30)) / math.sqrt(2)
    assert hm.margin("Fx", 1) == pytest.approx(mg * ratio * poly.extent((1, 0)))
    assert hm.margin("Fx", 1) == pytest.approx(mg * math.tan(math.radians(30)) / 2)
    assert hm.margin("Fy", 1) == pytest.approx(mg * ratio * poly.extent((0, 1)))
    assert hm.margin("Fy", -1) == pytest.approx(hm.margin("Fy", 1))
    # backward the polygon allows tan β·mg, but ω_max binds first
    assert hm.margin("Fx", -1) < mg * ratio * poly.extent((-1, 0))


def test_margins_are_zero_along_axes_the_design_cannot_produce() -> None:
    hm = hover_margins(load("hexa-x"))
    assert hm.in_attainable_set
    for axis in ("Fx", "Fy"):
        assert hm.margin(axis, 1) == 0.0 and hm.margin(axis, -1) == 0.0
    assert hm.margin("Fz", 1) > 0 and hm.margin("tau_z", 1) > 0


def test_too_heavy_design_cannot_hover() -> None:
    heavy = with_body(PROTO, mass_kg=12.0)
    ws = wrench_set(heavy)
    assert not ws.hover.feasible and not ws.hover.in_attainable_set
    assert np.all(np.isnan(ws.hover.margins_plus))
    assert np.max(ws.hover.speed_fraction) > 1
    assert ws.torque_set_at_hover is None and "out of reach" in ws.torque_set_at_hover_note
    assert ws.force_set_at_zero_torque is not None  # independent of the weight
    doc = json.loads(json.dumps(ws.to_json(), allow_nan=False))
    assert doc["hover"]["margins"]["Fx"]["plus"] is None


def test_margin_rejects_unknown_axes_and_signs() -> None:
    hm = hover_margins(PROTO)
    with pytest.raises(ValueError, match="axis"):
        hm.margin("Fw")
    with pytest.raises(ValueError, match="sign"):
        hm.margin("Fx", 0)


@st.composite
def random_designs(draw):
    n = draw(st.sampled_from([4, 6, 8, 10, 12]))
    if draw(st.booleans()):
        # β = 0 exactly or clearly tilted: at β ≈ 0.001° "in range(A)" is a matter of the
        # LP solver's tolerance rather than of the geometry
        design = tilted(n, tilt_deg=draw(st.one_of(st.just(0.0), st.floats(1.0, 60.0))),
                        alpha_sign=draw(st.sampled_from([1, -1])),
                        spin_q1=draw(st.sampled_from([1, -1])))
    else:
        design = q1_design(n, draw(st.integers(0, 2**31)))
    return with_body(design, mass_kg=draw(st.floats(0.5, 15.0)),
                     cog_offset_m=(draw(st.floats(-0.1, 0.1)), draw(st.floats(-0.1, 0.1)), 0.0))


@settings(max_examples=60, deadline=None)
@given(random_designs())
def test_hover_is_in_the_attainable_set_exactly_when_admissible_speeds_exist(design) -> None:
    a, h = allocation(design).matrix, hover_wrench(design)
    w = design.rotor.max_speed_rad_s ** 2
    inner, outer = lp_feasible(a, h * (1 - 1e-6), w), lp_feasible(a, h * (1 + 1e-6), w)
    assume(inner == outer)  # not on the boundary, where "inside" is a matter of rounding
    hm = hover_margins(design)
    assert hm.in_attainable_set == inner
    alloc = allocation(design)
    if design.airframe.rotor_count == 6 and alloc.fully_actuated:
        s = np.linalg.solve(a, h)  # the unique hover speeds
        assert hm.in_attainable_set == bool(np.all(s >= 0) and np.all(s <= w))
        assert hm.feasible == hm.in_attainable_set
    if hm.feasible:
        assert hm.in_attainable_set  # the minimum-norm speeds are admissible speeds


def test_hover_can_be_attainable_although_the_minimum_norm_speeds_are_not() -> None:
    # n > 6: the minimum-norm speeds are one choice among many
    for design in (with_body(DODECA, cog_offset_m=(0.0, 0.3, 0.0), mass_kg=4.0),
                   with_body(tilted(8), cog_offset_m=(0.25, 0.0, 0.0), mass_kg=3.0)):
        hm = hover_margins(design)
        w = design.rotor.max_speed_rad_s ** 2
        assert hm.in_attainable_set == lp_feasible(allocation(design).matrix,
                                                   hover_wrench(design), w)
        if hm.in_attainable_set and not hm.feasible:
            return
    pytest.fail("expected a design whose hover needs speeds other than the minimum-norm ones")


# ------------------------------------------------------------- 3-D sections


DIRECTIONS = np.vstack([np.eye(3), -np.eye(3),
                        np.random.default_rng(7).normal(size=(4, 3))])


@pytest.mark.parametrize("design", [PROTO, DODECA, OFFSET, tilted(8, alpha_sign=-1),
                                    q1_design(12, 3)],
                         ids=["prototype", "dodeca", "cog-offset", "octo-neg", "q1-12"])
def test_force_set_at_zero_torque_support_matches_lp(design) -> None:
    poly = force_set_at_zero_torque(design)
    assert poly is not None and poly.units == "N"
    a, w = allocation(design).matrix, design.rotor.max_speed_rad_s ** 2
    for d in DIRECTIONS:
        expected = lp_support(a[:3], a[3:], np.zeros(3), w, d)
        assert np.max(poly.vertices @ d) == pytest.approx(expected, rel=1e-7, abs=1e-7)
    assert poly.contains(np.zeros(3), tol=1e-7)  # all rotors off


@pytest.mark.parametrize("design", [PROTO, DODECA, OFFSET, tilted(10, spin_q1=1),
                                    q1_design(12, 3)],
                         ids=["prototype", "dodeca", "cog-offset", "deca", "q1-12"])
def test_torque_set_at_hover_support_matches_lp(design) -> None:
    poly = torque_set_at_hover(design)
    assert poly is not None and poly.units == "N·m"
    a, w, h = allocation(design).matrix, design.rotor.max_speed_rad_s ** 2, hover_wrench(design)
    for d in DIRECTIONS:
        expected = lp_support(a[3:], a[:3], h[:3], w, d)
        assert np.max(poly.vertices @ d) == pytest.approx(expected, rel=1e-7, abs=1e-7)
    assert poly.contains(h[3:], tol=1e-7)  # the hover torque itself is available


@pytest.mark.parametrize("name", ["hexa-x", "quad-x"])
def test_sections_need_full_actuation(name: str) -> None:
    ws = wrench_set(load(name))
    assert ws.force_set_at_zero_torque is None and ws.torque_set_at_hover is None
    assert "not fully actuated" in ws.force_set_at_zero_torque_note
    assert "Fx" in ws.torque_set_at_hover_note


# ------------------------------------------------------------- symmetry, JSON


@settings(max_examples=25, deadline=None)
@given(n=st.sampled_from([6, 8, 10, 12]), tilt=st.floats(5.0, 60.0),
       alpha_sign=st.sampled_from([1, -1]), spin_q1=st.sampled_from([1, -1]),
       mass=st.floats(1.0, 6.0))
def test_mirror_symmetric_designs_give_mirror_symmetric_wrench_sets(
        n: int, tilt: float, alpha_sign: int, spin_q1: int, mass: float) -> None:
    design = with_body(tilted(n, tilt_deg=tilt, alpha_sign=alpha_sign, spin_q1=spin_q1),
                       mass_kg=mass)
    ws = wrench_set(design)
    flip_f = np.array([1.0, -1.0, 1.0])  # y → −y
    flip_t = np.array([-1.0, 1.0, -1.0])  # torques are pseudo-vectors
    scale = float(np.abs(ws.force_projection.vertices).max())
    v = ws.force_projection.vertices / scale
    assert same_rows(v, v * flip_f, 1e-9)
    zero = ws.force_set_at_zero_torque
    assert zero is not None
    assert same_rows(zero.vertices / scale, zero.vertices * flip_f / scale, 1e-7)
    if ws.torque_set_at_hover is not None:
        t = ws.torque_set_at_hover.vertices
        ts = float(np.abs(t).max())
        assert same_rows(t / ts, t * flip_t / ts, 1e-7)
    if ws.hover.in_attainable_set:
        for axis in ("Fy", "tau_x", "tau_z"):
            assert ws.hover.margin(axis, 1) == pytest.approx(ws.hover.margin(axis, -1),
                                                             rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("name", ["prototype", "hexa-x", "fa-hex-alpha-neg-cw"])
def test_to_json_is_plain_json(name: str) -> None:
    ws = wrench_set(load(name))
    doc = json.loads(json.dumps(ws.to_json(), allow_nan=False))
    assert set(doc) >= {"force_projection", "force_set_at_zero_torque", "torque_set_at_hover",
                        "hover", "squared_speed_max_rad2_s2"}
    fp = doc["force_projection"]
    assert len(fp["normals"]) == len(fp["offsets"])
    assert doc["hover"]["margins"]["tau_z"]["units"] == "N·m"
    assert doc["hover"]["feasible"] is True
