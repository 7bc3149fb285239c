"""Inputs never lie (issue 13), without a browser: typed fields commit whole values,
scientific notation, refusals naming the field in its units, no Python values in
messages, edited designs renamed, every download carrying the design hash."""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from html import unescape
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.app.downloads import design_file_name, download_payload, single_file_name
from studio.app.entries import (
    Entry,
    EntryEditor,
    FieldProblem,
    FieldUnits,
    field_refusal,
    format_number,
    parse_number,
    unfinished,
)
from studio.app.server import StudioServer
from studio.app.session import Session
from studio.app.state import DesignState, edited_name, name_after_edit
from studio.design import DesignError, load_preset, with_changes
from studio.design.limits import NAME_MAX_CHARS, name_ok
from studio.exports.bundle import bundle_name

from .fake_client import fake_session

PYTHON_REPRS = re.compile(r"\bNone\b|\bTrue\b|\bFalse\b|\{'|'\}|\[\'|array\(")


# -- parsing ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "value"), [
    ("1e9", 1e9), ("2.5E-3", 2.5e-3), (" 3.188 ", 3.188), ("\u22121", -1.0), ("-0.5", -0.5),
    ("95", 95.0), ("1e-3", 1e-3), (".5", 0.5)])
def test_numbers_are_read_as_written(text: str, value: float) -> None:
    assert parse_number(text, label="Mass m (kg)") == value


@pytest.mark.parametrize("text", ["abc", "", "  ", "1e", "1_000", "nan", "inf", "-Infinity",
                                  "1e999", "1,5", "19 kg", "0x10"])
def test_other_text_is_refused_naming_the_field(text: str) -> None:
    with pytest.raises(DesignError) as info:
        parse_number(text, label="Mass m (kg)", key="body.mass_kg")
    message = str(info.value)
    assert message.startswith("Mass m (kg) = ")
    assert "body.mass_kg" in message
    assert not PYTHON_REPRS.search(message)


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_shown_numbers_read_back_exactly_enough(x: float) -> None:
    shown = format_number(x)
    assert parse_number(shown, label="x") == pytest.approx(x, rel=1e-11, abs=0.0)


# -- the commit logic ------------------------------------------------------------------------

class _Handle:
    def __init__(self) -> None:
        self.value = ""


def _editor(applied: list[tuple[str, str]], *, idle_s: float = 60.0) -> tuple[EntryEditor,
                                                                             Entry, Entry]:
    editor = EntryEditor(guard=lambda fn: fn, idle_s=idle_s)
    a = editor.add(Entry(_Handle(), FieldUnits("A", None), lambda d: "",
                         lambda t: applied.append(("A", t))))
    b = editor.add(Entry(_Handle(), FieldUnits("B", None), lambda d: "",
                         lambda t: applied.append(("B", t))))
    return editor, a, b


def test_keystrokes_apply_only_the_whole_text_on_commit() -> None:
    applied: list[tuple[str, str]] = []
    editor, a, _b = _editor(applied)
    for prefix in ("9", "95"):
        editor.typed(a, prefix)
    assert applied == []  # nothing half-typed became a design
    editor.commit(a)
    editor.commit(a)  # a second Enter with nothing new typed does nothing
    assert applied == [("A", "95")]
    editor.close()


def test_using_another_field_commits_the_one_left() -> None:
    applied: list[tuple[str, str]] = []
    editor, a, b = _editor(applied)
    editor.typed(a, "4")
    editor.typed(a, "40")
    editor.typed(b, "1")
    assert applied == [("A", "40")]
    editor.commit_all()
    assert applied == [("A", "40"), ("B", "1")]
    editor.close()


def test_a_field_commits_itself_when_idle() -> None:
    applied: list[tuple[str, str]] = []
    editor, a, _b = _editor(applied, idle_s=0.05)
    editor.typed(a, "3")
    deadline = time.monotonic() + 10
    while not applied and time.monotonic() < deadline:
        time.sleep(0.01)
    assert applied == [("A", "3")]
    editor.close()


def test_a_pause_in_unfinished_text_commits_nothing() -> None:
    applied: list[tuple[str, str]] = []
    editor, a, _b = _editor(applied, idle_s=0.05)
    for text in ("", "0.", "1e", "1e-", "-", "90,"):
        assert unfinished(text)
        editor.typed(a, text)
        time.sleep(0.2)
        assert applied == [] and a.pending == text  # still waiting for the rest
    editor.commit(a)  # Enter (or leaving the field) commits even unfinished text
    assert applied == [("A", "90,")]
    assert not unfinished("0.8") and not unfinished("1e-3")
    editor.close()


# -- refusals in the user's terms ------------------------------------------------------------

