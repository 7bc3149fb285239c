"""FMI 2.0 behaviour of the binary beyond simulate_fmu: state save/restore, reset, refusals."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from fmpy import instantiate_fmu, read_model_description, simulate_fmu

from studio.fmu import FmuExport


def _slave(prototype_dir: str, **starts: float):
    md = read_model_description(prototype_dir)
    fmu = instantiate_fmu(prototype_dir, md, fmi_type="CoSimulation")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    if starts:
        fmu.setReal([vr[k] for k in starts], list(starts.values()))
    fmu.exitInitializationMode()
    return fmu, vr


def _advance(fmu, t0: float, steps: int, h: float = 0.01) -> float:
    for k in range(steps):
        fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
    return t0 + steps * h


def test_fmu_state_round_trip(prototype_dir: str) -> None:
    fmu, vr = _slave(prototype_dir, init_p=1.0, init_q=-0.5, dist_Fx=1.0)
    out = [vr[k] for k in ("x", "y", "z", "roll", "pitch", "yaw", "omega_1")]
    t = _advance(fmu, 0.0, 50)
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    t_end = _advance(fmu, t, 50)
    first = fmu.getReal(out)
    fmu.setFMUState(state)
    _advance(fmu, t, 50)
    assert fmu.getReal(out) == first
    restored = fmu.deserializeFMUState(blob)
    fmu.setFMUState(restored)
    _advance(fmu, t, 50)
    assert fmu.getReal(out) == first and t_end == pytest.approx(1.0)
    fmu.freeFMUState(state)
    fmu.freeFMUState(restored)
    fmu.terminate()
    fmu.freeInstance()


def test_reset_gives_the_same_flight(prototype_dir: str) -> None:
    md = read_model_description(prototype_dir)
    fmu = instantiate_fmu(prototype_dir, md, fmi_type="CoSimulation")
    kw = {"validate": False, "model_description": md, "fmi_type": "CoSimulation",
          "stop_time": 1.0, "output_interval": 0.01, "start_values": {"dist_Mz": 0.05},
          "output": ["yaw", "r"]}
    a = simulate_fmu(prototype_dir, fmu_instance=fmu, **kw)
    fmu.reset()
    b = simulate_fmu(prototype_dir, fmu_instance=fmu, **kw)
    fmu.freeInstance()
    np.testing.assert_array_equal(a["yaw"], b["yaw"])
    assert a["r"][-1] > 0.1  # a yaw torque spins the vehicle up


def test_parameters_are_fixed_after_initialisation(prototype_dir: str) -> None:
    fmu, vr = _slave(prototype_dir)
    fmu.setReal([vr["omega_cmd_1"]], [100.0])  # inputs: fine
    with pytest.raises(Exception, match="fmi2SetReal"):
        fmu.setReal([vr["mass"]], [1.0])
    with pytest.raises(Exception, match="fmi2SetReal"):
        fmu.setReal([vr["x"]], [1.0])  # outputs are calculated
    with pytest.raises(Exception, match="fmi2GetDirectionalDerivative"):
        fmu.getDirectionalDerivative([vr["omega_cmd_1"]], [vr["x"]], [1.0])
    fmu.freeInstance()


def test_unusable_parameter_is_refused_at_initialisation(
        prototype_dir: str, capsys: pytest.CaptureFixture[str]) -> None:
    # fmpy's default logger prints the FMU's messages (a custom ``logger=`` is avoided on
    # purpose: fmpy's native logger proxy keeps a global pointer to it after it is freed)
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(prototype_dir, fmi_type="CoSimulation", stop_time=0.1,
                     start_values={"time_constant": 0.0})
    assert "time_constant must be > 0" in capsys.readouterr().out
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(prototype_dir, fmi_type="CoSimulation", stop_time=0.1,
                     start_values={"rotor_3_axis_y": float("nan")})
    assert "parameter rotor_3_axis_y is not finite" in capsys.readouterr().out


def test_wrong_guid_is_refused(prototype_fmu: FmuExport, prototype_dir: str,
                               capsys: pytest.CaptureFixture[str]) -> None:
    md = copy.copy(read_model_description(prototype_dir))
    assert md.guid == prototype_fmu.built.guid
    md.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="instantiate"):
        instantiate_fmu(prototype_dir, md, fmi_type="ModelExchange")
    assert f"does not match {prototype_fmu.built.guid}" in capsys.readouterr().out
