"""Property: for any initial state and any held inputs, Co-Simulation equals the Python plant."""

from __future__ import annotations

import numpy as np
from fmpy import read_model_description
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from studio.design import Design
from studio.fmu import FmuExport
from studio.fmu.validate import (
    CS_TOLERANCE,
    Case,
    group_errors,
    reference_outputs,
    simulate_case,
)


def _vec(size: int, bound: float) -> st.SearchStrategy[np.ndarray]:
    return st.lists(st.floats(-bound, bound), min_size=size, max_size=size).map(np.array)


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(euler=_vec(3, 1.2), rates=_vec(3, 3.0), velocity=_vec(3, 5.0),
       omega0=st.lists(st.floats(0.0, 750.0), min_size=6, max_size=6).map(np.array),
       command=st.lists(st.floats(-100.0, 900.0), min_size=6, max_size=6).map(np.array),
       dist=_vec(6, 2.0))
def test_cs_matches_python_plant_everywhere(prototype: Design, prototype_fmu: FmuExport,
                                            prototype_dir: str, euler: np.ndarray,
                                            rates: np.ndarray, velocity: np.ndarray,
                                            omega0: np.ndarray, command: np.ndarray,
                                            dist: np.ndarray) -> None:
    """Commands outside [0, ω_max] exercise the saturation; the attitude path uses init_*."""
    case = Case("random", "", initial_omega=omega0, command=command, disturbance=dist,
                initial_velocity=velocity, initial_euler=euler, initial_rates=rates)
    lay = prototype_fmu.built.layout
    md = read_model_description(prototype_dir)
    got = simulate_case(prototype_dir, md, lay, case, mode="cs", duration_s=0.5)
    ref = reference_outputs(prototype, case, duration_s=0.5)
    errors = group_errors(got, ref, lay.rotor_count)
    assert max(errors.values()) <= CS_TOLERANCE * 1e-3, errors
