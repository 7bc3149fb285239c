"""The simulation loop: plant (studio.dynamics) + controller (studio.control) + reference.

:func:`simulate` samples the reference and the disturbance on the step grid, then
runs a compiled loop in chunks (so a progress callback can report): at each step
k = 0…N the controller computes rotor commands from the state at t_k, the sample is
recorded (every ``record_every`` steps), and the plant advances one RK4 step with the
commands and the disturbance held (zero-order hold). The run stops early, with a
failure message, on NaN or when the attitude passes 90° of tilt; afterwards a rotor
held at a limit for the whole run is reported as a failure too.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from studio.allocation import allocation
from studio.arrays import readonly
from studio.control import kernel as ck
from studio.control.controller import ControllerConfig
from studio.conventions import euler_zyx_to_quat_wxyz
from studio.design import Design
from studio.dynamics import kernel as dk
from studio.dynamics.plant import PlantParams, hover_speeds, initial_state
from studio.trajectory.reference import ROW_SIZE, Reference, hold_reference

Vec = NDArray[np.float64]

STATUS_OK = 0
STATUS_NAN = 1
STATUS_TILT = 2


@njit(cache=True)
def _loop(x: np.ndarray, cs: np.ndarray, k0: int, k1: int, n_steps: int, ref: np.ndarray,
          dist: np.ndarray, known_flag: bool, mode: int, dt: float, kg: np.ndarray,
          pinv: np.ndarray, cog_model: np.ndarray, fixed_base: bool, body0: np.ndarray,
          rec_every: int, rec_x: np.ndarray, rec_w: np.ndarray, rec_wc: np.ndarray,
          rec_sat: np.ndarray, rec_cog: np.ndarray, stats: np.ndarray, mass: float,
          gravity: float, inertia: np.ndarray, inertia_inv: np.ndarray, cog: np.ndarray,
          alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray, tau: float, omega_max: float,
          rotor_inertia: float) -> tuple[int, int]:
    """Steps k0 ≤ k < k1 (k = n_steps is the final, recorded-only sample)."""
    n = alloc.shape[1]
    omega_cmd = np.empty(n)
    wrench_cmd = np.empty(6)
    known = np.zeros(6)
    w = np.empty(6)
    xn = np.empty(x.shape[0])
    for k in range(k0, k1):
        if known_flag:
            for j in range(6):
                known[j] = dist[k, j]
        sat = ck.control_step(mode, x, ref[k], known, cs, dt, kg, pinv, cog_model, omega_cmd,
                              wrench_cmd, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
                              spin, tau, omega_max, rotor_inertia)
        if sat:
            stats[0] += 1.0
        if k % rec_every == 0:
            j = k // rec_every
            dk.rotor_wrench(x, alloc, w)
            for i in range(x.shape[0]):
                rec_x[j, i] = x[i]
            for i in range(6):
                rec_w[j, i] = w[i]
                rec_wc[j, i] = wrench_cmd[i]
            rec_sat[j] = sat
            for i in range(3):
                rec_cog[j, i] = cs[9 + i]
        if k == n_steps:
            break
        dk.rk4_step(x, omega_cmd, dist[k], dt, xn, mass, gravity, inertia, inertia_inv, cog,
                    alloc, axes, spin, tau, omega_max, rotor_inertia)
        for i in range(x.shape[0]):
            x[i] = xn[i]
        if fixed_base:
            for i in range(dk.N_BODY):
                x[i] = body0[i]
        bad = False
        for i in range(x.shape[0]):
            if not np.isfinite(x[i]):
                bad = True
        if bad:
            return STATUS_NAN, k + 1
        if 1.0 - 2.0 * (x[7] * x[7] + x[8] * x[8]) < 0.0:
            return STATUS_TILT, k + 1
        for i in range(n):
            s = x[dk.N_BODY + i]
            if s > stats[1 + i]:
                stats[1 + i] = s
            if s < stats[1 + n + i]:
                stats[1 + n + i] = s
    return STATUS_OK, k1


@dataclass(frozen=True, eq=False)
class SimResult:
    """A finished (or stopped) run, sampled every ``record_dt_s`` (read-only arrays)."""

    design_name: str
    """Name of the simulated design."""
    mode: str
    """Controller mode."""
    dt_s: float
    """Integration step (s)."""
    record_dt_s: float
    """Sampling period of the arrays (s)."""
    t: Vec
    """(M,) sample times (s)."""
    states: Vec
    """(M, 13 + n) plant states (:mod:`studio.dynamics.plant` layout)."""
    euler: Vec
    """(M, 3) roll, pitch, yaw (rad), ZYX."""
    wrench: Vec
    """(M, 6) rotor wrench A·(Ω∘Ω), body frame [Fx, Fy, Fz, Mx, My, Mz] (N, N·m)."""
    wrench_cmd: Vec
    """(M, 6) wrench the controller asked of the mixer (body frame)."""
    saturated: NDArray[np.bool_]
    """(M,) mixer clipped at that sample."""
    cog_estimate: Vec
    """(M, 3) P̂_C (m): the MRAC estimate (constant when the estimator is off)."""
    reference: Reference
    """The reference at the sample times."""
    max_speed_rad_s: float
    """ω_max of the design (rad/s)."""
    peak_rotor_speed_rad_s: Vec
    """(n,) largest Ω_i over every integration step (rad/s)."""
    min_rotor_speed_rad_s: Vec
    """(n,) smallest Ω_i over every integration step (rad/s)."""
    saturation_fraction: float
    """Fraction of control steps in which the mixer clipped."""
    steps: int
    """Integration steps taken."""
    wall_time_s: float
    """Wall-clock time of the loop (s)."""
    failure: str | None
    """Why the run failed (NaN, tilt beyond 90°, rotor pinned at a limit), or None."""

    @property
    def rotor_speeds(self) -> Vec:
        """(M, n) Ω (rad/s)."""
        return self.states[:, dk.N_BODY:]

    @property
    def ok(self) -> bool:
        """True when the run did not fail."""
        return self.failure is None

    @property
    def steps_per_s(self) -> float:
        """Integration (plant + controller) steps per wall-clock second."""
        return self.steps / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def _euler(states: Vec) -> Vec:
    q = states[:, 6:10] / np.linalg.norm(states[:, 6:10], axis=1, keepdims=True)
    w, x, y, z = q.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)


def _pinned(speeds: Vec, t: Vec, limit: float) -> list[int]:
    """Rotors (1-based) at 0 or ω_max in every sample after the first 10 % of the run."""
    if speeds.shape[0] < 10:
        return []
    tail = speeds[t >= 0.1 * t[-1]]
    at = (tail <= 1e-6) | (tail >= limit - 1e-6)
    return [int(i) + 1 for i in np.flatnonzero(at.all(axis=0))]


def simulate(design: Design, *, duration_s: float, dt_s: float = 1e-3,
             reference: Callable[[Vec], Reference] | None = None,
             controller: ControllerConfig | None = None, plant: PlantParams | None = None,
             x0: Vec | None = None, disturbance: Callable[[Vec], Vec] | None = None,
             record_every: int = 10, fixed_base: bool = False,
             progress: Callable[[float], None] | None = None, chunk_steps: int = 5000,
             ) -> SimResult:
    """Fly ``design`` for ``duration_s`` (module docstring).

    ``reference(t)`` gives the reference on the time grid (default: hold the origin);
    ``disturbance(t)`` gives (N, 6) [F_w inertial, τ_w body] (default none);
    ``controller`` defaults to :meth:`ControllerConfig.for_design`; ``plant`` to the
    design's; ``x0`` to hovering at the reference's first pose with the plant's hover
    speeds (level, at the reference yaw, unless the mode tracks roll and pitch).
    ``fixed_base`` clamps the body (a force/torque-sensor bench: only the rotors move).
    ``progress(fraction)`` is called after each chunk.
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s = {duration_s}: must be > 0")
    if not 0 < dt_s <= 0.02:
        raise ValueError(f"dt_s = {dt_s}: must satisfy 0 < dt <= 0.02 s")
    if record_every < 1:
        raise ValueError(f"record_every = {record_every}: must be >= 1")
    plant = PlantParams.from_design(design) if plant is None else plant
    controller = ControllerConfig.for_design(design) if controller is None else controller
    n = plant.rotor_count
    n_steps = round(duration_s / dt_s)
    t = np.arange(n_steps + 1) * dt_s
    ref_obj = (hold_reference(t) if reference is None else reference(t))
    ref = np.array(ref_obj.as_array(), dtype=float)  # writable copies: one numba signature
    if ref.shape != (n_steps + 1, ROW_SIZE):
        raise ValueError(f"reference must give ({n_steps + 1}, {ROW_SIZE}) rows, got {ref.shape}")
    dist = (np.zeros((n_steps + 1, 6)) if disturbance is None
            else np.array(np.broadcast_to(disturbance(t), (n_steps + 1, 6)), dtype=float))
    if x0 is None:
        try:
            h = hover_speeds(design, cog_offset_m=plant.cog_offset_m)
        except ValueError:
            h = np.sqrt(np.clip(allocation(design).pinv @ np.array(
                [0, 0, plant.mass_kg * plant.gravity_m_s2, 0, 0, 0]), 0, None))
        x0 = initial_state(plant, position_m=ref[0, 0:3], rotor_speeds_rad_s=h)
        x0[6:10] = ref[0, 9:13]
        if controller.mode != "backstepping":  # roll/pitch are not tracked: start level
            yaw = ref_obj.euler[0, 2]
            x0[6:10] = euler_zyx_to_quat_wxyz(0.0, 0.0, yaw)
    x = np.array(x0, dtype=float)
    if x.shape != (plant.state_size,):
        raise ValueError(f"x0 must have {plant.state_size} entries, got {x.shape}")
    cs = controller.initial_state()
    n_rec = n_steps // record_every + 1
    rec_x = np.full((n_rec, plant.state_size), np.nan)
    rec_w = np.full((n_rec, 6), np.nan)
    rec_wc = np.full((n_rec, 6), np.nan)
    rec_sat = np.zeros(n_rec, dtype=np.bool_)
    rec_cog = np.full((n_rec, 3), np.nan)
    stats = np.concatenate([[0.0], x[dk.N_BODY:], x[dk.N_BODY:]])
    kg = controller.gain_vector()
    body0 = x[: dk.N_BODY].copy()
    pinv = np.array(controller.pinv, dtype=float)
    cog_model = np.array(controller.cog_model_m, dtype=float)
    args = (ref, dist, controller.disturbance_known, controller.mode_id, dt_s, kg, pinv,
            cog_model, fixed_base, body0, record_every, rec_x, rec_w, rec_wc, rec_sat, rec_cog,
            stats, *plant.kernel_args)
    _loop(x, cs, 0, 0, n_steps, *args)  # load/compile the kernel outside the timing
    status, k_done = STATUS_OK, 0
    start = time.perf_counter()
    k = 0
    while k <= n_steps:
        k1 = min(k + chunk_steps, n_steps + 1)
        status, k_done = _loop(x, cs, k, k1, n_steps, *args)
        if progress is not None:
            progress(min(k_done, n_steps) / n_steps)
        if status != STATUS_OK:
            break
        k = k1
    wall = time.perf_counter() - start
    m = min(n_rec, k_done // record_every + 1) if status != STATUS_OK else n_rec
    t_rec = t[::record_every][:m]
    states = rec_x[:m]
    failure = None
    when = k_done * dt_s
    if status == STATUS_NAN:
        failure = f"the simulation diverged (NaN in the state) at t = {when:.3f} s"
    elif status == STATUS_TILT:
        failure = f"the vehicle tipped over (tilt beyond 90°) at t = {when:.3f} s"
    else:
        pinned = _pinned(states[:, dk.N_BODY:], t_rec, plant.max_speed_rad_s)
        if pinned:
            failure = (f"rotor(s) {', '.join(map(str, pinned))} stayed pinned at a speed limit "
                       f"(0 or {plant.max_speed_rad_s:g} rad/s) for the whole run")
    sub = np.arange(m) * record_every
    ref_rec = Reference(
        t=readonly(t_rec),
        position=readonly(ref_obj.position[sub]),
        velocity=readonly(ref_obj.velocity[sub]),
        acceleration=readonly(ref_obj.acceleration[sub]),
        euler=readonly(ref_obj.euler[sub]),
        quaternion=readonly(ref_obj.quaternion[sub]),
        body_rates=readonly(ref_obj.body_rates[sub]),
        body_accels=readonly(ref_obj.body_accels[sub]),
        force_command=readonly(ref_obj.force_command[sub]),
    )
    steps = min(k_done, n_steps)
    return SimResult(
        design_name=design.name,
        mode=controller.mode,
        dt_s=dt_s,
        record_dt_s=dt_s * record_every,
        t=readonly(t_rec),
        states=readonly(states),
        euler=readonly(_euler(states)),
        wrench=readonly(rec_w[:m]),
        wrench_cmd=readonly(rec_wc[:m]),
        saturated=readonly(rec_sat[:m]),
        cog_estimate=readonly(rec_cog[:m]),
        reference=ref_rec,
        max_speed_rad_s=plant.max_speed_rad_s,
        peak_rotor_speed_rad_s=readonly(stats[1:1 + n]),
        min_rotor_speed_rad_s=readonly(stats[1 + n:]),
        saturation_fraction=float(stats[0] / max(1, k_done)),
        steps=steps,
        wall_time_s=wall,
        failure=failure,
    )
