"""The design model: presets, TOML round trip, validation messages."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.design import (
    DesignError,
    design_hash,
    dumps,
    load,
    load_preset,
    loads,
    preset_names,
    save,
    with_changes,
)
from studio.design.render import render_value

PROTOTYPE_TOML = dumps(load_preset("prototype"))


def _edit(path: str, value: object) -> str:
    """Prototype TOML text with one key replaced (``path`` = "section.key")."""
    data = tomllib.loads(PROTOTYPE_TOML)
    section, key = path.split(".")
    data[section][key] = value
    import tomli_w

    return tomli_w.dumps(data)


def _problems(text: str) -> list[str]:
    with pytest.raises(DesignError) as info:
        loads(text)
    return [str(p) for p in info.value.problems]


def test_presets_cover_the_issue() -> None:
    names = set(preset_names())
    assert {"prototype", "quad-x", "hexa-x", "octa-x", "deca-x", "dodeca-x"} <= names
    assert {f"fa-hex-alpha-{a}-{s}" for a in ("pos", "neg") for s in ("ccw", "cw")} <= names


def test_prototype_matches_the_seed() -> None:
    d = load("prototype")
    a = d.airframe
    assert (a.rotor_count, a.orientation_class, a.tilt_deg) == (6, "S1", 30.0)
    assert (a.alpha_sign, a.spin_q1) == (1, -1)
    assert (a.cross_span_m, a.comparator_span_m) == (0.7024, 0.55)
    assert d.body.mass_kg == 3.188
    assert d.rotor.max_speed_rad_s == 750.0
    assert d.drag_to_thrust_m == pytest.approx(0.01555, rel=1e-12)


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_round_trips(name: str) -> None:
    d = load_preset(name)
    again = loads(dumps(d))
    assert again == d
    assert design_hash(again) == design_hash(d)


def test_save_is_atomic_and_loadable(tmp_path) -> None:
    target = save(load("prototype"), tmp_path / "sub" / "mine.toml")
    assert load(target) == load("prototype")
    assert [p.name for p in target.parent.iterdir()] == ["mine.toml"]


@pytest.mark.parametrize(
    ("path", "value", "fragment"),
    [
        ("airframe.rotor_count", 5, "even integer from 4 to 12"),
        ("airframe.rotor_count", 14, "even integer from 4 to 12"),
        ("airframe.rotor_count", 6.0, "even integer from 4 to 12"),
        ("airframe.tilt_deg", 90.0, "0 <= β < 90"),
        ("airframe.tilt_deg", -1.0, "0 <= β < 90"),
        ("airframe.tilt_deg", "30", "0 <= β < 90"),
        ("airframe.alpha_sign", 0, "+1 or -1"),
        ("airframe.spin_q1", 2, "+1 (rotor 1 CW) or -1 (rotor 1 CCW)"),
        ("airframe.orientation_class", "S3", "one of J, K1"),
        ("airframe.cross_span_m", 0.0, "a length in metres from 0.05 to 10"),
        ("rotor.thrust_coeff", -3e-5, "from 1e-10 to 10"),
        ("rotor.max_speed_rad_s", 0, "ω_max in rad/s, from 1 to 10000"),
        ("body.mass_kg", 0.0, "a mass in kg from 0.01 to 1000"),
        ("body.inertia_kg_m2", [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], "symmetric positive-definite"),
        ("body.inertia_kg_m2", [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "symmetric positive-definite"),
        ("body.inertia_kg_m2", [[1, 0], [0, 1]], "3×3"),
        ("body.cog_offset_m", [0.0, 0.0], "3 lengths"),
    ],
)
def test_bad_value_names_key_value_and_allowed(path: str, value: object, fragment: str) -> None:
    problems = _problems(_edit(path, value))
    assert len(problems) == 1
    assert problems[0].startswith(f"{path} = {render_value(value)}")
    assert fragment in problems[0]


def test_every_problem_is_reported_at_once() -> None:
    data = tomllib.loads(PROTOTYPE_TOML)
    data["airframe"]["rotor_count"] = 7
    data["rotor"]["drag_coeff"] = 0
    data["body"]["mass_kg"] = -2
    data["airframe"]["colour"] = "red"
    del data["rotor"]["inertia_kg_m2"]
    import tomli_w

    problems = _problems(tomli_w.dumps(data))
    keys = sorted(p.split(" = ")[0] for p in problems)
    assert keys == [
        "airframe.colour",
        "airframe.rotor_count",
        "body.mass_kg",
        "rotor.drag_coeff",
        "rotor.inertia_kg_m2",
    ]
    assert any("unknown key; allowed keys: rotor_count" in p for p in problems)
    assert any("(missing)" in p and "required" in p for p in problems)


def test_toml_syntax_error_reports_its_line() -> None:
    text = PROTOTYPE_TOML.replace("tilt_deg = 30.0", "tilt_deg = = 30.0")
    line = text.splitlines().index("tilt_deg = = 30.0") + 1
    (problem,) = _problems(text)
    assert "not valid TOML" in problem
    assert f"line {line}" in problem


def test_missing_table_and_name() -> None:
    data = tomllib.loads(PROTOTYPE_TOML)
    del data["body"]
    del data["name"]
    import tomli_w

    problems = _problems(tomli_w.dumps(data))
    assert any(p.startswith("body") and "required table [body]" in p for p in problems)
    assert any(p.startswith("name") for p in problems)


def test_per_rotor_lists_must_match_rotor_count_and_class() -> None:
    data = tomllib.loads(PROTOTYPE_TOML)
    data["airframe"]["orientation_class"] = "Q1"
    data["airframe"]["alpha_deg"] = [90, -90, 90]
    import tomli_w

    (problem,) = _problems(tomli_w.dumps(data))
    assert problem.startswith("airframe.alpha_deg = [90.0, -90.0, 90.0]")
    assert "rotor_count = 6" in problem
    data["airframe"]["orientation_class"] = "S1"
    data["airframe"]["alpha_deg"] = [90, -90, 90, -90, 90, -90]
    (problem,) = _problems(tomli_w.dumps(data))
    assert "classes other than S1" in problem


def test_unknown_preset_lists_the_valid_ones() -> None:
    with pytest.raises(DesignError) as info:
        load("protoype")
    assert "prototype" in str(info.value)


def test_with_changes_validates_and_keeps_the_original() -> None:
    d = load("prototype")
    with pytest.raises(DesignError) as info:
        with_changes(d, "airframe", tilt_deg=95.0)
    assert "airframe.tilt_deg" in str(info.value)
    assert d.airframe.tilt_deg == 30.0
    changed = with_changes(d, "body", inertia_kg_m2=[[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.2]])
    hash(changed)  # lists are frozen into tuples: designs stay hashable
    assert changed.body.inertia_kg_m2[2][2] == 0.2


@settings(max_examples=40, deadline=None)
@given(
    n=st.sampled_from([4, 6, 8, 10, 12]),
    tilt=st.floats(0.0, 89.9),
    sign=st.sampled_from([-1, 1]),
    span=st.floats(0.1, 3.0),
)
def test_random_valid_designs_round_trip(n: int, tilt: float, sign: int, span: float) -> None:
    d = with_changes(load("prototype"), "airframe", rotor_count=n, tilt_deg=tilt, spin_q1=sign,
                     cross_span_m=span)
    assert loads(dumps(d)) == d
    assert dataclasses.replace(d) == d
