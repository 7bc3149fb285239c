"""Compiled (numba) controller step: backstepping, FULLY_ACT, cascaded STABILIZE, mixer.

One call computes the rotor speed commands for one control period. Arrays:

- ``x`` plant state (:mod:`studio.dynamics.plant` layout), ``ref`` one reference row
  (:mod:`studio.trajectory.reference` layout), ``known`` (6,) disturbance the controller
  knows (inertial force, body torque) for feed-forward.
- ``cs`` controller state, updated in place (explicit Euler over ``dt``)::

      [0:3] ∫p̃ (m·s)   [3:6] ∫e attitude (rad·s)   [6:9] ∫ rate error (rad)   [9:12] P̂_C (m)

- ``kg`` gains, see :data:`studio.control.controller.GAIN_LAYOUT`. Integrators are
  clamped so that their share of the commanded (angular) acceleration stays within the
  design's ``*_integral_limit_*`` (anti-windup).
- outputs: ``omega_cmd`` (n,) rad/s and ``wrench_cmd`` (6,) body wrench asked of the mixer;
  returns True when the mixer clipped a squared speed to its limits (saturation flag).
"""

from __future__ import annotations

import math

import numpy as np

from studio.dynamics.kernel import gyro_torque, quat_to_matrix
from studio.numba_cache import njit

MODE_BACKSTEPPING = 0
"""Full 6-DOF pose tracking, Eq 5.6–5.8."""
MODE_FULLY_ACT = 1
"""Position and yaw tracking, roll and pitch regulated to zero (§6.5.1)."""
MODE_FULLY_ACT_MANUAL = 2
"""Body forces commanded directly (throttle, forward, lateral), yaw tracked, roll/pitch zero."""
MODE_STABILIZE = 3
"""Cascaded position → attitude → rate control with thrust along body z (4 DOF)."""


REVERSE_ITERATIONS = 8
"""Branch updates of the mixer with reverse columns (:func:`branch_squared_speeds`)."""


@njit(cache=True)
def branch_squared_speeds(pinv: np.ndarray, alloc: np.ndarray, limits: np.ndarray,
                          wrench: np.ndarray) -> np.ndarray:
    """(n,) squared speeds for ``wrench`` with the rotors' reverse columns (``limits`` (8, n),
    :mod:`studio.dynamics.kernel`): from A⁺·w, the minimum-norm solution of the branch (A_r,i
    for the rotors whose s_i < 0), repeated until the signs agree (at most
    :data:`REVERSE_ITERATIONS` times; the last one otherwise, clipped by the caller) — the
    iteration of :func:`studio.reverse.solve_squared_speeds`."""
    n = pinv.shape[0]
    s = pinv @ wrench
    m = np.empty((6, n))
    negative = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        negative[i] = s[i] < 0.0 and limits[0, i] < 0.0
    for _ in range(REVERSE_ITERATIONS):
        for i in range(n):
            for k in range(6):
                m[k, i] = limits[2 + k, i] if negative[i] else alloc[k, i]
        s = np.linalg.pinv(m) @ wrench
        same = True
        for i in range(n):
            now = s[i] < 0.0 and limits[0, i] < 0.0
            if now != negative[i]:
                same = False
            negative[i] = now
        if same:
            break
    return s


@njit(cache=True)
def _clip_speeds(s: np.ndarray, limits: np.ndarray, omega_cmd: np.ndarray) -> bool:
    """``omega_cmd = sign(s)·sqrt(|s|)`` of s clipped to [lo·|lo|, ω_max²]; True if clipped."""
    clipped = False
    for i in range(s.shape[0]):
        top = limits[1, i] * limits[1, i]
        low = limits[0, i] * abs(limits[0, i])
        v = s[i]
        if v < low:
            v = low
            clipped = True
        elif v > top:
            v = top
            clipped = True
        if v >= 0.0:
            omega_cmd[i] = math.sqrt(v)
        else:
            omega_cmd[i] = -math.sqrt(-v)
    return clipped


@njit(cache=True)
def mix(pinv: np.ndarray, wrench: np.ndarray, limits: np.ndarray, omega_cmd: np.ndarray) -> bool:
    """``ω = sign(s)·sqrt(|s|)`` of ``s = clip(A⁺·wrench, lo·|lo|, ω_max²)`` per rotor (the
    speed limits (2, n) of the plant bundle: lo = 0 for a one-way rotor, −ω_max for a
    reversible one); True if any entry was clipped."""
    n = pinv.shape[0]
    s = np.empty(n)
    for i in range(n):
        acc = 0.0
        for k in range(6):
            acc += pinv[i, k] * wrench[k]
        s[i] = acc
    return _clip_speeds(s, limits, omega_cmd)


