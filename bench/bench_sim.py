"""Benchmark: plant + controller steps per second, against RotorPy and a plain NumPy loop.

Run: ``.venv/bin/python bench/bench_sim.py``

All in one process, 10 s of hover each:

(a) ours — :func:`studio.simulate.simulate` (compiled RK4 plant + backstepping controller +
    A⁺ mixer, 1 kHz, recording at 100 Hz) on the prototype and, cascaded, on ``quad-x``.
    The first call of the process (kernel load from numba's on-disk cache, or compile on
    the very first run) is timed separately from the warm figure.
(b) a straightforward NumPy loop of the same plant (RK4 with array maths per stage) and a
    PD + feed-forward hover controller through A⁺, 1 kHz — the "per-step overhead" baseline
    (run for 2 s and scaled).
(c) RotorPy's ``Environment`` (Crazyflie parameters, ``SE3Control``, ``HoverTraj``) at its
    default 100 Hz — installed with pip if missing (a benchmark-only dependency).

Target: (a) ≥ 20,000 steps/s. Prints steps/s and the ratios.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import time

import numpy as np

from studio.allocation import allocation
from studio.conventions import quat_wxyz_to_matrix
from studio.design import load
from studio.dynamics import PlantParams, hover_speeds, initial_state


def _ours(name: str) -> tuple[float, float]:
    from studio.simulate import simulate

    design = load(name)
    start = time.perf_counter()
    cold = simulate(design, duration_s=10.0)
    cold_wall = time.perf_counter() - start
    warm = [simulate(design, duration_s=10.0) for _ in range(3)]
    best = max(r.steps_per_s for r in warm)
    assert all(r.ok for r in warm), "hover failed"
    return cold.steps / cold_wall, best


def _numpy_loop(seconds: float = 2.0) -> float:
    """Straightforward NumPy RK4 of the same equations with a PD hover controller."""
    design = load("prototype")
    p = PlantParams.from_design(design)
    a = allocation(design)
    h = hover_speeds(design)
    x = initial_state(p, position_m=(0.05, 0.0, 0.0), rotor_speeds_rad_s=h)
    m, g, j, jinv = p.mass_kg, p.gravity_m_s2, p.inertia_kg_m2, p.inertia_inv
    axes, spin, jr = p.axes, p.spin, p.rotor_inertia_kg_m2

    rot = quat_wxyz_to_matrix

    def deriv(x, cmd):
        omega = x[13:]
        wr = p.allocation @ omega**2
        r = rot(x[6:10])
        w = x[10:13]
        h_r = jr * ((-spin * omega)[:, None] * axes).sum(axis=0)
        torque = -np.cross(w, j @ w) + wr[3:] - np.cross(w, h_r)
        qw, qx, qy, qz = x[6:10]
        qdot = 0.5 * np.array([-qx * w[0] - qy * w[1] - qz * w[2],
                               qw * w[0] + qy * w[2] - qz * w[1],
                               qw * w[1] + qz * w[0] - qx * w[2],
                               qw * w[2] + qx * w[1] - qy * w[0]])
        return np.concatenate([x[3:6], (np.array([0, 0, -m * g]) + r @ wr[:3]) / m, qdot,
                               jinv @ torque, (np.clip(cmd, 0, 750.0) - omega) / 0.04])

    dt = 1e-3
    steps = int(seconds / dt)
    start = time.perf_counter()
    for _ in range(steps):
        r = rot(x[6:10])
        acc = -4.0 * x[3:6] - 5.0 * x[0:3]
        force = r.T @ (m * (acc + np.array([0, 0, g])))
        qv = x[7:10] * np.sign(x[6])
        torque = j @ (-72.0 * qv - 12.0 * x[10:13]) + np.cross(x[10:13], j @ x[10:13])
        cmd = np.sqrt(np.clip(a.pinv @ np.concatenate([force, torque]), 0, 750.0**2))
        k1 = deriv(x, cmd)
        k2 = deriv(x + 0.5 * dt * k1, cmd)
        k3 = deriv(x + 0.5 * dt * k2, cmd)
        k4 = deriv(x + dt * k3, cmd)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[6:10] /= np.linalg.norm(x[6:10])
    return steps / (time.perf_counter() - start)


def _rotorpy() -> float | None:
    try:
        importlib.import_module("rotorpy")
    except ImportError:
        print("installing rotorpy (benchmark-only dependency) …", file=sys.stderr)
        done = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "rotorpy"],
                              check=False)
        if done.returncode != 0:
            return None
        importlib.invalidate_caches()
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    env = Environment(vehicle=Multirotor(quad_params), controller=SE3Control(quad_params),
                      trajectory=HoverTraj(), sim_rate=100)
    start = time.perf_counter()
    env.run(t_final=10.0, use_mocap=False, terminate=False, plot=False, animate_bool=False,
            verbose=False)
    wall = time.perf_counter() - start
    return 1000 / wall


def main() -> int:
    """Run the benchmark and print the figures."""
    cold, proto = _ours("prototype")
    _, quad = _ours("quad-x")
    plain = _numpy_loop()
    rotor = _rotorpy()
    print("plant + controller, 10 s of hover")
    print(f"  studio, prototype (backstepping), 1 kHz : {proto:12,.0f} steps/s "
          f"(first call of the process: {cold:,.0f} steps/s)")
    print(f"  studio, quad-x (cascaded), 1 kHz        : {quad:12,.0f} steps/s")
    print(f"  plain NumPy RK4 loop, 1 kHz             : {plain:12,.0f} steps/s")
    if rotor is None:
        print("  RotorPy: not available (pip install rotorpy failed)")
    else:
        print(f"  RotorPy 100 Hz (Crazyflie, SE3Control)  : {rotor:12,.0f} steps/s")
    print(f"ratio studio / plain NumPy: {proto / plain:,.0f}×")
    if rotor is not None:
        print(f"ratio studio / RotorPy: {proto / rotor:,.0f}×")
    print(f"target ≥ 20,000 steps/s: {'met' if proto >= 20_000 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
