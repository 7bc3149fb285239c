"""One ``studio sitl`` frame, compiled (numba): the arithmetic of the bridge's reference step.

:func:`frame_step` does what the bridge's Python reference path does for one servo packet
— PWM → speed commands, the held arm's reaction, RK4 sub-steps with ground contact, the
mean acceleration — and writes the 16 numbers of the state line (gyro, specific force,
position, velocity in FRD/NED, quaternion) so the Python side only formats text. It uses
:mod:`studio.dynamics.kernel` (the plant's own compiled arithmetic). Tests compare it with
the reference path to round-off. ``limits`` is the plant's rotor table
(:attr:`studio.dynamics.PlantParams.rotor_table`): a reversible rotor with reverse
coefficients of its own pushes with its reverse column while it spins backwards, in the
rotor wrench of the RK4 stages and of the ground contact alike.

Argument bundle ``A`` of the arm (zeros and ``has_arm = False`` without one)::

    has_arm (bool), arm_mass (float, kg), arm_com (3,) m, arm_inertia_origin (3, 3),
    arm_mass_matrix (6, 6), coupled (6, 6) = (I + K·M_a)⁻¹, k_mat (6, 6) = diag(1/m, J⁻¹)
"""

from __future__ import annotations

import math

import numpy as np

from studio.dynamics import kernel as dk
from studio.numba_cache import njit

N = dk.N_BODY


@njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def arm_reaction(x: np.ndarray, omega_cmd: np.ndarray, out: np.ndarray, arm_mass: float,
                 arm_com: np.ndarray, arm_inertia: np.ndarray, arm_mm: np.ndarray,
                 coupled: np.ndarray, k_mat: np.ndarray, mass: float, gravity: float,
                 inertia: np.ndarray, inertia_inv: np.ndarray, cog: np.ndarray,
                 alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray, tau: float,
                 limits: np.ndarray, rotor_inertia: float) -> None:
    """``out`` (6,) = [F inertial, τ body] of the held arm (``PhysicsBridge.arm_reaction``)."""
    r = np.empty((3, 3))
    dk.quat_to_matrix(x[6], x[7], x[8], x[9], r)  # the state's (normalised) quaternion
    gb = np.empty(3)
    for k in range(3):
        gb[k] = -gravity * r[2, k]
    w = x[10:13].copy()
    tmp = np.empty(3)
    wc = np.empty(3)
    _cross(w, arm_com, tmp)
    _cross(w, tmp, wc)
    iw = arm_inertia @ w
    wiw = np.empty(3)
    _cross(w, iw, wiw)
    cg = np.empty(3)
    _cross(arm_com, gb, cg)
    d0 = np.empty(6)
    for k in range(3):
        d0[k] = -arm_mass * (wc[k] - gb[k])
        d0[3 + k] = -(wiw[k] - arm_mass * cg[k])
    dx = np.empty(x.shape[0])
    zero = np.zeros(6)
    dk.derivative(x, omega_cmd, zero, dx, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
                  spin, tau, limits, rotor_inertia)
    acc0 = np.empty(6)
    for k in range(3):
        acc0[k] = r[0, k] * dx[3] + r[1, k] * dx[4] + r[2, k] * dx[5]
        acc0[3 + k] = dx[10 + k]
    acc = coupled @ (acc0 + k_mat @ d0)
    react = d0 - arm_mm @ acc
    for k in range(3):
        out[k] = r[k, 0] * react[0] + r[k, 1] * react[1] + r[k, 2] * react[2]
        out[3 + k] = react[3 + k]


@njit(cache=True)
def _ground(x: np.ndarray, before: np.ndarray, dist: np.ndarray, mass: float, gravity: float,
            alloc: np.ndarray, limits: np.ndarray) -> None:
    """Ground contact in place (``PhysicsBridge._ground``)."""
    if x[2] > 0.0:
        return
    x[2] = 0.0
    w = np.empty(6)
    dk.rotor_wrench(x, alloc, limits, w)
    r = np.empty((3, 3))
    dk.quat_to_matrix(x[6], x[7], x[8], x[9], r)
    lift = r[2, 0] * w[0] + r[2, 1] * w[1] + r[2, 2] * w[2] + dist[2] - gravity * mass
    if lift > 0.0:
        if x[5] < 0.0:
            x[5] = 0.0
        return
    if before[2] <= 0.0:
        x[0] = before[0]
        x[1] = before[1]
    for k in range(3, 6):
        x[k] = 0.0
    for k in range(10, 13):
        x[k] = 0.0
    if before[2] > 0.0:
        q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    else:
        q0, q1, q2, q3 = before[6], before[7], before[8], before[9]
    yaw = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    x[6] = math.cos(yaw / 2.0)
    x[7] = 0.0
    x[8] = 0.0
    x[9] = math.sin(yaw / 2.0)


