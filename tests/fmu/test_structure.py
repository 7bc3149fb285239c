"""The FMU archive: modelDescription.xml, binary, sources; variables, units, start values."""

from __future__ import annotations

import io
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from studio.allocation import allocation
from studio.design import Design
from studio.dynamics import hover_speeds
from studio.fmu import FmuExport, build_fmu
from studio.fmu.build import CFLAGS, fmi2_headers_dir
from studio.fmu.model_description import C_SOURCES
from studio.geometry import rotor_geometry

from .conftest import unzip


def test_archive_layout(prototype_fmu: FmuExport) -> None:
    names = set(zipfile.ZipFile(io.BytesIO(prototype_fmu.data)).namelist())
    assert prototype_fmu.filename == "prototype.fmu"
    assert "modelDescription.xml" in names
    assert "binaries/linux64/prototype.so" in names
    for src in (*C_SOURCES, "plant.h", "config.h", "start_values.h"):
        assert f"sources/{src}" in names
    doc = zipfile.ZipFile(io.BytesIO(prototype_fmu.data)).read("documentation/index.html").decode()
    for var in prototype_fmu.built.layout.variables:
        if var.causality != "local":
            assert f"<code>{var.name}</code>" in doc
    assert not any("\\" in n or n.startswith("/") for n in names)


def test_fmpy_validates_the_archive(prototype_fmu: FmuExport, tmp_path: Path) -> None:
    path = tmp_path / prototype_fmu.filename
    path.write_bytes(prototype_fmu.data)
    assert validate_fmu(str(path)) == []


def test_model_description(prototype: Design, prototype_dir: str) -> None:
    md = read_model_description(prototype_dir, validate=True)
    assert md.fmiVersion == "2.0"
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "prototype"
    assert md.numberOfContinuousStates == 13 + 6
    units = {u.name for u in md.unitDefinitions}
    by_name = {v.name: v for v in md.modelVariables}
    for v in md.modelVariables:
        assert v.unit in units, v.name
        assert v.description and len(v.description) > 8, v.name
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == [f"omega_cmd_{i}" for i in range(1, 7)] + [
        "dist_Fx", "dist_Fy", "dist_Fz", "dist_Mx", "dist_My", "dist_Mz"]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert outputs == {"x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "qw", "qx", "qy",
                       "qz", "p", "q", "r", "Fx", "Fy", "Fz", "Mx", "My", "Mz",
                       *(f"omega_{i}" for i in range(1, 7))}
    assert by_name["omega_cmd_1"].unit == "rad/s" and by_name["Fx"].unit == "N"
    assert by_name["Mz"].unit == "N.m" and by_name["roll"].unit == "rad"
    # states and derivatives line up in state order
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states[:13] == ["x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r"]
    assert states[13:] == [f"omega_{i}" for i in range(1, 7)]


def _start(md, name: str) -> float:
    return float(next(v for v in md.modelVariables if v.name == name).start)


def test_parameters_carry_the_design_values(prototype: Design, prototype_dir: str) -> None:
    md = read_model_description(prototype_dir)
    params = {v.name for v in md.modelVariables if v.causality == "parameter"}
    geo = rotor_geometry(prototype)
    assert _start(md, "mass") == prototype.body.mass_kg
    j = np.array([[_start(md, f"J_{i}{k}") for k in (1, 2, 3)] for i in (1, 2, 3)])
    np.testing.assert_array_equal(j, np.asarray(prototype.body.inertia_kg_m2))
    r = prototype.rotor
    assert (_start(md, "thrust_coeff"), _start(md, "drag_coeff"), _start(md, "omega_max"),
            _start(md, "time_constant"), _start(md, "rotor_inertia")) == (
        r.thrust_coeff, r.drag_coeff, r.max_speed_rad_s, r.time_constant_s, r.inertia_kg_m2)
    assert [_start(md, f"cog_{a}") for a in "xyz"] == list(prototype.body.cog_offset_m)
    assert _start(md, "internal_step") == 1e-3
    for i in range(6):
        assert [_start(md, f"rotor_{i + 1}_{a}") for a in "xyz"] == list(geo.positions_m[i])
        assert [_start(md, f"rotor_{i + 1}_axis_{a}") for a in "xyz"] == list(geo.axes[i])
        assert _start(md, f"rotor_{i + 1}_spin") == geo.spin[i]
    hover = hover_speeds(prototype)
    assert [_start(md, f"omega_cmd_{i}") for i in range(1, 7)] == list(hover)
    assert [_start(md, f"init_omega_{i}") for i in range(1, 7)] == list(hover)
    assert {"init_x", "init_roll", "init_p", "gravity"} <= params
    # A rebuilt from the FMU's parameters is the studio's A
    b, d = _start(md, "thrust_coeff"), _start(md, "drag_coeff")
    z = np.array([[_start(md, f"rotor_{i}_axis_{a}") for a in "xyz"] for i in range(1, 7)])
    p = np.array([[_start(md, f"rotor_{i}_{a}") for a in "xyz"] for i in range(1, 7)])
    q = np.array([_start(md, f"rotor_{i}_spin") for i in range(1, 7)])
    a = np.concatenate([b * z, d * q[:, None] * z + np.cross(p, b * z)], axis=1).T
    np.testing.assert_array_equal(a, allocation(prototype).matrix)


