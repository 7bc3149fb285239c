"""Every physical field has a documented range; the whole analysis stays finite inside it.

Issue 10 §2: designs the schema used to accept but the analysis could not handle
(``cross_span_m = 1e100``, ``thrust_coeff = 1e-200`` …) are refused at load with a
message naming the key, the value and the range; and a property test runs the full
``studio report --json`` analysis on designs drawn anywhere inside the ranges.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings

from studio.analysis.summary import analyse, analysis_to_json
from studio.cli.report import render_text
from studio.design import Design, DesignError, dumps, load, load_preset, loads, with_changes
from studio.design.control import ControlGains
from studio.design.fields import Spec
from studio.design.manipulator import Manipulator
from studio.design.model import Airframe, Body, Rotor
from tests.design.wide_designs import wide_designs

PROTO = load_preset("prototype")
SECTIONS: dict[str, type] = {"airframe": Airframe, "rotor": Rotor, "body": Body,
                             "control": ControlGains, "manipulator": Manipulator}
DOC = Path(__file__).resolve().parents[2] / "assets" / "DESIGN-FILE.md"


def _text_with(section: str, key: str, value: object) -> str:
    data = tomllib.loads(dumps(PROTO))
    data.setdefault(section, {})[key] = value
    return tomli_w.dumps(data)


# The inputs of issue 10 §2 that crashed the analysis (rank < 3 zonotopes, OverflowError,
# NaN in --json); each must now be a refusal naming the key and its range.
CRASHERS = [
    ("airframe", "cross_span_m", 1e100, "from 0.05 to 10"),
    ("rotor", "thrust_coeff", 1e-200, "from 1e-10 to 10"),
    ("rotor", "thrust_coeff", 1e-300, "from 1e-10 to 10"),
    ("rotor", "thrust_coeff", 1e200, "from 1e-10 to 10"),
    ("rotor", "thrust_coeff", 1e300, "from 1e-10 to 10"),
    ("rotor", "drag_coeff", 1e100, "from 1e-13 to 1"),
    ("rotor", "drag_coeff", 1e300, "from 1e-13 to 1"),
    ("rotor", "max_speed_rad_s", 1e-100, "from 1 to 10000"),
    ("rotor", "max_speed_rad_s", 1e-300, "from 1 to 10000"),
    ("rotor", "max_speed_rad_s", 1e100, "from 1 to 10000"),
    ("rotor", "max_speed_rad_s", 1e300, "from 1 to 10000"),
    ("airframe", "comparator_span_m", 1e-200, "from 0.05 to 10"),
    ("airframe", "comparator_span_m", 5e-324, "from 0.05 to 10"),
    ("body", "mass_kg", 1e308, "from 0.01 to 1000"),
    ("manipulator", "dh_a_m", [0.0, 0.0, 0.0, 1e308, 0.1, 0.08], "each from -10 to 10"),
    ("manipulator", "dh_d_m", [1e308, 0.0, 0.0, 0.0, 0.0, 0.0], "each from -10 to 10"),
    ("manipulator", "link_mass_kg", [0.1, 1e308, 0.1, 0.1, 0.1, 0.0], "each at most 1000"),
    ("manipulator", "mount_position_m", [0.0, 0.0, -1e308], "each from -10 to 10"),
    ("manipulator", "link_com_m", [1e308] + [0.0] * 17, "each from -10 to 10"),
    ("body", "mass_kg", 10**400, "from 0.01 to 1000"),  # an integer beyond the float range
]


@pytest.mark.parametrize(("section", "key", "value", "allowed"), CRASHERS)
def test_each_known_crash_input_is_a_clear_refusal(section: str, key: str, value: object,
                                                    allowed: str) -> None:
    with pytest.raises(DesignError) as info:
        loads(_text_with(section, key, value))
    (problem,) = info.value.problems
    assert problem.key == f"{section}.{key}"
    text = str(problem)
    assert text.startswith(f"{section}.{key} = ") and allowed in text and "\n" not in text
    assert len(text) < 400
    # the same edit in the app / API path (validate) is refused the same way
    with pytest.raises(DesignError) as info:
        with_changes(PROTO, section, **{key: value})
    assert [p.key for p in info.value.problems] == [f"{section}.{key}"]


def test_drag_to_thrust_ratio_is_bounded() -> None:
    with pytest.raises(DesignError) as info:
        with_changes(PROTO, "rotor", thrust_coeff=10.0, drag_coeff=1e-9)
    (problem,) = info.value.problems
    assert problem.key == "rotor.drag_coeff" and "d/b = 1e-10 m" in str(problem)
    assert "from 0.0001 to 1 m" in str(problem)
    with pytest.raises(DesignError, match="d/b = 1e"):
        with_changes(PROTO, "rotor", thrust_coeff=1e-10, drag_coeff=1.0)


def _float_specs() -> list[tuple[str, str, Spec]]:
    out = []
    for section, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            spec: Spec = f.metadata["spec"]
            if spec.kind in ("float", "floats", "matrix3"):
                out.append((section, f.name, spec))
    return out


@pytest.mark.parametrize(("section", "key", "spec"), _float_specs(),
                         ids=[f"{s}.{k}" for s, k, _ in _float_specs()])
def test_every_physical_field_has_a_documented_range(section: str, key: str, spec: Spec) -> None:
    ranged = spec.low is not None and spec.high is not None
    # the two tilt angles are bounded by their own checks (0 <= β < 90, 0 < tilt < 90)
    assert ranged or key in ("tilt_deg", "cascade_max_tilt_deg"), f"{section}.{key} has no range"
    assert f"`{key}`" in DOC.read_text(encoding="utf-8"), f"{key} missing in DESIGN-FILE.md"


def _doc_number(x: float) -> str:
    return f"{x:g}".replace("e-0", "e-").replace("e+0", "e+")


def test_the_documented_ranges_are_the_ranges_in_the_code() -> None:
    doc = DOC.read_text(encoding="utf-8").replace(",", "").replace("−", "-")
    scalars = [(s, k, spec.low, spec.high) for s, k, spec in _float_specs()
               if spec.kind == "float" and spec.low is not None and spec.high is not None]
    assert len(scalars) >= 24
    for section, key, low, high in scalars:
        rows = [line for line in doc.splitlines() if f"`{key}`" in line]
        assert rows, key
        assert any(f"from {_doc_number(low)} to {_doc_number(high)}" in r for r in rows), (
            f"{section}.{key}: DESIGN-FILE.md does not say from {low:g} to {high:g}")


def _scalar_ranges() -> list[tuple[str, str, float, float]]:
    """Scalar ranges, except b and d (also bound by d/b: see the tests below)."""
    return [(s, k, spec.low, spec.high) for s, k, spec in _float_specs()
            if spec.kind == "float" and spec.low is not None and spec.high is not None
            and k not in ("thrust_coeff", "drag_coeff")]


@pytest.mark.parametrize(("section", "key", "low", "high"), _scalar_ranges(),
                         ids=[f"{s}.{k}" for s, k, _, _ in _scalar_ranges()])
def test_scalar_range_ends_are_accepted_and_beyond_refused(section: str, key: str, low: float,
                                                            high: float) -> None:
    base = PROTO
    for value in (low, high):
        assert getattr(getattr(with_changes(base, section, **{key: value}), section), key) == value
    for value in (math.nextafter(low, -math.inf), math.nextafter(high, math.inf)):
        with pytest.raises(DesignError) as info:
            with_changes(base, section, **{key: value})
        assert info.value.problems[0].key == f"{section}.{key}"


def test_rotor_coefficient_ends_are_accepted() -> None:
    for b, d in ((1e-10, 1e-13), (10.0, 1.0), (1e-9, 1e-13), (10.0, 1e-3)):
        changed = with_changes(PROTO, "rotor", thrust_coeff=b, drag_coeff=d)
        assert (changed.rotor.thrust_coeff, changed.rotor.drag_coeff) == (b, d)


def test_every_preset_is_inside_the_ranges() -> None:
    from studio.design import preset_names, validate

    for name in preset_names():
        assert validate(load(name)) == load(name)


def _report(design: Design) -> str:
    doc = analysis_to_json(analyse(design))
    text = json.dumps(doc, allow_nan=False)  # what `studio report --json` does
    render_text(doc)  # and the readable report
    return text


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(wide_designs())
def test_full_analysis_is_finite_anywhere_inside_the_ranges(design: Design) -> None:
    text = _report(design)
    assert "NaN" not in text and "Infinity" not in text
    assert loads(dumps(design)) == design


@pytest.mark.parametrize("corner", ["small", "large"])
def test_analysis_at_the_extreme_corners(corner: str) -> None:
    """Smallest (or largest) value of every range at once, with the seed's arm."""
    lo = corner == "small"
    design = with_changes(PROTO, "airframe", cross_span_m=0.05 if lo else 10.0,
                          comparator_span_m=10.0 if lo else 0.05,
                          tilt_deg=0.0 if lo else math.nextafter(90.0, 0.0))
    design = with_changes(design, "rotor", thrust_coeff=1e-10 if lo else 10.0,
                          drag_coeff=1e-13 if lo else 1.0,
                          max_speed_rad_s=1.0 if lo else 10_000.0,
                          time_constant_s=1e-4 if lo else 10.0,
                          inertia_kg_m2=1e-10 if lo else 100.0)
    j = 1e-8 if lo else 1e5
    design = with_changes(design, "body", mass_kg=0.01 if lo else 1000.0,
                          inertia_kg_m2=[[j, 0, 0], [0, j, 0], [0, 0, j]],
                          cog_offset_m=[-10.0, 10.0, -10.0] if lo else [10.0, -10.0, 10.0])
    _report(design)
    _report(with_changes(design, "manipulator", link_mass_kg=[1000.0] * 6, payload_kg=100.0,
                         dh_a_m=[10.0, -10.0, 10.0, -10.0, 10.0, -10.0]))


CORPUS = sorted((Path(__file__).parent / "corpus").glob("*.toml"))
"""Designs inside the ranges that once crashed the analysis (kept as regression cases)."""


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_designs_that_once_crashed_the_analysis(path: Path) -> None:
    assert len(CORPUS) >= 3
    _report(load(path))
