"""Compiled (numba) kernels of the plant: the exact arithmetic of :mod:`studio.dynamics.plant`.

Every function here works on flat float64 arrays so the hot simulation loop
(:mod:`studio.simulate`) runs without Python overhead. The order of operations
is the contract the FMU's C implementation mirrors; it is documented in
:mod:`studio.dynamics.plant` and must not change silently.

Argument bundle ``P`` of every kernel (built by ``PlantParams.kernel_args``), in order::

    mass (float, kg), gravity (float, m/s²), inertia (3, 3), inertia_inv (3, 3),
    cog (3,) m, alloc (6, n), axes (n, 3), spin (n,) float, tau (float, s),
    limits (2, n) rad/s, rotor_inertia (float, kg·m²)

``limits[0]`` is each rotor's lowest speed (0 for a one-way rotor, −ω_max,i for a
reversible one), ``limits[1]`` its ω_max,i. Rotor speeds are signed; the squared speed on
which A acts is Ω·|Ω| (= Ω² for the one-way rotors). When some reversible rotor has reverse
coefficients of its own (``reverse_thrust_coeff``/``reverse_drag_coeff``), ``limits`` is
(8, n): rows 2–7 are each rotor's reverse column A_r,i (the wrench per unit of negative
Ω·|Ω|: thrust b_r, drag d_r), used while Ω_i < 0; without them it is (2, n) and nothing
else changes.
"""

from __future__ import annotations

import math

import numpy as np

from studio.numba_cache import njit

N_BODY = 13
"""Length of the rigid-body part of the state: pos(3), vel(3), quat(4), rates(3)."""