@njit(cache=True)
def frame_step(x: np.ndarray, pwm: np.ndarray, channels: np.ndarray, pwm_offset: np.ndarray,
               pwm_span: np.ndarray, dt: float, max_substep: float, dist: np.ndarray,
               accel_world: np.ndarray, reply: np.ndarray,
               has_arm: bool, arm_mass: float, arm_com: np.ndarray, arm_inertia: np.ndarray,
               arm_mm: np.ndarray, coupled: np.ndarray, k_mat: np.ndarray,
               expo: float, volt_scale: float, lift_ref: float, omega_ref: np.ndarray,
               mass: float, gravity: float, inertia: np.ndarray, inertia_inv: np.ndarray,
               cog: np.ndarray, alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray,
               tau: float, limits: np.ndarray, rotor_inertia: float) -> bool:
    """Step ``x`` in place over one frame; fill ``dist`` (6,), ``accel_world`` (3,) and
    ``reply`` (16,). Returns False (``x`` untouched) when the state became non-finite.

    The motor command c of each one-way rotor's PWM becomes the thrust fraction
    ``((1 − e)·x + e·x²)/lift_ref`` of ``b_i·omega_ref[i]²`` with ``x = c·volt_scale`` (the
    pack voltage over MOT_BAT_VOLT_MAX; e = 0, scale 1, lift 1 without voltage compensation:
    the fraction is c), and the speed command ``omega_ref[i]·√fraction``; a reversible
    rotor's signed fraction (−1..1) is thrust-linear. ``limits`` is the plant's saturation."""
    n = alloc.shape[1]
    cmd = np.empty(n)
    for i in range(n):
        f = (pwm[channels[i]] - pwm_offset[i]) / pwm_span[i]
        if limits[0, i] < 0.0:  # a reversible rotor: −1 ≤ f ≤ 1, thrust-linear
            f = -1.0 if f < -1.0 else (1.0 if f > 1.0 else f)
            cmd[i] = omega_ref[i] * math.sqrt(f) if f >= 0.0 else -omega_ref[i] * math.sqrt(-f)
        else:
            f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
            duty = f * volt_scale
            cmd[i] = omega_ref[i] * math.sqrt(((1.0 - expo) * duty + expo * duty * duty)
                                              / lift_ref)
    if has_arm:
        arm_reaction(x, cmd, dist, arm_mass, arm_com, arm_inertia, arm_mm, coupled, k_mat,
                     mass, gravity, inertia, inertia_inv, cog, alloc, axes, spin, tau,
                     limits, rotor_inertia)
    steps = max(1, math.ceil(dt / max_substep - 1e-9))
    h = dt / steps
    cur = x.copy()
    nxt = np.empty_like(x)
    for _ in range(steps):
        dk.rk4_step(cur, cmd, dist, h, nxt, mass, gravity, inertia, inertia_inv, cog, alloc,
                    axes, spin, tau, limits, rotor_inertia)
        _ground(nxt, cur, dist, mass, gravity, alloc, limits)
        cur, nxt = nxt, cur
    for v in cur:
        if not math.isfinite(v):
            return False
    for k in range(3):
        accel_world[k] = (cur[3 + k] - x[3 + k]) / dt
    x[:] = cur
    r = np.empty((3, 3))
    dk.quat_to_matrix(x[6], x[7], x[8], x[9], r)
    az = accel_world[2] + gravity
    for k in range(3):
        spec = r[0, k] * accel_world[0] + r[1, k] * accel_world[1] + r[2, k] * az
        sign = 1.0 if k == 0 else -1.0
        reply[k] = sign * x[10 + k] + 0.0
        reply[3 + k] = sign * spec + 0.0
        reply[6 + k] = sign * x[k] + 0.0
        reply[9 + k] = sign * x[3 + k] + 0.0
    reply[12] = x[6] + 0.0
    reply[13] = x[7] + 0.0
    reply[14] = -x[8] + 0.0
    reply[15] = -x[9] + 0.0
    return True
