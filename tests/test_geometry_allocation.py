"""Rotor geometry (Table 2.1) and the allocation matrix (Eq 2.26, 3.14)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.allocation import allocation
from studio.conventions import rot_x, rot_y, rot_z
from studio.design import ORIENTATION_CLASSES, load, with_changes
from studio.geometry import rotor_geometry

PROTO = load("prototype")


def test_rotor_one_is_front_right_and_numbering_runs_clockwise() -> None:
    g = rotor_geometry(PROTO)
    p = g.positions_m
    assert p[0, 0] > 0 and p[0, 1] < 0  # front-right (FLU: y left)
    angles = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    assert np.all(np.diff(angles) < 0)  # clockwise seen from above
    assert np.allclose(np.linalg.norm(p, axis=1), 0.7024 / 2)
    assert np.allclose(np.degrees(g.gamma_rad), [-30, -90, -150, -210, -270, -330])


def test_prototype_spin_and_tilt_follow_the_fully_actuated_solution() -> None:
    g = rotor_geometry(PROTO)
    assert list(g.spin) == [-1, 1, -1, 1, -1, 1]  # rotor 1 CCW (q1 = -1)
    assert np.allclose(np.degrees(g.alpha_rad), [90, -90, 90, -90, 90, -90])
    assert np.allclose(g.z_projection, np.cos(np.pi / 6))
    assert np.allclose(g.planar_projection, np.sin(np.pi / 6))
    assert np.allclose(np.linalg.norm(g.axes, axis=1), 1.0)


def _eq_2_26(design) -> np.ndarray:
    """Eq 2.26 typed from the seed, independent of the geometry module (S1 only)."""
    a = design.airframe
    n, b, d, L = a.rotor_count, design.rotor.thrust_coeff, design.rotor.drag_coeff, a.cross_span_m
    i = np.arange(1, n + 1)
    gam = (1 - 2 * i) * np.pi / n
    alt = np.where(i % 2 == 1, 1, -1)
    al = a.alpha_sign * alt * np.pi / 2
    be = np.full(n, np.radians(a.tilt_deg))
    q = alt * a.spin_q1
    sb, cb, sg, cg = np.sin(be), np.cos(be), np.sin(gam), np.cos(gam)
    return np.array([
        b * sb * np.cos(gam + al),
        b * sb * np.sin(gam + al),
        b * cb,
        q * d * sb * np.cos(gam + al) + 0.5 * L * b * cb * sg,
        q * d * sb * np.sin(gam + al) - 0.5 * L * b * cb * cg,
        q * d * cb + 0.5 * L * b * sb * np.sin(al),
    ])


@settings(max_examples=60, deadline=None)
@given(
    n=st.sampled_from([4, 6, 8, 10, 12]),
    tilt=st.floats(0.0, 89.0),
    sa=st.sampled_from([-1, 1]),
    q1=st.sampled_from([-1, 1]),
    span=st.floats(0.2, 2.0),
)
def test_allocation_equals_the_seed_closed_form(n, tilt, sa, q1, span) -> None:
    d = with_changes(PROTO, "airframe", rotor_count=n, tilt_deg=tilt, alpha_sign=sa, spin_q1=q1,
                     cross_span_m=span)
    assert np.allclose(allocation(d).matrix, _eq_2_26(d), rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("cls", ORIENTATION_CLASSES)
def test_every_class_builds_orthonormal_rotor_frames(cls: str) -> None:
    d = with_changes(PROTO, "airframe", orientation_class=cls) if cls != "S1" else PROTO
    r = rotor_geometry(d).rotations
    assert np.allclose(np.einsum("nij,nkj->nik", r, r), np.eye(3))
    assert np.allclose(np.linalg.det(r), 1.0)


def test_class_rotations_follow_table_2_1() -> None:
    g, a, b = -np.pi / 6, np.radians(40.0), np.radians(25.0)
    d = with_changes(PROTO, "airframe", orientation_class="Q3", alpha_deg=[40.0] * 6,
                     beta_deg=[25.0] * 6)
    assert np.allclose(rotor_geometry(d).rotations[0], rot_z(g) @ rot_y(a) @ rot_x(b))
    d = with_changes(d, "airframe", orientation_class="K1")
    assert np.allclose(rotor_geometry(d).rotations[0], rot_z(g) @ rot_x(a))
    d = with_changes(d, "airframe", orientation_class="S2")
    assert np.allclose(rotor_geometry(d).rotations[0], rot_z(g + a) @ rot_x(b))


def test_parallel_hexrotor_has_rank_four_and_no_planar_force() -> None:
    al = allocation(load("hexa-x"))
    assert al.rank == 4 and not al.fully_actuated
    assert np.allclose(al.matrix[:2], 0.0)
    assert al.missing_axes == ("Fx", "Fy")


def test_prototype_is_fully_actuated_and_pinv_inverts() -> None:
    al = allocation(PROTO)
    assert al.fully_actuated and al.missing_axes == ()
    assert np.allclose(al.matrix @ al.pinv, np.eye(6), atol=1e-9)
    assert 1.0 < al.condition_number < 1e3


def test_quad_x_spin_matches_ardupilot_front_right_ccw() -> None:
    g = rotor_geometry(load("quad-x"))
    assert list(g.spin) == [-1, 1, -1, 1]
