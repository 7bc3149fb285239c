"""The rotor table of a free layout, headless: CSV out and back, rows added and removed, and
the widgets of a session (class → free, a pasted CSV, a row edited, undo)."""

from __future__ import annotations

import re
from html import unescape
from typing import Any

import numpy as np
import pytest

from studio.app.rotor_table import (
    REVERSE_LABEL,
    added,
    parse_reverse,
    removed,
    rotors_csv,
    rotors_from_csv,
    table_html,
    with_rotors,
)
from studio.app.session import Session
from studio.design import DesignError, Problem, load_preset
from studio.geometry import as_free, rotor_geometry


def test_the_csv_of_any_design_gives_its_rotors_back() -> None:
    for name in ("prototype", "cube-omni", "lynchpin-6dof"):
        d = load_preset(name)
        back = with_rotors(d, rotors_from_csv(rotors_csv(d)))
        g, h = rotor_geometry(d), rotor_geometry(back)
        np.testing.assert_allclose(h.positions_m, g.positions_m, atol=1e-9)
        np.testing.assert_allclose(h.axes, g.axes, atol=1e-9)
        for key in ("spin", "reversible", "motor_number"):
            assert np.array_equal(getattr(h, key), getattr(g, key)), key
        np.testing.assert_allclose(h.thrust_coeff, g.thrust_coeff, rtol=1e-9)


def test_the_csv_keeps_reverse_coefficients() -> None:
    import dataclasses

    from studio.design import validate

    cube = load_preset("cube-omni")
    rotors = list(cube.rotors)
    rotors[1] = dataclasses.replace(rotors[1], reverse_thrust_coeff=5e-06,
                                    reverse_drag_coeff=9e-08)
    d = validate(dataclasses.replace(cube, rotors=tuple(rotors)))
    text = rotors_csv(d)
    assert text.splitlines()[0].endswith("reverse_thrust_coeff,reverse_drag_coeff")
    back = with_rotors(d, rotors_from_csv(text))
    assert back.rotors[1].reverse_thrust_coeff == 5e-06
    assert back.rotors[1].reverse_drag_coeff == 9e-08
    assert all(r.reverse_thrust_coeff is None for k, r in enumerate(back.rotors) if k != 1)


def test_a_pasted_csv_without_header_or_with_semicolons_is_read() -> None:
    rows = ["0.3;0;0;0;0;1;1", "-0.15;0.26;0;0;0;1;-1", "-0.15;-0.26;0;0;0;1;1"]
    specs = rotors_from_csv("\n".join(rows))
    assert [s.spin for s in specs] == [1, -1, 1] and specs[1].position_m == (-0.15, 0.26, 0.0)
    spreadsheet = "x_m\ty_m\tz_m\taxis_x\taxis_y\taxis_z\tspin\treversible\n" + "\n".join(
        r.replace(";", "\t") + "\ttrue" for r in rows)
    assert all(s.reversible for s in rotors_from_csv(spreadsheet))


@pytest.mark.parametrize(("text", "fragment"), [
    ("", "one row per rotor"),
    ("0.3,0,0,0,0,1,1\n0.1,0,0,0,0,1,1", "from 3 to 16 rows"),
    ("0.3,0,0,0,0,1,1\nabc,0,0,0,0,1,1\n0,0.3,0,0,0,1,x", "CSV row 2, x_m"),
    ("x_m,y_m,z_m,axis_x,axis_y,axis_z,spin,colour\n1,1,1,1,1,1,1,red", "CSV header"),
    ("0.3,0,0,0,0,1,1,maybe\n0,0.3,0,0,0,1,1\n0,-0.3,0,0,0,1,1", "true or false"),
    ("0.3,0,0,0,0,1,1,false,1,nan\n0,0.3,0,0,0,1,1\n0,-0.3,0,0,0,1,1", "a finite number"),
])
def test_bad_csv_is_refused_naming_the_row_and_column(text: str, fragment: str) -> None:
    with pytest.raises(DesignError) as info:
        rotors_from_csv(text)
    assert fragment in str(info.value)


def test_rows_added_and_removed_keep_the_motor_numbers_one_to_n() -> None:
    d = load_preset("cube-omni")
    more = added(d, 2)
    g = rotor_geometry(more)
    assert g.rotor_count == 9 and sorted(g.motor_number.tolist()) == list(range(1, 10))
    assert g.motor_number[3] == 9 and g.spin[3] == -rotor_geometry(d).spin[2]
    fewer = removed(more, 0)
    h = rotor_geometry(fewer)
    assert h.rotor_count == 8 and sorted(h.motor_number.tolist()) == list(range(1, 9))
    with pytest.raises(DesignError):
        removed(removed(removed(with_rotors(d, d.rotors[:4]), 0), 0), 0)  # at least 3 rotors


def test_the_table_escapes_and_lists_every_rotor() -> None:
    text = table_html(load_preset("lynchpin-6dof"))
    assert text.count("<tr") == 7 and "CCW ↺" in text and "b 7.728e-06" in text