@njit(cache=True)
def quat_to_matrix(qw: float, qx: float, qy: float, qz: float, r: np.ndarray) -> None:
    """Write the body→inertial rotation of the unit quaternion (w, x, y, z) into ``r`` (3, 3)."""
    r[0, 0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    r[0, 1] = 2.0 * (qx * qy - qw * qz)
    r[0, 2] = 2.0 * (qx * qz + qw * qy)
    r[1, 0] = 2.0 * (qx * qy + qw * qz)
    r[1, 1] = 1.0 - 2.0 * (qx * qx + qz * qz)
    r[1, 2] = 2.0 * (qy * qz - qw * qx)
    r[2, 0] = 2.0 * (qx * qz - qw * qy)
    r[2, 1] = 2.0 * (qy * qz + qw * qx)
    r[2, 2] = 1.0 - 2.0 * (qx * qx + qy * qy)


@njit(cache=True)
def rotor_wrench(x: np.ndarray, alloc: np.ndarray, limits: np.ndarray, out: np.ndarray) -> None:
    """``out[0:6] = A · (Ω∘Ω)`` with Ω = x[13:13+n] (body frame, N and N·m); a reversible rotor
    (``limits[0, i] < 0``) contributes its signed square Ω·|Ω|, times its reverse column
    ``limits[2:8, i]`` while Ω_i < 0 when ``limits`` carries reverse columns."""
    n = alloc.shape[1]
    reverse = limits.shape[0] > 2
    for k in range(6):
        out[k] = 0.0
    for i in range(n):
        w = x[N_BODY + i]
        s = w * abs(w) if limits[0, i] < 0.0 else w * w
        if reverse and s < 0.0:
            for k in range(6):
                out[k] += limits[2 + k, i] * s
        else:
            for k in range(6):
                out[k] += alloc[k, i] * s


@njit(cache=True)
def gyro_torque(x: np.ndarray, axes: np.ndarray, spin: np.ndarray, rotor_inertia: float,
                out: np.ndarray) -> None:
    """Gyroscopic torque on the body, ``out[0:3] = −ω × h`` (N·m, body frame).

    ``h = J_r · Σ_i (−q_i·Ω_i)·z_i`` is the rotors' angular momentum: a propeller with
    q_i = −1 (CCW seen from above) spins about +z_i.
    """
    n = axes.shape[0]
    hx = 0.0
    hy = 0.0
    hz = 0.0
    for i in range(n):
        c = -spin[i] * x[N_BODY + i] * rotor_inertia
        hx += c * axes[i, 0]
        hy += c * axes[i, 1]
        hz += c * axes[i, 2]
    p = x[10]
    q = x[11]
    r = x[12]
    out[0] = -(q * hz - r * hy)
    out[1] = -(r * hx - p * hz)
    out[2] = -(p * hy - q * hx)


@njit(cache=True)
def derivative(x: np.ndarray, omega_cmd: np.ndarray, dist: np.ndarray, dx: np.ndarray,
               mass: float, gravity: float, inertia: np.ndarray, inertia_inv: np.ndarray,
               cog: np.ndarray, alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray,
               tau: float, limits: np.ndarray, rotor_inertia: float) -> None:
    """Write ẋ into ``dx`` (see :func:`studio.dynamics.plant.derivative` for the equations)."""
    n = alloc.shape[1]
    # 1. rotor lag toward the command clamped to [lowest, ω_max] (lowest 0 or −ω_max)
    for i in range(n):
        c = omega_cmd[i]
        if c < limits[0, i]:
            c = limits[0, i]
        elif c > limits[1, i]:
            c = limits[1, i]
        dx[N_BODY + i] = (c - x[N_BODY + i]) / tau
    # 2. rotor wrench A·(Ω∘Ω), body frame
    w = np.empty(6)
    rotor_wrench(x, alloc, limits, w)
    # 3. attitude: R from the normalised quaternion
    qw = x[6]
    qx = x[7]
    qy = x[8]
    qz = x[9]
    qn = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    r = np.empty((3, 3))
    quat_to_matrix(qw / qn, qx / qn, qy / qn, qz / qn, r)
    # 4. gravity (inertial) and its torque about the body origin: P_C × Rᵀ F_g
    fgz = -mass * gravity
    gbx = r[2, 0] * fgz
    gby = r[2, 1] * fgz
    gbz = r[2, 2] * fgz
    tgx = cog[1] * gbz - cog[2] * gby
    tgy = cog[2] * gbx - cog[0] * gbz
    tgz = cog[0] * gby - cog[1] * gbx
    # 5. gyroscopic torque −ω × h
    tg = np.empty(3)
    gyro_torque(x, axes, spin, rotor_inertia, tg)
    # 6. translational: v̇ = (F_g + R·F_u + F_w) / m   (F_w inertial)
    for k in range(3):
        f = r[k, 0] * w[0] + r[k, 1] * w[1] + r[k, 2] * w[2] + dist[k]
        if k == 2:
            f += fgz
        dx[k] = x[3 + k]
        dx[3 + k] = f / mass
    # 7. rotational: ω̇ = J⁻¹(−ω × Jω + τ_u + τ_g + τ_o + τ_w)   (τ_w body)
    p = x[10]
    q = x[11]
    rr = x[12]
    jwx = inertia[0, 0] * p + inertia[0, 1] * q + inertia[0, 2] * rr
    jwy = inertia[1, 0] * p + inertia[1, 1] * q + inertia[1, 2] * rr
    jwz = inertia[2, 0] * p + inertia[2, 1] * q + inertia[2, 2] * rr
    mx = -(q * jwz - rr * jwy) + w[3] + tgx + tg[0] + dist[3]
    my = -(rr * jwx - p * jwz) + w[4] + tgy + tg[1] + dist[4]
    mz = -(p * jwy - q * jwx) + w[5] + tgz + tg[2] + dist[5]
    for k in range(3):
        dx[10 + k] = inertia_inv[k, 0] * mx + inertia_inv[k, 1] * my + inertia_inv[k, 2] * mz
    # 8. quaternion kinematics q̇ = ½ q ⊗ (0, ω)   (raw state quaternion)
    dx[6] = 0.5 * (-qx * p - qy * q - qz * rr)
    dx[7] = 0.5 * (qw * p + qy * rr - qz * q)
    dx[8] = 0.5 * (qw * q + qz * p - qx * rr)
    dx[9] = 0.5 * (qw * rr + qx * q - qy * p)


@njit(cache=True)
def rk4_step(x: np.ndarray, omega_cmd: np.ndarray, dist: np.ndarray, dt: float, out: np.ndarray,
             mass: float, gravity: float, inertia: np.ndarray, inertia_inv: np.ndarray,
             cog: np.ndarray, alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray,
             tau: float, limits: np.ndarray, rotor_inertia: float) -> None:
    """One classical RK4 step of length ``dt`` with inputs held; result in ``out``.

    After the step the quaternion is renormalised and rotor speeds are clamped to
    [lowest, ω_max] (``limits``). ``out`` may be ``x`` itself.
    """
    m = x.shape[0]
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    xt = np.empty(m)
    derivative(x, omega_cmd, dist, k1, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
               spin, tau, limits, rotor_inertia)
    for j in range(m):
        xt[j] = x[j] + 0.5 * dt * k1[j]
    derivative(xt, omega_cmd, dist, k2, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
               spin, tau, limits, rotor_inertia)
    for j in range(m):
        xt[j] = x[j] + 0.5 * dt * k2[j]
    derivative(xt, omega_cmd, dist, k3, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
               spin, tau, limits, rotor_inertia)
    for j in range(m):
        xt[j] = x[j] + dt * k3[j]
    derivative(xt, omega_cmd, dist, k4, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
               spin, tau, limits, rotor_inertia)
    for j in range(m):
        out[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    qn = math.sqrt(out[6] * out[6] + out[7] * out[7] + out[8] * out[8] + out[9] * out[9])
    for j in range(6, 10):
        out[j] = out[j] / qn
    for j in range(N_BODY, m):
        if out[j] < limits[0, j - N_BODY]:
            out[j] = limits[0, j - N_BODY]
        elif out[j] > limits[1, j - N_BODY]:
            out[j] = limits[1, j - N_BODY]
