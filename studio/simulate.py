"""The simulation loop: plant (studio.dynamics) + controller (studio.control) + reference.

:func:`simulate` runs a compiled loop in chunks of steps: for each chunk it samples the
reference and the disturbance on that chunk's step grid only, then at each step
k = 0…N the controller computes rotor commands from the state at t_k, the sample is
recorded (every ``record_every`` steps), and the plant advances one RK4 step with the
commands and the disturbance held (zero-order hold). The run stops early, with a
failure message, on NaN or when the attitude passes 90° of tilt; afterwards a rotor
held at a limit for the whole run is reported as a failure too.

Size bounds (:func:`check_run_size`): 1e-5 s ≤ dt ≤ 0.02 s, duration ≤
:data:`MAX_DURATION_S` and at most :data:`MAX_STEPS` integration steps. Memory does not
grow with the run: only one chunk of reference/disturbance rows is held, at most
:data:`MAX_RECORDS` samples are recorded (``record_every`` is raised for longer runs, and
the result says so in ``record_dt_s``), and a record larger than
:data:`SPOOL_BYTES` is written to an unnamed temporary file (``np.memmap``; gone when the
process ends, even on kill -9) instead of RAM.

The initial rotor speeds are clipped to the plant's saturation [0, ω_max] like every
later sample (a hover the rotors cannot reach starts at the limit).
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from studio.allocation import allocation
from studio.arrays import readonly
from studio.control import kernel as ck
from studio.control.controller import ControllerConfig
from studio.conventions import euler_zyx_to_quat_wxyz
from studio.design import Design
from studio.dynamics import kernel as dk
from studio.dynamics.plant import PlantParams, hover_speeds, initial_state
from studio.numba_cache import njit
from studio.trajectory.reference import ROW_SIZE, Reference, hold_reference

Vec = NDArray[np.float64]

STATUS_OK = 0
STATUS_NAN = 1
STATUS_TILT = 2
STATUS_ZERO_DIVISION = 3

MIN_DT_S = 1e-5
"""Smallest integration step (s)."""
MAX_DT_S = 0.02
"""Largest integration step (s)."""
MAX_DURATION_S = 3600.0
"""Longest simulated time (s)."""
MAX_STEPS = 20_000_000
"""Most integration steps (duration/dt) of one run (≈ 1 min of computing at 400 k steps/s)."""
MAX_RECORDS = 2_000_000
"""Most recorded samples; longer runs record every k-th step with k raised to fit."""
SPOOL_BYTES = 64 * 2**20
"""Records larger than this (bytes) live in an unnamed temporary file, not in RAM."""


@njit(cache=True)
def _loop(x: np.ndarray, cs: np.ndarray, k0: int, k1: int, n_steps: int, ref: np.ndarray,
          dist: np.ndarray, known_flag: bool, mode: int, dt: float, kg: np.ndarray,
          pinv: np.ndarray, cog_model: np.ndarray, fixed_base: bool, body0: np.ndarray,
          rec_every: int, rec_x: np.ndarray, rec_w: np.ndarray, rec_wc: np.ndarray,
          rec_sat: np.ndarray, rec_cog: np.ndarray, stats: np.ndarray, mass: float,
          gravity: float, inertia: np.ndarray, inertia_inv: np.ndarray, cog: np.ndarray,
          alloc: np.ndarray, axes: np.ndarray, spin: np.ndarray, tau: float, limits: np.ndarray,
          rotor_inertia: float) -> tuple[int, int]:
    """Steps k0 ≤ k < k1 (k = n_steps is the final, recorded-only sample).

    ``ref``/``dist`` rows and the ``rec_*`` rows are local to the chunk: row k − k0 and
    sample (k − k0) // rec_every (k0 is a multiple of ``rec_every``). ``limits`` is the
    plant's rotor table (speed limits, and reverse columns when rotors have reverse
    coefficients: :mod:`studio.dynamics.kernel`).
    """
    n = alloc.shape[1]
    omega_cmd = np.empty(n)
    wrench_cmd = np.empty(6)
    known = np.zeros(6)
    w = np.empty(6)
    xn = np.empty(x.shape[0])
    for k in range(k0, k1):
        if known_flag:
            for j in range(6):
                known[j] = dist[k - k0, j]
        sat = ck.control_step(mode, x, ref[k - k0], known, cs, dt, kg, pinv, cog_model, omega_cmd,
                              wrench_cmd, mass, gravity, inertia, inertia_inv, cog, alloc, axes,
                              spin, tau, limits, rotor_inertia)
        if sat:
            stats[0] += 1.0
        if k % rec_every == 0:
            j = (k - k0) // rec_every
            dk.rotor_wrench(x, alloc, limits, w)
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
        dk.rk4_step(x, omega_cmd, dist[k - k0], dt, xn, mass, gravity, inertia, inertia_inv, cog,
                    alloc, axes, spin, tau, limits, rotor_inertia)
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


def _replay_to_zero_division(x: np.ndarray, cs: np.ndarray, stats: np.ndarray,
                             saved: tuple[np.ndarray, np.ndarray, np.ndarray], k: int, k1: int,
                             n_steps: int, ref: np.ndarray, dist: np.ndarray,
                             fixed: tuple[object, ...]) -> tuple[int, int]:
    """After :func:`_loop` raised ``ZeroDivisionError`` somewhere in steps k ≤ step < k1 (a
    diverging run: the compiled code raises where NumPy would give inf/NaN), find the step
    by replaying the chunk from ``saved`` (x, cs, stats before it) and bisecting; leave the
    state and the chunk's records as after the last good step.

    Returns ``(STATUS_ZERO_DIVISION, k_done)`` with ``k_done`` as for STATUS_NAN.
    """
    def replay(end: int) -> bool:
        x[:], cs[:], stats[:] = saved
        try:
            _loop(x, cs, k, end, n_steps, ref, dist, *fixed)
        except ZeroDivisionError:
            return False
        return True

    lo, hi = k, k1  # replay(lo) runs no step; replay(hi) raised
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if replay(mid):
            lo = mid
        else:
            hi = mid
    replay(lo)  # steps k … lo − 1 done; step lo raises
    return STATUS_ZERO_DIVISION, max(lo, 1)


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
    speed_limits_rad_s: Vec | None = None
    """(2, n) each rotor's lowest speed (0, or −ω_max,i when reversible) and ω_max,i (rad/s);
    None: 0 and :attr:`max_speed_rad_s` for every rotor."""

    def strictly_inside_limits(self) -> bool:
        """Every rotor stayed strictly between its limits (0 or −ω_max,i, and ω_max,i)."""
        n = self.peak_rotor_speed_rad_s.shape[0]
        lo, hi = ((np.zeros(n), np.full(n, self.max_speed_rad_s))
                  if self.speed_limits_rad_s is None else self.speed_limits_rad_s)
        return bool(np.all(self.min_rotor_speed_rad_s > lo)
                    and np.all(self.peak_rotor_speed_rad_s < hi))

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


def _pinned(speeds: Vec, t: Vec, limit: float | Vec, *, block: int = 100_000) -> list[int]:
    """Rotors (1-based) at a speed limit in every sample after the first 10 % of the run:
    0 or ω_max (``limit`` one ω_max, or the plant's (2, n) speed limits: lowest, ω_max)."""
    if speeds.shape[0] < 10:
        return []
    lims = np.asarray(limit, dtype=float)
    lo, hi = (np.zeros(speeds.shape[1]), lims) if lims.ndim == 0 else (lims[0], lims[1])
    start = int(np.searchsorted(t, 0.1 * t[-1]))
    at = np.ones(speeds.shape[1], dtype=bool)
    for j in range(start, speeds.shape[0], block):
        tail = np.asarray(speeds[j:j + block])
        at &= ((tail <= lo + 1e-6) | (tail >= hi - 1e-6)).all(axis=0)
    return [int(i) + 1 for i in np.flatnonzero(at)]


def check_run_size(duration_s: float, dt_s: float) -> int:
    """The number of integration steps of a run; ``ValueError`` outside the size bounds."""
    if not (isinstance(duration_s, int | float) and math.isfinite(duration_s)
            and 0 < duration_s <= MAX_DURATION_S):
        raise ValueError(f"duration {duration_s!r} s: must be > 0 and at most "
                         f"{MAX_DURATION_S:g} s")
    if not (isinstance(dt_s, int | float) and math.isfinite(dt_s) and MIN_DT_S <= dt_s <= MAX_DT_S):
        raise ValueError(f"dt {dt_s!r} s: must satisfy {MIN_DT_S:g} <= dt <= {MAX_DT_S:g} s")
    steps = round(duration_s / dt_s)
    if steps > MAX_STEPS:
        raise ValueError(f"duration {duration_s:g} s at dt {dt_s:g} s is {steps:,} steps; at most "
                         f"{MAX_STEPS:,} steps (duration/dt) per run")
    return max(steps, 1)


def record_interval(n_steps: int, record_every: int) -> int:
    """``record_every`` raised so that at most :data:`MAX_RECORDS` samples are recorded."""
    return max(int(record_every), math.ceil((n_steps + 1) / MAX_RECORDS))


class _Store:
    """The recorded samples: one (M, C) float64 table in RAM or in an unnamed temporary file."""

    def __init__(self, rows: int, state_size: int, spool_dir: Path | None) -> None:
        self.cols = {"t": 1, "x": state_size, "w": 6, "wc": 6, "sat": 1, "cog": 3,
                     "ref": ROW_SIZE, "ref_euler": 3, "euler": 3}
        width = sum(self.cols.values())
        self.spooled = rows * width * 8 > SPOOL_BYTES
        if self.spooled:
            with tempfile.TemporaryFile(dir=spool_dir, prefix=".studio-sim-") as fh:
                fh.truncate(rows * width * 8)
                self.table: np.ndarray = np.memmap(fh, dtype=np.float64, mode="r+",
                                                   shape=(rows, width))
        else:
            self.table = np.full((rows, width), np.nan)
        self.slices: dict[str, slice] = {}
        at = 0
        for name, size in self.cols.items():
            self.slices[name] = slice(at, at + size)
            at += size

    def view(self, name: str, m: int) -> np.ndarray:
        col = self.table[:m, self.slices[name]]
        return col[:, 0] if self.cols[name] == 1 else col

    def put(self, j0: int, **blocks: np.ndarray) -> None:
        for name, block in blocks.items():
            rows = block.shape[0]
            self.table[j0:j0 + rows, self.slices[name]] = block.reshape(rows, -1)


def _view(a: np.ndarray) -> np.ndarray:
    """A read-only plain-ndarray view (no copy) of a spooled record column."""
    out = np.asarray(a).view(np.ndarray)
    out.setflags(write=False)
    return out


def _ref_rows(reference: Callable[[Vec], Reference] | None, t: Vec) -> tuple[Vec, Vec]:
    ref_obj = hold_reference(t) if reference is None else reference(t)
    ref = np.array(ref_obj.as_array(), dtype=float)  # writable copy: one numba signature
    if ref.shape != (t.shape[0], ROW_SIZE):
        raise ValueError(f"reference must give ({t.shape[0]}, {ROW_SIZE}) rows, got {ref.shape}")
    return ref, np.asarray(ref_obj.euler, dtype=float)


def simulate(design: Design, *, duration_s: float, dt_s: float = 1e-3,
             reference: Callable[[Vec], Reference] | None = None,
             controller: ControllerConfig | None = None, plant: PlantParams | None = None,
             x0: Vec | None = None, disturbance: Callable[[Vec], Vec] | None = None,
             record_every: int = 10, fixed_base: bool = False,
             progress: Callable[[float], None] | None = None, chunk_steps: int = 5000,
             spool_dir: Path | None = None) -> SimResult:
    """Fly ``design`` for ``duration_s`` (module docstring; bounds in :func:`check_run_size`).

    ``reference(t)`` gives the reference on a time grid (default: hold the origin);
    ``disturbance(t)`` gives (N, 6) [F_w inertial, τ_w body] (default none); both are
    called per chunk of the step grid and must depend on ``t`` only. ``controller``
    defaults to :meth:`ControllerConfig.for_design`; ``plant`` to the design's; ``x0`` to
    hovering at the reference's first pose with the plant's hover speeds (level, at the
    reference yaw, unless the mode tracks roll and pitch); its rotor speeds are clipped to
    [0, ω_max]. ``fixed_base`` clamps the body (a force/torque-sensor bench: only the
    rotors move). ``progress(fraction)`` is called after each chunk. ``spool_dir`` is
    where a large record's unnamed temporary file lives (default: the system's).
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s = {duration_s}: must be > 0")
    if not 0 < dt_s <= MAX_DT_S:
        raise ValueError(f"dt_s = {dt_s}: must satisfy 0 < dt <= {MAX_DT_S} s")
    if record_every < 1:
        raise ValueError(f"record_every = {record_every}: must be >= 1")
    n_steps = check_run_size(duration_s, dt_s)
    plant = PlantParams.from_design(design) if plant is None else plant
    controller = ControllerConfig.for_design(design) if controller is None else controller
    n = plant.rotor_count
    record_every = record_interval(n_steps, record_every)
    ref0, euler0 = _ref_rows(reference, np.zeros(1))
    if x0 is None:
        try:
            h = hover_speeds(design, cog_offset_m=plant.cog_offset_m)
        except ValueError:
            h = np.sqrt(np.clip(allocation(design).pinv @ np.array(
                [0, 0, plant.mass_kg * plant.gravity_m_s2, 0, 0, 0]), 0, None))
        x0 = initial_state(plant, position_m=ref0[0, 0:3], rotor_speeds_rad_s=h)
        x0[6:10] = ref0[0, 9:13]
        if controller.mode != "backstepping":  # roll/pitch are not tracked: start level
            x0[6:10] = euler_zyx_to_quat_wxyz(0.0, 0.0, euler0[0, 2])
    x = np.array(x0, dtype=float)
    if x.shape != (plant.state_size,):
        raise ValueError(f"x0 must have {plant.state_size} entries, got {x.shape}")
    x[dk.N_BODY:] = np.clip(x[dk.N_BODY:], *plant.speed_limits)  # the plant's saturation
    cs = controller.initial_state()
    n_rec = n_steps // record_every + 1
    store = _Store(n_rec, plant.state_size, spool_dir)
    chunk = max(record_every, (chunk_steps // record_every) * record_every)
    c_rec = (chunk - 1) // record_every + 1
    rec_x = np.full((c_rec, plant.state_size), np.nan)
    rec_w = np.full((c_rec, 6), np.nan)
    rec_wc = np.full((c_rec, 6), np.nan)
    rec_sat = np.zeros(c_rec, dtype=np.bool_)
    rec_cog = np.full((c_rec, 3), np.nan)
    stats = np.concatenate([[0.0], x[dk.N_BODY:], x[dk.N_BODY:]])
    kg = controller.gain_vector()
    body0 = x[: dk.N_BODY].copy()
    pinv = np.array(controller.pinv, dtype=float)
    cog_model = np.array(controller.cog_model_m, dtype=float)
    fixed = (controller.disturbance_known, controller.mode_id, dt_s, kg, pinv, cog_model,
             fixed_base, body0, record_every, rec_x, rec_w, rec_wc, rec_sat, rec_cog, stats,
             *plant.kernel_args)
    no_dist = np.zeros((1, 6))
    _loop(x, cs, 0, 0, n_steps, ref0, no_dist, *fixed)  # load/compile the kernel, untimed
    status, k_done = STATUS_OK, 0
    wall = 0.0
    k = 0
    while k <= n_steps:
        k1 = min(k + chunk, n_steps + 1)
        t = np.arange(k, k1) * dt_s
        ref, ref_euler = _ref_rows(reference, t)
        dist = (np.zeros((k1 - k, 6)) if disturbance is None
                else np.array(np.broadcast_to(disturbance(t), (k1 - k, 6)), dtype=float))
        start = time.perf_counter()
        saved = (x.copy(), cs.copy(), stats.copy())
        try:
            status, k_done = _loop(x, cs, k, k1, n_steps, ref, dist, *fixed)
        except ZeroDivisionError:
            status, k_done = _replay_to_zero_division(x, cs, stats, saved, k, k1, n_steps, ref,
                                                      dist, fixed)
        wall += time.perf_counter() - start
        last = n_steps if status == STATUS_OK else k_done - 1
        rows = (min(k1 - 1, last) - k) // record_every + 1 if last >= k else 0
        if rows:
            sub = slice(0, rows * record_every, record_every)
            states = rec_x[:rows]
            store.put(k // record_every, t=t[sub], x=states, w=rec_w[:rows], wc=rec_wc[:rows],
                      sat=rec_sat[:rows].astype(float), cog=rec_cog[:rows], ref=ref[sub],
                      ref_euler=ref_euler[sub], euler=_euler(states))
        if progress is not None:
            progress(min(k_done, n_steps) / n_steps)
        if status != STATUS_OK:
            break
        k = k1
    m = min(n_rec, (k_done - 1) // record_every + 1) if status != STATUS_OK else n_rec
    ro = _view if store.spooled else readonly
    t_rec = store.view("t", m)
    states = store.view("x", m)
    failure = None
    when = k_done * dt_s
    if status == STATUS_NAN:
        failure = f"the simulation diverged (NaN in the state) at t = {when:.3f} s"
    elif status == STATUS_ZERO_DIVISION:
        failure = (f"the simulation diverged (a division by zero in the plant or controller) "
                   f"at t = {when:.3f} s")
    elif status == STATUS_TILT:
        failure = f"the vehicle tipped over (tilt beyond 90°) at t = {when:.3f} s"
    else:
        pinned = _pinned(states[:, dk.N_BODY:], t_rec, plant.speed_limits)
        if pinned:
            failure = (f"rotor(s) {', '.join(map(str, pinned))} stayed pinned at a speed limit "
                       f"(0 or {plant.max_speed_rad_s:g} rad/s) for the whole run")
    ref_rec = store.view("ref", m)
    reference_rec = Reference(
        t=ro(t_rec),
        position=ro(ref_rec[:, 0:3]),
        velocity=ro(ref_rec[:, 3:6]),
        acceleration=ro(ref_rec[:, 6:9]),
        euler=ro(store.view("ref_euler", m)),
        quaternion=ro(ref_rec[:, 9:13]),
        body_rates=ro(ref_rec[:, 13:16]),
        body_accels=ro(ref_rec[:, 16:19]),
        force_command=ro(ref_rec[:, 19:22]),
    )
    steps = min(k_done, n_steps)
    return SimResult(
        design_name=design.name,
        mode=controller.mode,
        dt_s=dt_s,
        record_dt_s=dt_s * record_every,
        t=ro(t_rec),
        states=ro(states),
        euler=ro(store.view("euler", m)),
        wrench=ro(store.view("w", m)),
        wrench_cmd=ro(store.view("wc", m)),
        saturated=ro(store.view("sat", m) > 0.5),
        cog_estimate=ro(store.view("cog", m)),
        reference=reference_rec,
        max_speed_rad_s=plant.max_speed_rad_s,
        peak_rotor_speed_rad_s=readonly(stats[1:1 + n]),
        min_rotor_speed_rad_s=readonly(stats[1 + n:]),
        saturation_fraction=float(stats[0] / max(1, k_done)),
        steps=steps,
        wall_time_s=wall,
        failure=failure,
        speed_limits_rad_s=readonly(np.array(plant.speed_limits)),
    )
