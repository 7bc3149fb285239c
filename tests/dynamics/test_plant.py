"""The plant against closed-form physics (hover, free fall, torque, lag, gyroscope)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.allocation import allocation
from studio.conventions import GRAVITY_M_S2, euler_zyx_to_matrix, quat_wxyz_to_matrix
from studio.design import load, with_changes
from studio.dynamics import (
    QUAT,
    RATES,
    ROTORS_START,
    PlantParams,
    body_wrench,
    derivative,
    euler_zyx,
    gyro_torque,
    hover_speeds,
    initial_state,
    rk4_step,
)
from studio.geometry import rotor_geometry


def _run(params, x, cmd, dist, steps, dt=1e-3):
    for _ in range(steps):
        x = rk4_step(params, x, cmd, dist, dt)
    return x


@pytest.mark.parametrize("preset", ["prototype", "hexa-x"])
def test_hover_with_exact_speeds_stays_put_for_10_s(preset):
    design = load(preset)
    params = PlantParams.from_design(design)
    h = hover_speeds(design)
    x0 = initial_state(params, rotor_speeds_rad_s=h)
    x = _run(params, x0, h, np.zeros(6), 10_000)
    assert np.max(np.abs(x[0:3])) < 1e-9
    assert np.max(np.abs(x[ROTORS_START:] - h)) < 1e-9


def test_hover_speeds_include_cog_torque():
    design = load("prototype")
    cog = np.array([0.03, -0.02, 0.01])
    params = PlantParams.from_design(design, cog_offset_m=cog)
    h = hover_speeds(design, cog_offset_m=cog)
    x = initial_state(params, rotor_speeds_rad_s=h)
    dx = derivative(params, x, h)
    assert np.max(np.abs(dx)) < 1e-10
    # without the compensation the same offset tips the body
    h0 = hover_speeds(design)
    x0 = initial_state(params, rotor_speeds_rad_s=h0)
    assert np.max(np.abs(derivative(params, x0, h0)[RATES])) > 1.0


def test_free_fall_matches_half_g_t_squared():
    params = PlantParams.from_design(load("prototype"))
    x = initial_state(params, velocity_m_s=(0.5, -0.2, 1.0))
    t = 2.0
    x = _run(params, x, np.zeros(6), np.zeros(6), 2000)
    assert x[0] == pytest.approx(0.5 * t, abs=1e-12)
    assert x[1] == pytest.approx(-0.2 * t, abs=1e-12)
    assert x[2] == pytest.approx(1.0 * t - 0.5 * GRAVITY_M_S2 * t * t, abs=1e-9)
    assert x[5] == pytest.approx(1.0 - GRAVITY_M_S2 * t, abs=1e-9)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_pure_body_torque_gives_rate_from_inertia(axis):
    design = load("prototype")
    params = PlantParams.from_design(design, gravity_m_s2=0.0)
    torque = 0.3
    dist = np.zeros(6)
    dist[3 + axis] = torque
    x = _run(params, initial_state(params), np.zeros(6), dist, 500)
    j = np.asarray(design.body.inertia_kg_m2)[axis, axis]
    expected = np.zeros(3)
    expected[axis] = torque * 0.5 / j
    np.testing.assert_allclose(x[RATES], expected, atol=1e-12)
    # the attitude turned by ½·(τ/J)·t² about that axis
    angle = 0.5 * torque / j * 0.25
    q = x[QUAT]
    assert 2 * np.arctan2(np.linalg.norm(q[1:]), q[0]) == pytest.approx(angle, rel=1e-9)


def test_disturbance_force_is_inertial():
    params = PlantParams.from_design(load("prototype"), gravity_m_s2=0.0)
    x = initial_state(params, euler_rad=(0.3, -0.2, 1.0))
    dx = derivative(params, x, np.zeros(6), [1.0, 2.0, 3.0, 0, 0, 0])
    np.testing.assert_allclose(dx[3:6], np.array([1.0, 2.0, 3.0]) / params.mass_kg, atol=1e-14)


def test_rotor_lag_and_command_saturation():
    design = load("prototype")
    params = PlantParams.from_design(design, gravity_m_s2=0.0)
    tau = design.rotor.time_constant_s
    cmd = np.array([300.0, 1000.0, -50.0, 750.0, 0.0, 400.0])
    x = initial_state(params, rotor_speeds_rad_s=[0, 0, 100, 0, 100, 400])
    peak = 0.0
    for _ in range(100):
        x = rk4_step(params, x, cmd, None, 1e-3)
        peak = max(peak, x[ROTORS_START + 1])
    t = 0.1
    lag = np.exp(-t / tau)
    omega = x[ROTORS_START:]
    assert omega[0] == pytest.approx(300 * (1 - lag), rel=1e-8)
    assert omega[1] == pytest.approx(750 * (1 - lag), rel=1e-8)  # command clamped to ω_max
    assert omega[2] == pytest.approx(100 * lag, rel=1e-8)  # negative command clamped to 0
    assert omega[4] == pytest.approx(100 * lag, rel=1e-8)
    assert omega[5] == pytest.approx(400.0, rel=1e-12)
    assert peak <= 750.0
    assert np.all(omega >= 0.0)


def test_body_wrench_is_allocation_times_squared_speeds():
    design = load("prototype")
    params = PlantParams.from_design(design)
    w = np.array([100.0, 200, 300, 400, 500, 600])
    x = initial_state(params, rotor_speeds_rad_s=w)
    np.testing.assert_allclose(body_wrench(params, x), allocation(design).matrix @ w**2, rtol=1e-14)


def _reference_derivative(design, params, x, cmd, dist):
    """Eq 2.30–2.32 written out independently with numpy (physical gyroscopic sign)."""
    geo = rotor_geometry(design)
    a = allocation(design).matrix
    omega = np.clip(x[ROTORS_START:], 0, None)
    q = x[QUAT] / np.linalg.norm(x[QUAT])
    r = quat_wxyz_to_matrix(q)
    w = x[RATES]
    wrench = a @ omega**2
    fg = np.array([0, 0, -params.mass_kg * params.gravity_m_s2])
    j = params.inertia_kg_m2
    h = sum(params.rotor_inertia_kg_m2 * (-geo.spin[i]) * omega[i] * geo.axes[i]
            for i in range(len(omega)))
    torque = (-np.cross(w, j @ w) + wrench[3:] + np.cross(params.cog_offset_m, r.T @ fg)
              - np.cross(w, h) + dist[3:])
    qw, qx, qy, qz = x[QUAT]
    p, qq, rr = w
    qdot = 0.5 * np.array([-qx * p - qy * qq - qz * rr, qw * p + qy * rr - qz * qq,
                           qw * qq + qz * p - qx * rr, qw * rr + qx * qq - qy * p])
    return np.concatenate([
        x[3:6], (fg + r @ wrench[:3] + dist[:3]) / params.mass_kg, qdot,
        np.linalg.solve(j, torque),
        (np.clip(cmd, 0, params.max_speed_rad_s) - x[ROTORS_START:]) / params.time_constant_s,
    ])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), preset=st.sampled_from(["prototype", "hexa-x", "octa-x"]))
def test_derivative_matches_equations(seed, preset):
    rng = np.random.default_rng(seed)
    design = with_changes(load(preset), "body", cog_offset_m=tuple(rng.uniform(-0.05, 0.05, 3)))
    params = PlantParams.from_design(design)
    n = params.rotor_count
    x = initial_state(params, position_m=rng.normal(size=3), velocity_m_s=rng.normal(size=3),
                      euler_rad=rng.uniform(-1, 1, 3), rates_rad_s=rng.normal(size=3) * 2,
                      rotor_speeds_rad_s=rng.uniform(0, 750, n))
    cmd = rng.uniform(-100, 900, n)
    dist = rng.normal(size=6)
    np.testing.assert_allclose(derivative(params, x, cmd, dist),
                               _reference_derivative(design, params, x, cmd, dist),
                               rtol=1e-10, atol=1e-10)


def test_gyroscopic_torque_sign_from_angular_momentum():
    """CCW rotors (q = −1) spin about +z: h = +J_r·Ω·z; rolling at p > 0 gives τ = −ω × h ∝ +ŷ."""
    design = load("prototype")
    params = PlantParams.from_design(design)
    geo = rotor_geometry(design)
    omega = np.where(geo.spin < 0, 500.0, 0.0)  # only the CCW rotors spin
    x = initial_state(params, rates_rad_s=(0.7, 0.0, 0.0), rotor_speeds_rad_s=omega)
    h = design.rotor.inertia_kg_m2 * 500.0 * geo.axes[geo.spin < 0].sum(axis=0)
    assert h[2] > 0  # CCW propellers: angular momentum up
    tau = gyro_torque(params, x)
    np.testing.assert_allclose(tau, -np.cross([0.7, 0, 0], h), atol=1e-15)
    assert tau[1] > 0


def test_spinning_rotor_precesses_about_torque_cross_momentum():
    """A body carrying angular momentum H·ẑ under a body torque τ·x̂ precesses about +y.

    Linearised Euler equations J·ω̇ = τ − ω × H give, from rest, ν = H/J,
    ω_y = (τ/H)(1 − cos νt) (mean precession τ/H about +y) and ω_x = (τ/H)·sin νt.
    """
    rotor_inertia, speed, torque, j = 0.01, 1000.0, 0.1, 0.075  # H = 10 kg·m²/s
    params = PlantParams.build(
        mass_kg=1.0, inertia_kg_m2=np.diag([j, j, 0.14]), allocation=np.zeros((6, 1)),
        axes=[[0.0, 0.0, 1.0]], spin=[-1.0], time_constant_s=0.04, max_speed_rad_s=2000.0,
        rotor_inertia_kg_m2=rotor_inertia, gravity_m_s2=0.0)
    x = initial_state(params, rotor_speeds_rad_s=[speed])
    dist = np.array([0, 0, 0, torque, 0, 0])
    h = rotor_inertia * speed
    nu = h / j
    dt = 1e-4
    worst = 0.0
    for k in range(1, 3001):
        x = rk4_step(params, x, [speed], dist, dt)
        t = k * dt
        expected = (torque / h) * np.array([np.sin(nu * t), 1 - np.cos(nu * t), 0.0])
        worst = max(worst, float(np.max(np.abs(x[RATES] - expected))))
    assert worst < 1e-3 * torque / h
    assert euler_zyx(x)[1] > 0  # nose up: the precession is about +y


def test_euler_report_and_unit_quaternion():
    params = PlantParams.from_design(load("prototype"), gravity_m_s2=0.0)
    x = initial_state(params, euler_rad=(0.1, -0.4, 2.0), rates_rad_s=(1.0, -2.0, 3.0))
    x = _run(params, x, np.zeros(6), np.zeros(6), 300)
    assert np.linalg.norm(x[QUAT]) == pytest.approx(1.0, abs=1e-15)
    r = quat_wxyz_to_matrix(x[QUAT])
    np.testing.assert_allclose(euler_zyx_to_matrix(*euler_zyx(x)), r, atol=1e-12)


def test_deterministic():
    design = load("prototype")
    params = PlantParams.from_design(design)
    cmd = hover_speeds(design) * np.array([1.01, 0.99, 1.0, 1.02, 0.98, 1.0])
    x0 = initial_state(params, rotor_speeds_rad_s=hover_speeds(design))
    a = _run(params, x0, cmd, np.ones(6) * 0.1, 300)
    b = _run(params, x0, cmd, np.ones(6) * 0.1, 300)
    assert np.array_equal(a, b)


def test_bad_shapes_are_named():
    params = PlantParams.from_design(load("prototype"))
    with pytest.raises(ValueError, match="omega_cmd must have 6"):
        derivative(params, initial_state(params), np.zeros(4))