def test_refused_b_lists_only_b_in_its_own_units() -> None:
    design = load_preset("prototype")
    units = FieldUnits("b (µN·s²/rad²)", "rotor.thrust_coeff", derived=("rotor.drag_coeff",),
                       allowed=lambda _d: "from 0.0001 to 1e+07 µN·s²/rad²")
    with pytest.raises(DesignError) as info:
        with_changes(design, "rotor", thrust_coeff=-1e-6, drag_coeff=-1.555e-8)
    assert {p.key for p in info.value.problems} == {"rotor.thrust_coeff", "rotor.drag_coeff"}
    restated = field_refusal(info.value, units, "-1", design)
    (line,) = [str(p) for p in restated.problems]
    assert line == ("b (µN·s²/rad²) = -1: from 0.0001 to 1e+07 µN·s²/rad² "
                    "(rotor.thrust_coeff)")


# -- the studio's sessions ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def studio() -> Iterator[StudioServer]:
    server = StudioServer(load_preset("prototype"), host="127.0.0.1", port=0, panels=[])
    yield server
    server.stop()


@pytest.fixture
def session(studio: StudioServer) -> Iterator[Session]:
    with fake_session(studio) as (_, sess):
        yield sess


def entry(session: Session, label: str) -> Entry:
    (found,) = [e for e in session.controls.entries.entries if e.units.label == label]
    return found


def type_keys(session: Session, label: str, text: str, *, enter: bool = True) -> None:
    """Type ``text`` one key at a time (as the browser sends it), then press Enter."""
    e = entry(session, label)
    for k in range(min(1, len(text)), len(text) + 1):  # "" = the field emptied
        with session.syncing_widgets():  # the browser's copy of the text
            e.handle.value = text[:k]
        session.controls.entries.typed(e, text[:k])
    if enter:
        session.controls.entries.commit(e)


def refusal_text(session: Session) -> str:
    html = session.message("refusal") or ""
    return " ".join(unescape(re.sub(r"<[^>]+>", "", html)).split())


def test_typing_95_never_applies_9(session: Session) -> None:
    before = session.design
    seq = session.state.seq
    type_keys(session, "β exact (°)", "95")
    assert session.design == before and session.state.seq == seq  # 9° was never a design
    assert not session.state.can_undo
    text = refusal_text(session)
    assert "β exact (°): 95 refused — the design is unchanged, β exact (°) stays 30" in text
    assert "β exact (°) = 95: a number of degrees with 0 <= β < 90" in text
    assert entry(session, "β exact (°)").handle.value == "30"  # back to the accepted value


def test_the_field_being_typed_into_is_never_overwritten(session: Session) -> None:
    type_keys(session, "β exact (°)", "40", enter=False)  # typing, not committed yet
    type_keys(session, "Mass m (kg)", "4", enter=False)  # leaving β: β commits
    assert session.design.airframe.tilt_deg == 40.0
    assert entry(session, "Mass m (kg)").handle.value == "4"  # the new key is kept
    assert session.edit("airframe", cross_span_m=0.8)  # a change made elsewhere
    assert entry(session, "Mass m (kg)").handle.value == "4"
    session.controls.entries.commit(entry(session, "Mass m (kg)"))  # Enter
    assert session.design.body.mass_kg == 4.0  # what the field showed is what applied
    assert entry(session, "Mass m (kg)").handle.value == "4"


def test_1e9_in_mass_is_a_billion_and_refused(session: Session) -> None:
    before = session.design
    type_keys(session, "Mass m (kg)", "1e9")
    assert session.design == before
    text = refusal_text(session)
    assert "Mass m (kg) = 1e9: a mass in kg from 0.01 to 1000 (body.mass_kg)" in text
    assert "19" not in text
    assert entry(session, "Mass m (kg)").handle.value == "3.188"
    type_keys(session, "Mass m (kg)", "2.5e0")
    assert session.design.body.mass_kg == 2.5
    assert entry(session, "Mass m (kg)").handle.value == "2.5"  # shown as accepted


def test_text_is_refused_and_a_new_outcome_replaces_a_stale_refusal(session: Session) -> None:
    type_keys(session, "Mass m (kg)", "-1")
    assert "Mass m (kg)" in refusal_text(session)
    type_keys(session, "Cross-span L (m)", "abc")
    text = refusal_text(session)
    assert "Cross-span L (m) = \"abc\": a number such as" in text
    assert "Mass" not in text  # the stale refusal about another field is gone
    assert entry(session, "Cross-span L (m)").handle.value == \
        format_number(session.design.airframe.cross_span_m)
    type_keys(session, "Cross-span L (m)", "0.7")
    assert session.message("refusal") is None and session.design.airframe.cross_span_m == 0.7