def _refusal(session: Session) -> str:
    return " ".join(unescape(re.sub(r"<[^>]+>", "", session.message("refusal") or "")).split())


def test_a_session_edits_a_free_layout_through_its_rotor_table(tab: tuple[Any, Session]
                                                                ) -> None:
    _client, session = tab
    controls, table = session.controls, session.controls.rotor_table
    assert not table.folder.visible
    controls._set_orientation("free")
    assert session.design.free
    assert session.design.rotors == as_free(load_preset("prototype")).rotors
    assert table.folder.visible and not controls.tilt.visible and not controls.span.visible
    assert session.state.wait_shown()
    # a pasted CSV (a tri with one reversible rotor)
    with session.syncing_widgets():
        table.csv.value = ("x_m,y_m,z_m,axis_x,axis_y,axis_z,spin,reversible\n"
                           "0.3,0,0,0,0,1,1,false\n-0.15,0.26,0,0,0.1,1,-1,true\n"
                           "-0.15,-0.26,0,0,-0.1,1,1,false\n")
    table._apply_csv()
    d = session.design
    assert d.airframe.rotor_count == 3 and [r.reversible for r in d.rotors] == [False, True, False]
    assert table.row.options == ("1", "2", "3")
    # one row edited: a motor number already taken is refused, naming the key
    with session.syncing_widgets():
        table.row.value = "2"
    table._show_row()
    with session.syncing_widgets():
        table.motor.value = 1
    table._apply_row()
    assert "motor number once" in _refusal(session) and session.design == d
    with session.syncing_widgets():
        table.motor.value = 2
        table.position.value = (-0.2, 0.3, 0.05)
    table._apply_row()
    assert session.design.rotors[1].position_m == (-0.2, 0.3, 0.05)
    assert session.undo() and session.design == d
    # back to a class: the seed's circle with an even rotor count
    controls._set_orientation("S1")
    assert not session.design.free and session.design.airframe.rotor_count == 4
    assert not table.folder.visible and controls.tilt.visible


@pytest.mark.parametrize(("text", "want"), [
    ("", None), ("  ", None), ("5e-6, 9e-8", (5e-6, 9e-8)), ("5e-6;9e-8", (5e-6, 9e-8)),
    ("5e-6,", (5e-6, None)), (", 9e-8", (None, 9e-8)),
])
def test_the_reverse_field_reads_two_numbers_or_nothing(text: str, want: Any) -> None:
    assert parse_reverse(text, 1) == want


@pytest.mark.parametrize("text", ["x, 1", "1, 2, 3", "5e-6", ",", "nan, 1", "1, inf"])
def test_a_bad_reverse_field_names_the_row_the_text_and_what_is_allowed(text: str) -> None:
    problem = parse_reverse(text, 1)
    assert isinstance(problem, Problem)
    assert problem.key == f"rotors[2] {REVERSE_LABEL}" and problem.value == text
    assert "two numbers b_r, d_r" in problem.allowed


def test_the_row_editor_edits_a_reversible_rotors_reverse_coefficients(
        tab: tuple[Any, Session]) -> None:
    _client, session = tab
    controls, table = session.controls, session.controls.rotor_table
    controls._set_orientation("free")
    with session.syncing_widgets():
        table.csv.value = ("x_m,y_m,z_m,axis_x,axis_y,axis_z,spin,reversible\n"
                           "0.3,0,0,0,0,1,1,false\n-0.15,0.26,0,0,0.1,1,-1,true\n"
                           "-0.15,-0.26,0,0,-0.1,1,1,false\n")
    table._apply_csv()
    with session.syncing_widgets():
        table.row.value = "2"
    table._show_row()
    assert table.reverse.value == ""  # none yet: the forward b, d
    with session.syncing_widgets():
        table.reverse.value = "5e-06, 9e-08"
    table._apply_row()
    spec = session.design.rotors[1]
    assert (spec.reverse_thrust_coeff, spec.reverse_drag_coeff) == (5e-06, 9e-08)
    assert "b_r 5e-06" in unescape(table_html(session.design))
    table._show_row()
    assert table.reverse.value == "5e-06, 9e-08"
    # out of range: refused by the design's validation, naming the key; nothing changes
    before = session.design
    with session.syncing_widgets():
        table.reverse.value = "-1e-6, 9e-08"
    table._apply_row()
    assert "reverse_thrust_coeff" in _refusal(session) and session.design == before
    # not numbers: refused naming the field
    with session.syncing_widgets():
        table.reverse.value = "fast, slow"
    table._apply_row()
    assert f"rotors[2] {REVERSE_LABEL}" in _refusal(session) and session.design == before
    # unticking Reversible drops them, and says so
    with session.syncing_widgets():
        table.reverse.value = "5e-06, 9e-08"
        table.reversible.value = False
    table._apply_row()
    spec = session.design.rotors[1]
    assert not spec.reversible and spec.reverse_thrust_coeff is None
    assert "reverse coefficients were left out" in (session.message("refusal") or "")
