"""The FMU flies like the studio's Python plant (issue 7's validation cases, as tests)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description

from studio.conventions import GRAVITY_M_S2
from studio.design import Design
from studio.dynamics import hover_speeds
from studio.fmu import FmuExport, compare_with_plant, layout, standard_cases
from studio.fmu.validate import (
    COMMUNICATION_STEP_S,
    CS_TOLERANCE,
    ME_TOLERANCE,
    STEP_TIME_S,
    output_names,
    simulate_case,
)

CASES = ("hover", "free_fall", "rotor_step", "disturbance_step")


def _case(design: Design, name: str):
    return next(c for c in standard_cases(hover_speeds(design)) if c.name == name)


@pytest.mark.parametrize("mode", ["cs", "me"])
@pytest.mark.parametrize("name", CASES)
def test_case_agrees_with_python_plant(prototype: Design, prototype_fmu: FmuExport,
                                       prototype_dir: str, name: str, mode: str) -> None:
    (res,) = compare_with_plant(prototype_dir, prototype, prototype_fmu.built.layout,
                                modes=(mode,), cases=(_case(prototype, name),))
    bound = CS_TOLERANCE if mode == "cs" else ME_TOLERANCE
    assert res.tolerance == bound
    assert res.passed, res.groups
    assert res.max_rel_error <= bound
    # the same numbers went into the export's report
    reported = prototype_fmu.report["comparison"]["cases"][name][mode]
    assert reported["passed"] is True
    assert reported["max_rel_error"] == pytest.approx(res.max_rel_error, rel=1e-6, abs=1e-300)


def test_report_covers_every_case(prototype_fmu: FmuExport) -> None:
    rep = prototype_fmu.report
    assert rep["passed"] is True and rep["validate_fmu"] == {"problems": [], "passed": True}
    assert set(rep["comparison"]["cases"]) == set(CASES)
    assert rep["comparison"]["duration_s"] == 5.0
    for modes in rep["comparison"]["cases"].values():
        assert set(modes) == {"cs", "me"}


def test_corrupted_mass_fails_the_comparison(prototype: Design, prototype_fmu: FmuExport,
                                             prototype_dir: str) -> None:
    lay = prototype_fmu.built.layout
    case = _case(prototype, "hover")
    good, = compare_with_plant(prototype_dir, prototype, lay, modes=("cs",), cases=(case,))
    bad = compare_with_plant(prototype_dir, prototype, lay, modes=("cs", "me"), cases=(case,),
                             start_values={"mass": prototype.body.mass_kg * 1.01})
    assert good.passed
    assert not any(r.passed for r in bad)
    assert all(r.groups["position"] > 1e3 * r.tolerance for r in bad)


def test_corrupted_spin_fails_the_comparison(prototype: Design, prototype_fmu: FmuExport,
                                             prototype_dir: str) -> None:
    """A flipped rotor spin changes only torques: seen once rotor 1 is stepped."""
    lay = prototype_fmu.built.layout
    flipped = -float(lay.by_name()["rotor_1_spin"].start)
    bad, = compare_with_plant(prototype_dir, prototype, lay, modes=("cs",),
                              cases=(_case(prototype, "rotor_step"),),
                              start_values={"rotor_1_spin": flipped})
    assert not bad.passed and bad.groups["body_rates"] > CS_TOLERANCE


def _fly(prototype_dir: str, lay, case, mode: str = "cs") -> dict[str, np.ndarray]:
    md = read_model_description(prototype_dir)
    out = simulate_case(prototype_dir, md, lay, case, mode=mode)
    return dict(zip(output_names(lay), out.T, strict=True))


def test_fmu_physics_on_its_own(prototype: Design, prototype_fmu: FmuExport,
                                prototype_dir: str) -> None:
    """Meaning, not only agreement: hover stays put, free fall is ½gt², the lag is first order."""
    lay = prototype_fmu.built.layout
    t = np.arange(round(5.0 / COMMUNICATION_STEP_S) + 1) * COMMUNICATION_STEP_S
    hover = _fly(prototype_dir, lay, _case(prototype, "hover"))
    assert max(np.max(np.abs(hover[k])) for k in ("x", "y", "z")) < 1e-9
    fall = _fly(prototype_dir, lay, _case(prototype, "free_fall"))
    np.testing.assert_allclose(fall["z"], -0.5 * GRAVITY_M_S2 * t**2, rtol=1e-12, atol=1e-12)
    step = _fly(prototype_dir, lay, _case(prototype, "rotor_step"))
    w0 = hover_speeds(prototype)[0]
    tau = prototype.rotor.time_constant_s
    after = t >= STEP_TIME_S
    expected = w0 * (1 + 0.05 * (1 - np.exp(-(t[after] - STEP_TIME_S) / tau)))
    np.testing.assert_allclose(step["omega_1"][after], expected, rtol=1e-7)
    dist = _fly(prototype_dir, lay, _case(prototype, "disturbance_step"))
    k = round((STEP_TIME_S + 0.1) / COMMUNICATION_STEP_S)
    # 0.1 s after a 2 N force on 3.188 kg (attitude still nearly level): x ≈ F/(2m)·t²
    assert dist["x"][k] == pytest.approx(2.0 / (2 * prototype.body.mass_kg) * 0.1**2, rel=0.02)


def test_other_rotor_count_cog_offset_and_full_inertia(odd_design: Design) -> None:
    """8 rotors, P_C ≠ 0, off-diagonal J: hover holds and every case agrees in CS and ME."""
    from studio.fmu import export_fmu

    fmu = export_fmu(odd_design)
    assert fmu.built.layout.rotor_count == 8
    cases = fmu.report["comparison"]["cases"]
    assert all(cases[c][m]["passed"] for c in CASES for m in ("cs", "me"))
    assert max(cases[c]["cs"]["max_rel_error"] for c in CASES) <= CS_TOLERANCE
    assert layout(odd_design, tuple(hover_speeds(odd_design))).names("CMD")[-1] == "omega_cmd_8"
    assert math.isfinite(cases["hover"]["me"]["max_rel_error"])