@njit(cache=True)
def mix_reverse(pinv: np.ndarray, alloc: np.ndarray, wrench: np.ndarray, limits: np.ndarray,
                omega_cmd: np.ndarray) -> bool:
    """:func:`mix` for rotors with reverse columns (``limits`` (8, n)): s is
    :func:`branch_squared_speeds` instead of A⁺·wrench, then clipped the same way."""
    return _clip_speeds(branch_squared_speeds(pinv, alloc, limits, wrench), limits, omega_cmd)


@njit(cache=True)
def _clamp(v: float, lim: float) -> float:
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit(cache=True)
def _attitude_error(qw: float, qx: float, qy: float, qz: float, dw: float, dx: float,
                    dy: float, dz: float, e: np.ndarray, re: np.ndarray) -> None:
    """Rotation vector e of q_e = q⁻¹ ⊗ q_d (body frame) and its matrix R_e = Rᵀ R_d."""
    ew = qw * dw + qx * dx + qy * dy + qz * dz
    ex = qw * dx - qx * dw - qy * dz + qz * dy
    ey = qw * dy + qx * dz - qy * dw - qz * dx
    ez = qw * dz - qx * dy + qy * dx - qz * dw
    if ew < 0.0:
        ew, ex, ey, ez = -ew, -ex, -ey, -ez
    nv = math.sqrt(ex * ex + ey * ey + ez * ez)
    scale = 2.0 * math.atan2(nv, ew) / nv if nv > 1e-12 else 2.0
    e[0] = scale * ex
    e[1] = scale * ey
    e[2] = scale * ez
    quat_to_matrix(ew, ex, ey, ez, re)


