"""Seed §4.2 constraint spaces: force polygon, attitude polytope, roll/pitch slices."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from studio.analysis.bases import nrotor_basis
from studio.analysis.hull import polygon_from_halfspaces
from studio.analysis.polytopes import attitude_polytope, attitude_slice, force_polygon
from studio.design import load, with_changes

PROTO = load("prototype")


def tilted(n: int, **airframe: object):
    """A tilted S1 design with n rotors (the prototype's other parameters)."""
    return with_changes(PROTO, "airframe", rotor_count=n, **airframe)


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _same_point_set(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> bool:
    if a.shape != b.shape:
        return False
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return bool(np.all(d.min(axis=1) < tol) and np.all(d.min(axis=0) < tol))


# ----------------------------------------------------------------- force polygon


@pytest.mark.parametrize(("n", "sides"), [(6, 3), (8, 8), (10, 5), (12, 12)])
def test_force_polygon_has_n_sides_if_n_mod_4_is_0_else_n_over_2(n: int, sides: int) -> None:
    poly = force_polygon(tilted(n))
    assert poly is not None
    assert poly.edges == sides == poly.halfspaces.shape[0] == poly.vertices.shape[0]
    assert _signed_area(poly.vertices) > 0  # counter-clockwise
    # half-space i is the edge from vertex i to vertex i+1 and every vertex satisfies all
    lhs = poly.vertices @ poly.halfspaces[:, :2].T + poly.halfspaces[:, 2]
    assert np.all(lhs <= 1e-12)
    k = np.arange(sides)
    assert np.allclose(lhs[k, k], 0) and np.allclose(lhs[(k + 1) % sides, k], 0)
    assert np.allclose(np.linalg.norm(poly.halfspaces[:, :2], axis=1), 1)
    assert poly.axes == ("u1/u3", "u2/u3")


def test_force_polygon_removes_the_repeated_constraints_of_eq_4_8() -> None:
    # Eq 4.9: the six rotor constraints of the hexrotor collapse to three
    poly = force_polygon(PROTO)
    assert poly is not None
    r3, r6 = math.sqrt(3), math.sqrt(6)
    eq49 = np.array([[-1 / (2 * r3), 0.5, -1 / r6], [-1 / (2 * r3), -0.5, -1 / r6],
                     [1 / r3, 0.0, -1 / r6]])
    eq49 /= np.linalg.norm(eq49[:, :2], axis=1, keepdims=True)
    assert _same_point_set(poly.halfspaces, eq49)


def test_hexrotor_force_polygon_power_factors_of_fig_4_1() -> None:
    poly = force_polygon(PROTO)
    assert poly is not None
    assert poly.extent((1, 0)) == pytest.approx(1 / math.sqrt(2))  # c_p = 1/2
    assert poly.extent((0, 1)) == pytest.approx(2 / math.sqrt(6))  # c_p = 2/3
    assert poly.extent((0, -1)) == pytest.approx(2 / math.sqrt(6))
    assert poly.extent((-1, 0)) == pytest.approx(math.sqrt(2))  # c_p = 2
    cp = [poly.extent(d) ** 2 for d in ((1, 0), (0, 1), (-1, 0))]
    assert cp == pytest.approx([0.5, 2 / 3, 2.0])


def test_octocopter_force_polygon_is_symmetric_about_both_axes() -> None:
    poly = force_polygon(tilted(8))
    assert poly is not None
    v = poly.vertices
    assert _same_point_set(v, v * [1, -1]) and _same_point_set(v, v * [-1, 1])
    hexa = force_polygon(PROTO)
    assert hexa is not None and not _same_point_set(hexa.vertices, hexa.vertices * [-1, 1])


@pytest.mark.parametrize("design", [tilted(4), load("hexa-x"), load("quad-x"), load("dodeca-x")],
                         ids=["quad-tilted", "hexa-x", "quad-x", "dodeca-x"])
def test_no_force_polygon_without_independent_planar_force(design) -> None:
    assert force_polygon(design) is None


def test_force_polygon_vertices_make_admissible_speeds() -> None:
    for n in (6, 8, 10, 12):
        e = nrotor_basis(n)
        poly = force_polygon(tilted(n))
        assert poly is not None
        u = np.column_stack([poly.vertices, np.ones(poly.edges)])  # (u1, u2, u3=1)
        speeds = u @ e[:3]  # ω∘ω = Eᵀu′ per vertex
        assert np.all(speeds >= -1e-12)
        assert np.all(np.sum(np.abs(speeds) < 1e-12, axis=1) >= 2)  # two rotors at zero


# ------------------------------------------------------------- attitude polytope


@pytest.mark.parametrize("n", [4, 6, 8, 10, 12])
def test_attitude_polytope_has_n_facets(n: int) -> None:
    poly = attitude_polytope(tilted(n))
    assert len(poly.facets) == n == poly.halfspaces.shape[0]
    v, f = poly.vertices.shape[0], len(poly.facets)
    edges = sum(len(face) for face in poly.facets) // 2
    assert v - edges + f == 2  # Euler: a closed convex surface
    for face, h in zip(poly.facets, poly.halfspaces, strict=True):
        pts = poly.vertices[list(face)]
        assert np.allclose(pts @ h[:3] + h[3], 0, atol=1e-12)
        turn = sum(np.cross(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts)))
        assert turn @ h[:3] > 0  # counter-clockwise seen from outside
    assert poly.contains(np.zeros(3))
    assert np.all(poly.vertices @ poly.normals.T - poly.offsets <= 1e-12)


def test_quadrotor_attitude_polytope_is_a_tetrahedron() -> None:
    poly = attitude_polytope(tilted(4))
    assert poly.vertices.shape == (4, 3)
    assert all(len(face) == 3 for face in poly.facets)


def test_hexrotor_attitude_polytope_is_a_parallelepiped() -> None:
    poly = attitude_polytope(PROTO)
    assert poly.vertices.shape == (8, 3)
    assert all(len(face) == 4 for face in poly.facets)
    n = poly.normals
    assert np.allclose(np.min(n @ n.T, axis=1), -1)  # three pairs of parallel faces


@pytest.mark.parametrize("n", [6, 8, 10, 12])
def test_attitude_faces_are_quadrilaterals(n: int) -> None:
    assert all(len(face) == 4 for face in attitude_polytope(tilted(n)).facets)


# ------------------------------------------------------------- roll/pitch slices


def test_hexrotor_zero_yaw_slice_is_a_symmetric_hexagon() -> None:
    s = attitude_slice(PROTO, 0.0)
    assert s is not None and s.edges == 6
    assert s.extent((1, 0)) == pytest.approx(s.extent((-1, 0)))
    assert s.extent((1, 0)) == pytest.approx(1 / math.sqrt(2))
    assert s.axes == ("u4/u3", "u5/u3")


@pytest.mark.parametrize("yaw", [0.15, -0.15])
def test_hexrotor_slice_at_15_percent_yaw_is_a_deformed_hexagon(yaw: float) -> None:
    s, flat = attitude_slice(PROTO, yaw), attitude_slice(PROTO, 0.0)
    assert s is not None and flat is not None and s.edges == 6
    plus, minus = s.extent((1, 0)), s.extent((-1, 0))
    assert abs(plus - minus) > 0.1  # roll authority depends on the sign of roll
    assert plus == pytest.approx((1 - yaw) / math.sqrt(2))
    assert minus == pytest.approx((1 + yaw) / math.sqrt(2))
    assert not _same_point_set(s.vertices, flat.vertices)


def test_negative_yaw_mirrors_the_positive_yaw_slice_in_roll() -> None:
    pos, neg = attitude_slice(PROTO, 0.15), attitude_slice(PROTO, -0.15)
    assert pos is not None and neg is not None
    assert _same_point_set(pos.vertices, neg.vertices * [-1, 1])


@pytest.mark.parametrize("yaw", [1 / 3, 0.34, 0.5, -0.34, -0.5])
def test_hexrotor_slice_is_a_triangle_from_one_third_yaw(yaw: float) -> None:
    s = attitude_slice(PROTO, yaw)
    assert s is not None and s.edges == 3


def test_max_roll_pitch_directions_at_one_third_yaw() -> None:
    # §4.2.2: at u6/u3 = 1/3 the peak roll/pitch effort points at θ_xy = π/3, π, 5π/3
    s = attitude_slice(PROTO, 1 / 3)
    assert s is not None
    theta = np.sort(np.mod(np.arctan2(s.vertices[:, 1], s.vertices[:, 0]), 2 * np.pi))
    assert theta == pytest.approx([np.pi / 3, np.pi, 5 * np.pi / 3])


@pytest.mark.parametrize("yaw", [1.0, -1.0, 1.5])
def test_slice_is_none_when_empty_or_a_point(yaw: float) -> None:
    assert attitude_slice(PROTO, yaw) is None


def test_slice_rejects_a_non_finite_yaw_ratio() -> None:
    with pytest.raises(ValueError, match="yaw_ratio"):
        attitude_slice(PROTO, float("nan"))


@settings(max_examples=40, deadline=None)
@given(n=st.sampled_from([4, 6, 8, 10, 12]), yaw=st.floats(-0.95, 0.95))
def test_slice_is_the_attitude_polytope_cut_at_the_yaw_ratio(n: int, yaw: float) -> None:
    design = tilted(n)
    poly, s = attitude_polytope(design), attitude_slice(design, yaw)
    assert s is not None
    pts = np.column_stack([s.vertices, np.full(s.edges, yaw)])
    slack = poly.offsets - pts @ poly.normals.T
    assert np.all(slack >= -1e-12)  # inside the polytope ...
    assert np.all(np.sum(slack < 1e-9, axis=1) >= 2)  # ... on two of its faces
    # and the slice is the largest such polygon: its centre's edge distances match
    centre = s.vertices.mean(axis=0)
    for h in s.halfspaces:
        t = -(h[:2] @ centre + h[2])  # distance from the centre to the edge
        probe = np.r_[centre + (t + 1e-6) * h[:2], yaw]
        assert not poly.contains(probe, tol=0.0)


# ----------------------------------------------------------------- mirror symmetry


@settings(max_examples=30, deadline=None)
@given(
    n=st.sampled_from([4, 6, 8, 10, 12]),
    tilt=st.floats(1.0, 80.0),
    alpha_sign=st.sampled_from([1, -1]),
    spin_q1=st.sampled_from([1, -1]),
)
def test_mirror_symmetric_designs_give_mirror_symmetric_constraint_spaces(
        n: int, tilt: float, alpha_sign: int, spin_q1: int) -> None:
    # every S1 alternating design is symmetric about the body x–z plane (rotor i ↔ n+1−i)
    design = tilted(n, tilt_deg=tilt, alpha_sign=alpha_sign, spin_q1=spin_q1)
    poly = force_polygon(design)
    if poly is not None:
        assert _same_point_set(poly.vertices, poly.vertices * [1, -1])
    att = attitude_polytope(design)
    # mirroring y → −y flips roll and yaw effort and keeps pitch
    assert _same_point_set(att.vertices, att.vertices * [-1, 1, -1])


# ------------------------------------------------- the half-plane intersection itself


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), count=st.integers(3, 12), extra=st.integers(0, 6))
def test_polygon_from_halfspaces_matches_scipy_on_random_polygons(
        seed: int, count: int, extra: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(count, 2)) + rng.normal(size=2)
    hull = ConvexHull(pts, qhull_options="Qt")
    eq = hull.equations
    # add duplicates (scaled) and redundant far-away constraints
    dup = eq[rng.integers(0, eq.shape[0], size=extra)] * rng.uniform(0.5, 3.0, size=(extra, 1))
    far = np.column_stack([rng.normal(size=(extra, 2)), -np.full(extra, 50.0)])
    far[:, :2] /= np.linalg.norm(far[:, :2], axis=1, keepdims=True)
    halfspaces = np.vstack([eq, dup, far])[rng.permutation(eq.shape[0] + 2 * extra)]
    poly = polygon_from_halfspaces(halfspaces, axes=("x", "y"))
    assert poly is not None
    ref = pts[hull.vertices]
    assert _same_point_set(poly.vertices, ref, tol=1e-7)
    assert _signed_area(poly.vertices) > 0 and poly.edges == ref.shape[0]


def test_polygon_from_halfspaces_rejects_empty_unbounded_and_point_sets() -> None:
    square = np.array([[1, 0, -1], [-1, 0, -1], [0, 1, -1], [0, -1, -1]], dtype=float)
    assert polygon_from_halfspaces(square, axes=("x", "y")).edges == 4
    empty = np.vstack([square, [[1, 0, 2]]])  # x ≤ −2 with |x| ≤ 1
    assert polygon_from_halfspaces(empty, axes=("x", "y")) is None
    assert polygon_from_halfspaces(square[[0, 2, 3]], axes=("x", "y")) is None  # open to −x
    point = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)
    assert polygon_from_halfspaces(point, axes=("x", "y")) is None
