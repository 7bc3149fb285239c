"""Eq 6.2's quartic–linear–quartic reference: continuity, boundary values, Table 6.1."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.conventions import euler_zyx_to_matrix
from studio.trajectory import QuarticLinearQuartic, euler_rates_to_body, qlq_pose_reference


def _poly(coeffs, t, der=0):
    """Value (der = 0, 1, 2) of Σ c_k t^k for each row of coeffs."""
    p = np.polynomial.polynomial
    return np.array([p.polyval(t, p.polyder(c, der) if der else c) for c in coeffs])


moves = st.builds(
    lambda eta, dur, a, b: QuarticLinearQuartic(start=np.array(a), end=np.array(b), eta=eta,
                                                duration_s=dur),
    st.floats(0.05, 0.5), st.floats(0.5, 10.0),
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.lists(st.floats(-5, 5), min_size=3, max_size=3))


@settings(max_examples=60, deadline=None)
@given(move=moves)
def test_continuity_of_position_velocity_acceleration(move):
    c = move.coefficients()
    t1 = move.eta * move.duration_s
    t2 = move.duration_s - t1
    scale = 1.0 + np.abs(move.end - move.start).max()
    for der in range(3):
        tol = 1e-9 * scale * (1 + move.duration_s ** -der)
        np.testing.assert_allclose(_poly(c.a, t1, der), _poly(c.b, t1, der), atol=tol)
        np.testing.assert_allclose(_poly(c.b, t2, der), _poly(c.c, t2, der), atol=tol)
    # boundary conditions at 0 and T
    np.testing.assert_allclose(_poly(c.a, 0.0), move.start, atol=1e-12 * scale)
    np.testing.assert_allclose(_poly(c.c, move.duration_s), move.end, atol=1e-9 * scale)
    for der in (1, 2):
        np.testing.assert_allclose(_poly(c.a, 0.0, der), 0.0, atol=1e-12)
        np.testing.assert_allclose(_poly(c.c, move.duration_s, der), 0.0,
                                   atol=1e-9 * scale * move.duration_s ** -der)


@settings(max_examples=40, deadline=None)
@given(move=moves)
def test_evaluate_matches_coefficients_and_is_continuous(move):
    c = move.coefficients()
    t_end = move.duration_s
    t = np.linspace(0.0, t_end, 41)
    p, vel, _ = move.evaluate(t)
    t1 = move.eta * t_end
    for k, tk in enumerate(t):
        seg = c.a if tk < t1 else (c.c if tk >= t_end - t1 else c.b)
        if tk >= t_end:
            continue
        np.testing.assert_allclose(p[k], _poly(seg, tk), atol=1e-8 * (1 + t_end**4))
        np.testing.assert_allclose(vel[k], _poly(seg, tk, 1), atol=1e-8 * (1 + t_end**3))
    # numerical continuity across the joints: one-sided samples 2h apart differ by at most
    # 2h times the next derivative's bound (speed v, acceleration 3v/(2t₁), jerk 6v/t₁²)
    h = 1e-7 * t_end
    v = np.abs(move.cruise_speed).max()
    bounds = (v, 1.5 * v / t1, 6.0 * v / t1**2)
    for tj in (t1, t_end - t1, t_end):
        lo = move.evaluate([tj - h])
        hi = move.evaluate([tj + h])
        for der, (x0, x1) in enumerate(zip(lo, hi, strict=True)):
            jump = np.abs(x1 - x0).max()
            assert jump <= 2.0 * h * bounds[der] * 1.01 + 1e-12, (der, tj, jump)
    p_after, v_after, a_after = move.evaluate([t_end + 1.0])
    np.testing.assert_allclose(p_after[0], move.end)
    assert not v_after.any() and not a_after.any()


@pytest.mark.parametrize("eta", [0.5, 0.3, 0.1])
def test_coefficients_match_table_6_1(eta):
    """Table 6.1's printed formulas (where legible) agree with the re-derivation."""
    x0, xf, t_end = 0.3, 1.7, 3.0
    c = QuarticLinearQuartic(start=[x0], end=[xf], eta=eta, duration_s=t_end).coefficients()
    d = xf - x0
    a3 = -d / (t_end**3 * eta**2 * (eta - 1))
    a4 = d / (2 * t_end**4 * eta**3 * (eta - 1))
    b0 = ((eta - 2) * x0 + eta * xf) / (2 * (eta - 1))
    b1 = -d / (t_end * (eta - 1))
    c0 = -((1 - 2 * eta) * x0 + ((2 * eta - 1) + 2 * (eta - 1) * eta**3) * xf) / (
        2 * eta**3 * (1 - eta))
    c1 = (3 * eta - 2) * d / (t_end * eta**3 * (1 - eta))
    c2 = 3 * d / (t_end**2 * eta**3)
    c3 = -(eta - 2) * d / (t_end**3 * eta**3 * (eta - 1))
    c4 = -d / (2 * t_end**4 * eta**3 * (eta - 1))
    np.testing.assert_allclose(c.a[0], [x0, 0, 0, a3, a4], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c.b[0], [b0, b1], rtol=1e-12)
    np.testing.assert_allclose(c.c[0], [c0, c1, c2, c3, c4], rtol=1e-10)


def test_seed_63_values():
    ref = qlq_pose_reference(np.array([0.0, 1.5, 3.0, 5.0]), np.zeros(6),
                             [0.25, 0.5, 1, 0.1, 0.05, 0.7], eta=0.5, duration_s=3.0)
    np.testing.assert_allclose(ref.position[1], [0.125, 0.25, 0.5])  # half way at T/2
    np.testing.assert_allclose(ref.euler[3], [0.1, 0.05, 0.7])
    np.testing.assert_allclose(ref.velocity[[0, 3]], 0.0)


@pytest.mark.parametrize("bad", [0.0, 0.6, -0.1])
def test_bad_eta_is_refused(bad):
    with pytest.raises(ValueError, match="eta"):
        QuarticLinearQuartic(start=[0.0], end=[1.0], eta=bad, duration_s=1.0)


def test_euler_rates_to_body_matches_rotation_derivative():
    t = np.linspace(0.0, 2.0, 2001)
    euler = np.stack([0.3 * np.sin(t), 0.2 * np.cos(1.3 * t), 0.5 * t**2], axis=1)
    rates = np.stack([0.3 * np.cos(t), -0.26 * np.sin(1.3 * t), t], axis=1)
    accels = np.stack([-0.3 * np.sin(t), -0.338 * np.cos(1.3 * t), np.ones_like(t)], axis=1)
    w, wd = euler_rates_to_body(euler, rates, accels)
    h = t[1] - t[0]
    for k in (300, 1000, 1700):
        r0 = euler_zyx_to_matrix(*euler[k - 1])
        r1 = euler_zyx_to_matrix(*euler[k + 1])
        rdot = (r1 - r0) / (2 * h)
        skew = euler_zyx_to_matrix(*euler[k]).T @ rdot
        np.testing.assert_allclose([skew[2, 1], skew[0, 2], skew[1, 0]], w[k], atol=1e-5)
        np.testing.assert_allclose((w[k + 1] - w[k - 1]) / (2 * h), wd[k], atol=1e-4)