@njit(cache=True)
def _matrix_to_quat(r: np.ndarray, q: np.ndarray) -> None:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q[0] = 0.25 * s
        q[1] = (r[2, 1] - r[1, 2]) / s
        q[2] = (r[0, 2] - r[2, 0]) / s
        q[3] = (r[1, 0] - r[0, 1]) / s
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q[0] = (r[2, 1] - r[1, 2]) / s
        q[1] = 0.25 * s
        q[2] = (r[0, 1] + r[1, 0]) / s
        q[3] = (r[0, 2] + r[2, 0]) / s
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q[0] = (r[0, 2] - r[2, 0]) / s
        q[1] = (r[0, 1] + r[1, 0]) / s
        q[2] = 0.25 * s
        q[3] = (r[1, 2] + r[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q[0] = (r[1, 0] - r[0, 1]) / s
        q[1] = (r[0, 2] + r[2, 0]) / s
        q[2] = (r[1, 2] + r[2, 1]) / s
        q[3] = 0.25 * s


@njit(cache=True)
def _yaw_of(dw: float, dx: float, dy: float, dz: float) -> float:
    return math.atan2(2.0 * (dw * dz + dx * dy), 1.0 - 2.0 * (dy * dy + dz * dz))


@njit(cache=True)
def _yaw_rate_of(ref: np.ndarray) -> tuple[float, float]:
    """ψ̇_d and (approximately) ψ̈_d from the reference body rates (T_Θ row 3, Eq A.2.3)."""
    dw, dx, dy, dz = ref[9], ref[10], ref[11], ref[12]
    roll = math.atan2(2.0 * (dw * dx + dy * dz), 1.0 - 2.0 * (dx * dx + dy * dy))
    sp = 2.0 * (dw * dy - dz * dx)
    sp = min(1.0, max(-1.0, sp))
    cp = math.sqrt(1.0 - sp * sp)
    sf, cf = math.sin(roll), math.cos(roll)
    rate = (sf * ref[14] + cf * ref[15]) / max(cp, 1e-6)
    acc = (sf * ref[17] + cf * ref[18]) / max(cp, 1e-6)
    return rate, acc


@njit(cache=True)
def _feedforward_torque(x: np.ndarray, r: np.ndarray, alpha: np.ndarray, mass: float,
                        gravity: float, inertia: np.ndarray, cog: np.ndarray, axes: np.ndarray,
                        spin: np.ndarray, rotor_inertia: float, known: np.ndarray,
                        out: np.ndarray) -> None:
    """τ = J·α + ω × Jω − P̂_C × Rᵀ F_g − τ_o − τ_w (cancels Eq 2.32's torque terms)."""
    p, q, rr = x[10], x[11], x[12]
    jwx = inertia[0, 0] * p + inertia[0, 1] * q + inertia[0, 2] * rr
    jwy = inertia[1, 0] * p + inertia[1, 1] * q + inertia[1, 2] * rr
    jwz = inertia[2, 0] * p + inertia[2, 1] * q + inertia[2, 2] * rr
    fgz = -mass * gravity
    gbx, gby, gbz = r[2, 0] * fgz, r[2, 1] * fgz, r[2, 2] * fgz
    tg = np.empty(3)
    gyro_torque(x, axes, spin, rotor_inertia, tg)
    cw = (q * jwz - rr * jwy, rr * jwx - p * jwz, p * jwy - q * jwx)
    grav = (cog[1] * gbz - cog[2] * gby, cog[2] * gbx - cog[0] * gbz,
            cog[0] * gby - cog[1] * gbx)
    for k in range(3):
        ja = inertia[k, 0] * alpha[0] + inertia[k, 1] * alpha[1] + inertia[k, 2] * alpha[2]
        out[k] = ja + cw[k] - grav[k] - tg[k] - known[3 + k]


@njit(cache=True)
def control_step(mode: int, x: np.ndarray, ref: np.ndarray, known: np.ndarray, cs: np.ndarray,
                 dt: float, kg: np.ndarray, pinv: np.ndarray, cog_model: np.ndarray,
                 omega_cmd: np.ndarray, wrench_cmd: np.ndarray, mass: float, gravity: float,
                 inertia: np.ndarray, inertia_inv: np.ndarray, cog: np.ndarray,
                 alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray, tau: float,
                 limits: np.ndarray, rotor_inertia: float) -> bool:
    """One controller update (module docstring). Plant arguments: the bundle ``P``.

    ``cog_model`` is the controller's P_C when the estimator is off; the plant's own
    ``cog`` (in the bundle) is never read here.
    """
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    qn = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / qn, qx / qn, qy / qn, qz / qn
    r = np.empty((3, 3))
    quat_to_matrix(qw, qx, qy, qz, r)
    lim_p = kg[8]
    lim_a = kg[18]
    adaptive = kg[17] > 0.5
    cogh = np.empty(3)
    for k in range(3):
        cogh[k] = cs[9 + k] if adaptive else cog_model[k]
    mg = mass * gravity
    # ---- translational law → inertial force f (N)
    f = np.empty(3)
    ptil = np.empty(3)
    vtil = np.empty(3)
    for k in range(3):
        ptil[k] = ref[k] - x[k]
        vtil[k] = ref[3 + k] - x[3 + k]
    if mode == MODE_FULLY_ACT_MANUAL:
        for k in range(3):
            f[k] = 0.0
    elif mode == MODE_STABILIZE:
        kp, kd, ki = kg[9], kg[10], kg[11]
        for k in range(3):
            if ki > 0.0:
                cs[k] = _clamp(cs[k] + ptil[k] * dt, lim_p / ki)
            f[k] = mass * (ref[6 + k] + kp * ptil[k] + kd * vtil[k] + ki * cs[k]) - known[k]
    else:
        d1, d2, d3 = kg[0], kg[1], kg[2]
        if kg[3] > 0.5:
            c2, c1, c0 = d1 + d2 + d3, 2.0 + d2 * d1 + d3 * d1 + d3 * d2, d1 + d3 + d3 * d2 * d1
        else:
            c2, c1, c0 = d1 + d2, 1.0 + d2 * d1, 0.0
        for k in range(3):
            if c0 != 0.0:
                cs[k] = _clamp(cs[k] + ptil[k] * dt, lim_p / c0)
            f[k] = mass * (ref[6 + k] + c2 * vtil[k] + c1 * ptil[k] + c0 * cs[k]) - known[k]
    f[2] += mg
    # ---- desired attitude
    dw, dx, dy, dz = ref[9], ref[10], ref[11], ref[12]
    wdx, wdy, wdz = ref[13], ref[14], ref[15]
    adx, ady, adz = ref[16], ref[17], ref[18]
    thrust = 0.0
    if mode != MODE_BACKSTEPPING:
        yaw = _yaw_of(dw, dx, dy, dz)
        yr, ya = _yaw_rate_of(ref)
        wdx, wdy, wdz = 0.0, 0.0, yr
        adx, ady, adz = 0.0, 0.0, ya
        dw, dx, dy, dz = math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)
        if mode == MODE_STABILIZE:
            tilt = math.tan(kg[15])
            fz = max(f[2], 0.1 * mg)
            fh = math.sqrt(f[0] * f[0] + f[1] * f[1])
            if fh > fz * tilt:
                f[0] *= fz * tilt / fh
                f[1] *= fz * tilt / fh
            f[2] = fz
            fn = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
            b3 = (f[0] / fn, f[1] / fn, f[2] / fn)
            c1x, c1y = math.cos(yaw), math.sin(yaw)
            b2x, b2y, b2z = -b3[2] * c1y, b3[2] * c1x, b3[0] * c1y - b3[1] * c1x
            nb2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
            b2x, b2y, b2z = b2x / nb2, b2y / nb2, b2z / nb2
            rd = np.empty((3, 3))
            rd[0, 0] = b2y * b3[2] - b2z * b3[1]
            rd[1, 0] = b2z * b3[0] - b2x * b3[2]
            rd[2, 0] = b2x * b3[1] - b2y * b3[0]
            rd[0, 1], rd[1, 1], rd[2, 1] = b2x, b2y, b2z
            rd[0, 2], rd[1, 2], rd[2, 2] = b3[0], b3[1], b3[2]
            qd = np.empty(4)
            _matrix_to_quat(rd, qd)
            dw, dx, dy, dz = qd[0], qd[1], qd[2], qd[3]
            thrust = f[0] * r[0, 2] + f[1] * r[1, 2] + f[2] * r[2, 2]
    e = np.empty(3)
    re = np.empty((3, 3))
    _attitude_error(qw, qx, qy, qz, dw, dx, dy, dz, e, re)
    p, q, rr = x[10], x[11], x[12]
    alpha = np.empty(3)
    if mode == MODE_STABILIZE:
        # inertial yaw rate expressed in the body frame as rate feed-forward
        kpa, kpr, kir = kg[12], kg[13], kg[14]
        for k in range(3):
            ff = r[2, k] * wdz
            err = kpa * e[k] + ff - x[10 + k]
            if kir > 0.0:
                cs[6 + k] = _clamp(cs[6 + k] + err * dt, lim_a / kir)
            alpha[k] = kpr * err + kir * cs[6 + k]
    else:
        # desired rates/accelerations in the current body frame
        wb = np.empty(3)
        ab = np.empty(3)
        for k in range(3):
            wb[k] = re[k, 0] * wdx + re[k, 1] * wdy + re[k, 2] * wdz
            ab[k] = re[k, 0] * adx + re[k, 1] * ady + re[k, 2] * adz
        ab[0] -= q * wb[2] - rr * wb[1]
        ab[1] -= rr * wb[0] - p * wb[2]
        ab[2] -= p * wb[1] - q * wb[0]
        d1, d2, d3 = kg[4], kg[5], kg[6]
        integral = kg[7] > 0.5 and not adaptive
        if integral:
            c2, c1, c0 = d1 + d2 + d3, 2.0 + d2 * d1 + d3 * d1 + d3 * d2, d1 + d3 + d3 * d2 * d1
        else:
            c2, c1, c0 = d1 + d2, 1.0 + d2 * d1, 0.0
        wt = np.empty(3)
        for k in range(3):
            wt[k] = wb[k] - x[10 + k]
            if integral:
                cs[3 + k] = _clamp(cs[3 + k] + e[k] * dt, lim_a / c0)
            alpha[k] = ab[k] + c2 * wt[k] + c1 * e[k] + c0 * cs[3 + k]
        if adaptive:
            # Eq 7.11: k̇ = G·W₁ᵀ(ω̃ + D21·e), W₁ = S(Rᵀ F_g)  ⇒  k̇ = G·(s × Rᵀ F_g)
            g = kg[16]
            fgz = -mg
            gb = (r[2, 0] * fgz, r[2, 1] * fgz, r[2, 2] * fgz)
            s = (wt[0] + d1 * e[0], wt[1] + d1 * e[1], wt[2] + d1 * e[2])
            cs[9] += dt * g * (s[1] * gb[2] - s[2] * gb[1])
            cs[10] += dt * g * (s[2] * gb[0] - s[0] * gb[2])
            cs[11] += dt * g * (s[0] * gb[1] - s[1] * gb[0])
    torque = np.empty(3)
    _feedforward_torque(x, r, alpha, mass, gravity, inertia, cogh, axes, spin, rotor_inertia,
                        known, torque)
    # ---- body wrench → mixer
    if mode == MODE_STABILIZE:
        wrench_cmd[0] = 0.0
        wrench_cmd[1] = 0.0
        wrench_cmd[2] = thrust
    elif mode == MODE_FULLY_ACT_MANUAL:
        wrench_cmd[0] = ref[19]
        wrench_cmd[1] = ref[20]
        wrench_cmd[2] = ref[21]
    else:
        for k in range(3):
            wrench_cmd[k] = r[0, k] * f[0] + r[1, k] * f[1] + r[2, k] * f[2]
    for k in range(3):
        wrench_cmd[3 + k] = torque[k]
    if limits.shape[0] > 2:  # reverse columns: the branch solution
        return mix_reverse(pinv, alloc, wrench_cmd, limits, omega_cmd)
    return mix(pinv, wrench_cmd, limits, omega_cmd)