def test_refused_b_names_b_in_micro_units_only(session: Session) -> None:
    type_keys(session, "b (µN·s²/rad²)", "-1")
    text = refusal_text(session)
    assert "b (µN·s²/rad²) = -1: from 0.0001 to 10000000 µN·s²/rad² (rotor.thrust_coeff)" in text
    assert "drag_coeff" not in text and "N·s²/rad², from 1e-10" not in text
    type_keys(session, "d/b (mm)", "5000")
    assert "d/b (mm) = 5000: from 0.1 to 1000 mm" in refusal_text(session)


@pytest.mark.parametrize(("label", "text"), [
    ("β exact (°)", "95"), ("Mass m (kg)", "abc"), ("ω_max (rad/s)", "0"),
    ("b (µN·s²/rad²)", "-1"), ("Comparator L_j (m)", "nan"), ("d/b (mm)", "")])
def test_refusals_show_no_python_values(session: Session, label: str, text: str) -> None:
    type_keys(session, label, text)
    message = refusal_text(session)
    assert label in message
    assert not PYTHON_REPRS.search(message), message


def test_an_edited_preset_gets_its_own_name(session: Session) -> None:
    start = session.design
    type_keys(session, "β exact (°)", "31")
    edited = session.design
    assert edited.name == "prototype-edited" and edited.airframe.tilt_deg == 31.0
    assert bundle_name(edited).startswith("prototype-edited-")
    type_keys(session, "β exact (°)", "30")
    assert session.design == start  # back to the start design: back to its name
    assert session.undo() and session.design == edited


def test_edited_names_fit_the_name_limit() -> None:
    long = "p" * NAME_MAX_CHARS
    assert edited_name(long) == "p" * (NAME_MAX_CHARS - 7) + "-edited"
    assert name_ok(edited_name(long)) and edited_name("a-edited") == "a-edited"
    design = with_changes(load_preset("prototype"), None, name=long)
    changed = with_changes(design, "airframe", tilt_deg=40.0)
    assert name_after_edit(changed, design, design).name == edited_name(long)


def test_loading_keeps_the_loaded_name() -> None:
    state = DesignState(load_preset("prototype"), render=lambda d, p: None)
    state.propose(lambda d: with_changes(d, "airframe", tilt_deg=20.0), key="β")
    assert state.design.name == "prototype-edited"
    state.propose(load_preset("hexa-x"), key=None)
    assert state.design.name == "hexa-x"


@pytest.mark.parametrize("fmt", ["mixer", "px4", "urdf", "apm", "sitl"])
def test_every_download_carries_the_design_hash(fmt: str) -> None:
    design = with_changes(load_preset("prototype"), None, name="prototype-edited")
    name, _content = download_payload(design, fmt)
    assert name.startswith(bundle_name(design)), name
    assert design_file_name(design) == f"{bundle_name(design)}.toml"


def test_single_files_are_named_like_the_bundle() -> None:
    design = load_preset("prototype")
    prefix = bundle_name(design)
    assert single_file_name(design, "fmu", "prototype.fmu") == f"{prefix}.fmu"
    assert single_file_name(design, "urdf", "prototype.urdf") == f"{prefix}.urdf"
    assert single_file_name(design, "px4", "airframe.params") == \
        f"{prefix}-px4-airframe.params"
    assert single_file_name(design, "x", "prototypes.txt") == f"{prefix}-x-prototypes.txt"




@pytest.mark.parametrize(("section", "changes"), [
    ("airframe", {"spin_q1": True}), ("rotor", {"thrust_coeff": None}),
    ("airframe", {"alpha_deg": (90.0, None)}), ("body", {"mass_kg": {"kg": 3}})])
def test_design_refusals_in_the_page_show_no_python_values(session: Session, section: str,
                                                           changes: dict[str, Any]) -> None:
    assert not session.edit(section, **changes)
    message = refusal_text(session)
    assert "refused" in message
    assert not PYTHON_REPRS.search(message), message


_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.sampled_from(["thrust_coeff", "b", "x y"]), inner, max_size=3),
    max_leaves=10)


@settings(max_examples=150, deadline=None)
@given(_VALUES)
def test_no_value_is_ever_shown_as_python(value: Any) -> None:
    line = str(FieldProblem("Mass m (kg)", value, "a mass", design_key="body.mass_kg"))
    assert not PYTHON_REPRS.search(line), line
    assert line.startswith("Mass m (kg) = ") and line.endswith(": a mass (body.mass_kg)")


def test_a_refused_dropdown_shows_the_accepted_option_again(session: Session) -> None:
    from studio.app.controls import ALPHA_OPTIONS

    controls = session.controls
    accepted = ALPHA_OPTIONS[session.design.airframe.alpha_sign]
    with session.syncing_widgets():  # what the browser shows after the user's choice
        controls.alpha_sign.value = ALPHA_OPTIONS[-session.design.airframe.alpha_sign]
    controls._edit("airframe", controls.alpha_sign, alpha_sign=3)  # refused by validation
    assert "refused" in refusal_text(session)
    assert controls.alpha_sign.value == accepted
