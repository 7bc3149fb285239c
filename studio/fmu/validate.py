"""Validation of a built FMU: fmpy's own checks, then agreement with the Python plant.

Every case is flown twice through ``fmpy.simulate_fmu`` — Co-Simulation (the FMU's RK4,
communication step :data:`COMMUNICATION_STEP_S`, internal step 1 ms) and Model Exchange
(fmpy's CVode at :data:`ME_RELATIVE_TOLERANCE`) — and once by the studio's Python plant
(:func:`studio.dynamics.rk4_step`, 1 ms steps, inputs held over each communication step
exactly as fmpy applies them), all from the same initial state with the same inputs.

**Relative error** of a signal group (position, velocity, quaternion, body rates, rotor
speeds, Euler angles, rotor wrench) is

    max over samples and components |y_FMU − y_Python|  /  max(max |y_Python|, floor)

with ``floor`` = :data:`ERROR_FLOOR` in SI units (so a group that stays at zero, such as
the attitude in free fall, is judged on absolute error ≤ tolerance·floor). Euler-angle
differences are wrapped to (−π, π]. A case's error is its largest group error; it passes
when that is ≤ :data:`CS_TOLERANCE` (Co-Simulation) or :data:`ME_TOLERANCE` (Model
Exchange).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from studio.design import Design
from studio.fmu.build import FmuError, Progress
from studio.fmu.layout import INTERNAL_STEP_S, Layout

CS_TOLERANCE = 1e-6
"""Largest allowed relative error in Co-Simulation (same integrator and step)."""
ME_TOLERANCE = 1e-3
"""Largest allowed relative error in Model Exchange (fmpy's CVode)."""
ERROR_FLOOR = 1e-3
"""Floor of the reference magnitude in the relative error (SI units: m, m/s, rad, N …)."""
DURATION_S = 5.0
"""Length of every validation flight (s)."""
COMMUNICATION_STEP_S = 0.01
"""Co-Simulation communication step and output interval of both modes (s)."""
ME_RELATIVE_TOLERANCE = 1e-8
"""Relative tolerance handed to fmpy's CVode for Model Exchange."""
STEP_TIME_S = 1.0
"""When the step cases switch their input (s), on a communication point."""

GROUPS: dict[str, slice] = {
    "position": slice(0, 3), "velocity": slice(3, 6), "quaternion": slice(6, 10),
    "body_rates": slice(10, 13),
}
"""Rigid-body signal groups as slices of the state; rotor speeds, Euler and wrench follow."""

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class Case:
    """One validation flight: initial rotor speeds and inputs before/after a step."""

    name: str
    """Case name (manifest key)."""
    description: str
    """What is flown."""
    initial_omega: Arr
    """(n,) initial rotor speeds (rad/s)."""
    command: Arr
    """(n,) rotor speed commands before the step (rad/s)."""
    disturbance: Arr = field(default_factory=lambda: np.zeros(6))
    """(6,) disturbance before the step: force (inertial, N), torque (body, N·m)."""
    command_after: Arr | None = None
    """(n,) commands from :data:`STEP_TIME_S` on (None: unchanged)."""
    disturbance_after: Arr | None = None
    """(6,) disturbance from :data:`STEP_TIME_S` on (None: unchanged)."""
    initial_position: Arr = field(default_factory=lambda: np.zeros(3))
    """(3,) initial position (m, inertial)."""
    initial_velocity: Arr = field(default_factory=lambda: np.zeros(3))
    """(3,) initial velocity (m/s, inertial)."""
    initial_euler: Arr = field(default_factory=lambda: np.zeros(3))
    """(3,) initial roll, pitch, yaw (rad, ZYX)."""
    initial_rates: Arr = field(default_factory=lambda: np.zeros(3))
    """(3,) initial body rates (rad/s)."""

    def start_values(self) -> dict[str, float]:
        """The FMU parameters (``init_*``) that set this case's initial state."""
        names = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r")
        values = np.concatenate([self.initial_position, self.initial_velocity,
                                 self.initial_euler, self.initial_rates])
        out = {f"init_{k}": float(v) for k, v in zip(names, values, strict=True)}
        out.update({f"init_omega_{i + 1}": float(w) for i, w in enumerate(self.initial_omega)})
        return out

    def inputs_at(self, t: float) -> tuple[Arr, Arr]:
        """(commands, disturbance) applied over the step starting at ``t``."""
        after = t >= STEP_TIME_S - 1e-9
        cmd = self.command_after if after and self.command_after is not None else self.command
        dist = (self.disturbance_after if after and self.disturbance_after is not None
                else self.disturbance)
        return cmd, dist


def standard_cases(hover: Arr) -> tuple[Case, ...]:
    """Hover at the exact hover speeds, free fall, a rotor-1 command step, a disturbance step."""
    hover = np.asarray(hover, dtype=float)
    stepped = hover.copy()
    stepped[0] *= 1.05
    zero = np.zeros_like(hover)
    return (
        Case("hover", "rotors at and commanded to the exact hover speeds", hover, hover),
        Case("free_fall", "rotors stopped and commanded to zero", zero, zero),
        Case("rotor_step", f"hover, then rotor 1's command +5 % at t = {STEP_TIME_S} s",
             hover, hover, command_after=stepped),
        Case("disturbance_step",
             f"hover, then a disturbance wrench [2, −1, 0.5 N, 0.05, −0.05, 0.02 N·m] at "
             f"t = {STEP_TIME_S} s", hover, hover,
             disturbance_after=np.array([2.0, -1.0, 0.5, 0.05, -0.05, 0.02])),
    )


def reference_outputs(design: Design, case: Case, *, duration_s: float = DURATION_S) -> Arr:
    """(samples, 13 + n + 3 + 6) Python-plant outputs at every communication point.

    Columns: state (position, velocity, quaternion, rates, rotor speeds), Euler, wrench.
    """
    from studio.dynamics import PlantParams, body_wrench, euler_zyx, initial_state, rk4_step

    params = PlantParams.from_design(design)
    x = initial_state(params, position_m=case.initial_position,
                      velocity_m_s=case.initial_velocity, euler_rad=case.initial_euler,
                      rates_rad_s=case.initial_rates, rotor_speeds_rad_s=case.initial_omega)
    substeps = round(COMMUNICATION_STEP_S / INTERNAL_STEP_S)
    count = round(duration_s / COMMUNICATION_STEP_S)
    rows = []
    for k in range(count + 1):
        rows.append(np.concatenate([x, euler_zyx(x), body_wrench(params, x)]))
        if k == count:
            break
        cmd, dist = case.inputs_at(k * COMMUNICATION_STEP_S)
        for _ in range(substeps):
            x = rk4_step(params, x, cmd, dist, INTERNAL_STEP_S)
    return np.asarray(rows)


def output_names(lay: Layout) -> list[str]:
    """FMU output names in the column order of :func:`reference_outputs`."""
    return lay.names("STATE") + lay.names("EULER") + lay.names("WRENCH")


def input_table(lay: Layout, case: Case, duration_s: float) -> np.ndarray:
    """fmpy input signal (structured array: time + every input) of ``case``; the step is a
    repeated time at :data:`STEP_TIME_S` (fmpy applies the value after it from then on)."""
    names = lay.names("CMD") + lay.names("DIST")
    dtype = [("time", np.float64)] + [(name, np.float64) for name in names]
    before = np.concatenate(case.inputs_at(0.0))
    after = np.concatenate(case.inputs_at(STEP_TIME_S))
    rows = [(0.0, *before), (STEP_TIME_S, *before), (STEP_TIME_S, *after), (duration_s, *after)]
    return np.array(rows, dtype=dtype)


def simulate_case(fmu_dir: str, model_description: Any, lay: Layout, case: Case, *,
                  mode: str, duration_s: float = DURATION_S,
                  start_values: Mapping[str, float] | None = None) -> Arr:
    """Fly ``case`` through ``fmpy.simulate_fmu``; outputs sampled at the communication points."""
    from fmpy import simulate_fmu

    names = output_names(lay)
    starts = case.start_values()
    starts.update(start_values or {})
    options: dict[str, Any] = {"fmi_type": "CoSimulation"} if mode == "cs" else {
        "fmi_type": "ModelExchange", "solver": "CVode",
        "relative_tolerance": ME_RELATIVE_TOLERANCE}
    result = simulate_fmu(fmu_dir, validate=False, model_description=model_description,
                          start_time=0.0, stop_time=duration_s,
                          output_interval=COMMUNICATION_STEP_S, start_values=starts,
                          input=input_table(lay, case, duration_s), output=names, **options)
    times = np.arange(round(duration_s / COMMUNICATION_STEP_S) + 1) * COMMUNICATION_STEP_S
    t = np.asarray(result["time"], dtype=float)
    if mode == "cs":
        if t.shape != times.shape or not np.allclose(t, times, atol=1e-9):
            raise FmuError(f"Co-Simulation returned {t.size} samples, expected {times.size}",
                           check="comparison")
        return np.stack([np.asarray(result[n], dtype=float) for n in names], axis=1)
    return np.stack([np.interp(times, t, np.asarray(result[n], dtype=float)) for n in names],
                    axis=1)


def group_errors(fmu: Arr, ref: Arr, rotor_count: int) -> dict[str, float]:
    """Relative error of every signal group (see the module docstring)."""
    n = rotor_count
    groups = dict(GROUPS)
    groups["rotor_speeds"] = slice(13, 13 + n)
    groups["euler"] = slice(13 + n, 16 + n)
    groups["wrench"] = slice(16 + n, 22 + n)
    out: dict[str, float] = {}
    for name, cols in groups.items():
        diff = fmu[:, cols] - ref[:, cols]
        if name == "euler":
            diff = (diff + np.pi) % (2 * np.pi) - np.pi
        scale = max(float(np.max(np.abs(ref[:, cols]))), ERROR_FLOOR)
        err = float(np.max(np.abs(diff))) / scale
        out[name] = err if math.isfinite(err) else math.inf
    return out


@dataclass(frozen=True)
class CaseResult:
    """Agreement of one case in one FMI mode."""

    case: str
    """Case name."""
    mode: str
    """``cs`` (Co-Simulation) or ``me`` (Model Exchange)."""
    groups: dict[str, float]
    """Relative error per signal group."""
    tolerance: float
    """The bound the case must meet."""

    @property
    def max_rel_error(self) -> float:
        """Largest group error."""
        return max(self.groups.values())

    @property
    def passed(self) -> bool:
        """max_rel_error ≤ tolerance (and finite)."""
        return math.isfinite(self.max_rel_error) and self.max_rel_error <= self.tolerance

    def report(self) -> dict[str, Any]:
        """JSON-able summary (non-finite errors become None)."""
        def clean(v: float) -> float | None:
            return v if math.isfinite(v) else None
        return {"max_rel_error": clean(self.max_rel_error), "tolerance": self.tolerance,
                "passed": self.passed, "groups": {k: clean(v) for k, v in self.groups.items()}}


def compare_with_plant(fmu_dir: str, design: Design, lay: Layout, *,
                       modes: tuple[str, ...] = ("cs", "me"), duration_s: float = DURATION_S,
                       start_values: Mapping[str, float] | None = None,
                       cases: tuple[Case, ...] | None = None,
                       progress: Progress | None = None) -> list[CaseResult]:
    """Run every case in every mode and compare with the Python plant.

    ``start_values`` go to the FMU only (to show that a corrupted parameter is caught).
    """
    from fmpy import read_model_description

    md = read_model_description(fmu_dir)
    hover = np.array([v.start for v in lay.variables if v.group == "CMD"], dtype=float)
    results = []
    for case in cases or standard_cases(hover):
        ref = reference_outputs(design, case, duration_s=duration_s)
        for mode in modes:
            if progress:
                label = "Co-Simulation" if mode == "cs" else "Model Exchange"
                progress(f"validating: {case.name} ({label})")
            try:
                got = simulate_case(fmu_dir, md, lay, case, mode=mode, duration_s=duration_s,
                                    start_values=start_values)
                errors = group_errors(got, ref, lay.rotor_count)
            except FmuError:
                raise
            except Exception as exc:  # fmpy raises plain Exceptions for FMI errors
                raise FmuError(f"simulating case {case.name!r} ({mode}) failed: {exc}",
                               check="comparison") from exc
            results.append(CaseResult(case.name, mode, errors,
                                      CS_TOLERANCE if mode == "cs" else ME_TOLERANCE))
    return results


def validate_fmu_bytes(data: bytes, design: Design, lay: Layout, *,
                       progress: Progress | None = None) -> dict[str, Any]:
    """Validate FMU ``data``; return the JSON-able report, or raise :class:`FmuError`."""
    from fmpy import extract
    from fmpy.validation import validate_fmu

    with tempfile.TemporaryDirectory(prefix="studio-fmu-check-") as tmp:
        path = Path(tmp) / "plant.fmu"
        path.write_bytes(data)
        if progress:
            progress("validating: fmpy.validate_fmu")
        problems = list(validate_fmu(str(path)))
        if problems:
            raise FmuError("fmpy.validate_fmu found problems: " + "; ".join(problems),
                           check="validate_fmu", details={"problems": problems})
        fmu_dir = extract(str(path), unzipdir=str(Path(tmp) / "unzipped"))
        results = compare_with_plant(fmu_dir, design, lay, progress=progress)
    cases: dict[str, dict[str, Any]] = {}
    for res in results:
        cases.setdefault(res.case, {})[res.mode] = res.report()
    report = {
        "validate_fmu": {"problems": problems, "passed": True},
        "comparison": {
            "reference": "studio.dynamics Python plant, RK4 at 1 ms, inputs held per "
                         "communication step",
            "relative_error": "per signal group: max |FMU - Python| / max(max |Python|, "
                              f"{ERROR_FLOOR}) (SI units); Euler differences wrapped",
            "duration_s": DURATION_S, "communication_step_s": COMMUNICATION_STEP_S,
            "internal_step_s": INTERNAL_STEP_S, "me_solver": "fmpy CVode",
            "me_relative_tolerance": ME_RELATIVE_TOLERANCE,
            "tolerance": {"cs": CS_TOLERANCE, "me": ME_TOLERANCE},
            "cases": cases,
            "passed": all(r.passed for r in results),
        },
    }
    failed = [r for r in results if not r.passed]
    if failed:
        worst = ", ".join(f"{r.case} ({r.mode}): {r.max_rel_error:.3g} > {r.tolerance:g}"
                          for r in failed)
        raise FmuError("the FMU disagrees with the studio's Python plant: " + worst,
                       check="comparison", details=report)
    return report