def test_sources_rebuild_to_a_working_binary(prototype_fmu: FmuExport, tmp_path: Path) -> None:
    """Delete the binary, recompile from sources/ as the README says, and fly it."""
    from fmpy import simulate_fmu

    root = unzip(prototype_fmu.data, tmp_path / "fmu")
    original = (root / "binaries/linux64/prototype.so").read_bytes()
    (root / "binaries/linux64/prototype.so").unlink()
    src = root / "sources"
    assert "-ffp-contract=off" in (src / "README.txt").read_text()
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "test needs a C compiler"
    subprocess.run([cc, *CFLAGS, "-I.", f"-I{fmi2_headers_dir()}", *C_SOURCES,
                    "-o", str(root / "binaries/linux64/prototype.so"), "-lm"],
                   cwd=src, check=True, capture_output=True)
    assert (root / "binaries/linux64/prototype.so").read_bytes() == original
    res = simulate_fmu(str(root), fmi_type="CoSimulation", stop_time=0.5, output_interval=0.01,
                       start_values={"init_omega_1": 0.0, "omega_cmd_1": 0.0}, output=["omega_1"])
    assert res["omega_1"][-1] == 0.0 and res["time"][-1] == pytest.approx(0.5)


def test_build_is_deterministic(prototype: Design, prototype_fmu: FmuExport) -> None:
    assert build_fmu(prototype).data == prototype_fmu.data


def test_internal_step_sub_steps(prototype: Design, prototype_dir: str) -> None:
    """Each communication step is integrated with RK4 at internal_step, remainder last."""
    from fmpy import simulate_fmu

    from studio.dynamics import PlantParams, initial_state, rk4_step

    starts = {"init_p": 2.0, "init_q": -1.0, "init_r": 0.5, "init_vx": 1.0}
    params = PlantParams.from_design(prototype)
    hover = hover_speeds(prototype)
    x0 = initial_state(params, velocity_m_s=(1.0, 0, 0), rates_rad_s=(2.0, -1.0, 0.5),
                       rotor_speeds_rad_s=hover)

    def python(steps: list[float]) -> np.ndarray:
        x = x0
        for dt in steps:
            x = rk4_step(params, x, hover, None, dt)
        return x

    def fmu(interval: float, step: float) -> np.ndarray:
        res = simulate_fmu(prototype_dir, fmi_type="CoSimulation", stop_time=interval,
                           output_interval=interval, output=["qx", "qy", "qz", "x"],
                           start_values={**starts, "internal_step": step})
        return np.array([res[k][-1] for k in ("qx", "qy", "qz", "x")])

    pick = [7, 8, 9, 0]
    sub = python([1e-3] * 10)[pick]
    single = python([1e-2])[pick]
    got = fmu(0.01, 1e-3)
    assert np.max(np.abs(got - sub)) <= 1e-15
    assert np.max(np.abs(got - single)) > 1e-12  # what no sub-stepping would give
    # 2.5 ms with a 1 ms internal step: two full steps and a 0.5 ms remainder
    np.testing.assert_allclose(fmu(0.0025, 1e-3), python([1e-3, 1e-3, 5e-4])[pick], rtol=0,
                               atol=1e-15)
