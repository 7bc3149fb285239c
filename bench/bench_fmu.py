"""Benchmark: 10 s of flight of the FMU through ``fmpy.simulate_fmu`` (issue 7 asks ≥ 500×).

All FMU runs: Co-Simulation, 10 ms output (= communication) interval, 1 kHz internal RK4
steps, 10 s of flight from hover with a 2 N lateral disturbance force. Rows:

- headline: inputs given as start values, the pose recorded (x, y, z, roll, pitch, yaw),
  a fresh FMU instance per run (everything ``simulate_fmu`` does, from the unzipped FMU);
- the same recording all 28 outputs (fmpy's default), and with the disturbance as a step
  through an fmpy input table (fmpy's per-step Python work for inputs and outputs is the
  cost there, not the FMU);
- the FMU alone: 1000 ``fmi2DoStep`` calls through ctypes without fmpy's loop;
- Model Exchange under fmpy's CVode (rtol 1e-8), all outputs;
- the studio's Python plant flying the same 10 s at 1 kHz, through its public API
  (``studio.dynamics.rk4_step`` per step) and its compiled kernel in a plain loop.

Figures are medians of ``--repeat`` runs, in multiples of real time (simulated seconds per
wall-clock second).

    .venv/bin/python bench/bench_fmu.py [--duration 10] [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from fmpy import extract, instantiate_fmu, read_model_description, simulate_fmu

from studio.design import load
from studio.dynamics import PlantParams, hover_speeds, initial_state, kernel, rk4_step
from studio.fmu import build_fmu
from studio.fmu.layout import INTERNAL_STEP_S, Layout
from studio.fmu.validate import COMMUNICATION_STEP_S, Case, input_table

TARGET = 500.0
"""Issue 7: the FMU must run at least this many times real time."""


def _median_time(run: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default="prototype")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    d = args.duration
    design = load(args.design)
    built = build_fmu(design)
    lay = built.layout
    hover = hover_speeds(design)
    push = np.array([0.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    steady = Case("push", "", initial_omega=hover, command=hover, disturbance=push)
    stepped = Case("push-step", "", initial_omega=hover, command=hover, disturbance_after=push)
    starts = {**steady.start_values(),
              **dict(zip(lay.names("DIST"), push.tolist(), strict=True))}
    pose = ["x", "y", "z", "roll", "pitch", "yaw"]
    rows: list[tuple[str, float]] = []

    with tempfile.TemporaryDirectory() as tmp:
        fmu_path = Path(tmp) / "plant.fmu"
        fmu_path.write_bytes(built.data)
        unzipped = extract(str(fmu_path), unzipdir=str(Path(tmp) / "unzipped"))
        md = read_model_description(unzipped)

        def fly(fmi_type: str = "CoSimulation", **kw: object) -> object:
            options = {"start_values": starts, **kw}
            return simulate_fmu(unzipped, validate=False, model_description=md,
                                fmi_type=fmi_type, stop_time=d,
                                output_interval=COMMUNICATION_STEP_S, **options)

        fly(output=pose)  # warm up (library load)
        headline = _median_time(lambda: fly(output=pose), args.repeat)
        rows.append(("FMU CS, simulate_fmu, pose recorded (headline)", headline))
        instance = instantiate_fmu(unzipped, md, fmi_type="CoSimulation")

        def fly_reused() -> object:
            instance.reset()
            return fly(output=pose, fmu_instance=instance)

        rows.append(("FMU CS, simulate_fmu, pose, one FMU instance reused (fmu_instance=)",
                     _median_time(fly_reused, args.repeat)))
        instance.freeInstance()
        rows.append(("FMU CS, simulate_fmu, all 28 outputs recorded",
                     _median_time(lambda: fly(), args.repeat)))
        rows.append(("FMU CS, simulate_fmu, all outputs, disturbance step via input table",
                     _median_time(lambda: fly(start_values=stepped.start_values(),
                                              input=input_table(lay, stepped, d)), args.repeat)))
        rows.append(("FMU alone: 1000 doStep calls, no fmpy loop (instantiation excluded)",
                     statistics.median(_raw_steps(unzipped, md, lay, starts, d)
                                       for _ in range(args.repeat))))
        rows.append(("FMU ME, simulate_fmu with CVode (rtol 1e-8), all outputs",
                     _median_time(lambda: fly("ModelExchange", relative_tolerance=1e-8),
                                  args.repeat)))

    params = PlantParams.from_design(design)
    steps = round(d / INTERNAL_STEP_S)
    x0 = initial_state(params, rotor_speeds_rad_s=hover)
    cmd = np.ascontiguousarray(hover, dtype=float)

    def python_api() -> None:
        x = x0
        for _ in range(steps):
            x = rk4_step(params, x, cmd, push, INTERNAL_STEP_S)

    def python_kernel() -> None:
        x = x0.copy()
        kargs = params.kernel_args
        for _ in range(steps):
            kernel.rk4_step(x, cmd, push, INTERNAL_STEP_S, x, *kargs)

    python_kernel()  # JIT warm-up
    t_api = _median_time(python_api, args.repeat)
    rows.append(("Python plant, studio.dynamics.rk4_step per step", t_api))
    rows.append(("Python plant, compiled kernel in a plain loop",
                 _median_time(python_kernel, args.repeat)))

    print(f"design {design.name!r}: {d:g} s of flight, 1 kHz RK4, 10 ms output interval, "
          f"median of {args.repeat} runs")
    for label, t in rows:
        print(f"  {label:<70} {t * 1e3:8.1f} ms {d / t:8.0f}x real time")
    verdict = "meets" if d / headline >= TARGET else "MISSES"
    print(f"headline: FMU through fmpy.simulate_fmu {d / headline:.0f}x real time ({verdict} the "
          f"{TARGET:.0f}x target); Python plant (public API) {d / t_api:.0f}x; "
          f"ratio {t_api / headline:.1f}")


def _raw_steps(unzipped: str, md: object, lay: Layout, starts: dict[str, float],
               duration: float) -> float:
    """Seconds taken by the doStep calls alone (fmpy's FMU2Slave, no recorder, no inputs)."""
    fmu = instantiate_fmu(unzipped, md, fmi_type="CoSimulation")
    index = lay.by_name()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([index[k].value_reference for k in starts], list(starts.values()))
    fmu.exitInitializationMode()
    h = COMMUNICATION_STEP_S
    t0 = time.perf_counter()
    for k in range(round(duration / h)):
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    elapsed = time.perf_counter() - t0
    fmu.terminate()
    fmu.freeInstance()
    return elapsed


if __name__ == "__main__":
    main()
