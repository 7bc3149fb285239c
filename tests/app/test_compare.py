"""Compare two designs in a real session (no browser): what each panel draws for the
pinned design A, that A is derived once per pin (editing B does not derive A again),
that the pin survives undo, redo, presets and swap, belongs to its tab, and that both
designs can be exported."""

from __future__ import annotations

import time
import zipfile
from io import BytesIO
from typing import Any

import numpy as np
import pytest
from viser import _messages

from studio.app import compare as compare_module
from studio.app.compare import CompareControls
from studio.app.downloads import DESIGN_CHOICES, download_payload
from studio.app.panels import constraints as constraints_module
from studio.app.panels import efficiency as efficiency_module
from studio.app.panels.airframe import AirframePanel
from studio.app.panels.constraints import ConstraintsPanel
from studio.app.panels.efficiency import REFERENCE_SERIES, EfficiencyPanel
from studio.app.panels.readouts import ReadoutsPanel
from studio.app.server import StudioServer
from studio.app.session import Session
from studio.app.tables import table_text
from studio.design import load_preset, loads, with_changes
from studio.exports.bundle import bundle_name

from .fake_client import FakeClient, panel_of, wait_until

PROTOTYPE = load_preset("prototype")


@pytest.fixture
def session(tab: tuple[FakeClient, Session]) -> Session:
    return tab[1]


_panel = panel_of


def _tilt(sess: Session, beta: float) -> None:
    assert sess.propose(lambda d: with_changes(d, "airframe", tilt_deg=beta), key=f"t{beta}")
    assert sess.state.wait_shown()


def _series(plot: Any, label: str) -> np.ndarray:
    labels = [s["label"] for s in plot.series]
    return np.asarray(plot.data[labels.index(label)], dtype=float)


def test_every_panel_draws_a_behind_b_and_forgets_it_on_unpin(session: Session) -> None:
    efficiency = _panel(session, EfficiencyPanel)
    constraints = _panel(session, ConstraintsPanel)
    airframe = _panel(session, AirframePanel)
    readouts = _panel(session, ReadoutsPanel)
    plain = {name: len(plot.series) for name, plot in efficiency._plots.items()}
    session.pin()
    assert session.state.wait_shown()
    _tilt(session, 45.0)
    assert session.reference == PROTOTYPE and session.design.airframe.tilt_deg == 45.0
    for name, plot in efficiency._plots.items():  # A's series first, drawn behind B's
        assert len(plot.series) == plain[name] + len(REFERENCE_SERIES[name])
        assert len(plot.data) == len(plot.series)
        assert plot.series[1]["label"] == REFERENCE_SERIES[name][0]["label"]
        assert all(len(d) == len(plot.data[0]) for d in plot.data)
    # A's marker sits at A's β with A's ε_τ; B's at 45°
    x = np.asarray(efficiency.torque_plot.data[0])
    a_mark = _series(efficiency.torque_plot, "A's design (grey dot)")
    b_mark = _series(efficiency.torque_plot, "this design (black dot)")
    assert x[np.isfinite(a_mark)].tolist() == [30.0]
    assert x[np.isfinite(b_mark)].tolist() == [45.0]
    a_curve = _series(efficiency.torque_plot, "A: ε_τx=ε_τy, A's sign relation (grey, dash-dot)")
    assert a_curve[x == 30.0][0] == pytest.approx(a_mark[x == 30.0][0], rel=1e-12)
    # the force polygon chart carries A's outline (same n, same signs: the same polygon)
    a_poly = _series(constraints.force_plot, "A's force polygon")
    b_poly = _series(constraints.force_plot, "force polygon")
    assert np.isfinite(a_poly).any()
    np.testing.assert_allclose(a_poly, b_poly, equal_nan=True)
    # the hover-force chart: A (β = 30°) has less forward force than B (β = 45°)
    grid = np.asarray(constraints.hover_plot.data[0])
    a_hover = _series(constraints.hover_plot, "A's forces at hover thrust")
    b_hover = _series(constraints.hover_plot, "forces at hover thrust")
    assert grid[np.isfinite(a_hover)].max() < grid[np.isfinite(b_hover)].max()
    # 3D: A's force-set outline at B's scale, the ghost airframe, the Readouts' table
    a_outline = constraints.force_set.reference_node
    assert a_outline is not None and a_outline.visible
    assert airframe.ghost is not None and airframe.ghost.visible
    rows = {r[0]: r[1:] for r in table_text(readouts.compare.content) if len(r) == 4}
    assert rows["tilt β (°)"][:2] == ["30", "45"]
    assert readouts.only_differences.visible
    assert "compared with A = prototype" in session._status.content

    session.unpin()
    assert session.state.wait_shown()
    assert session.reference is None
    assert {name: len(plot.series) for name, plot in efficiency._plots.items()} == plain
    assert airframe.ghost is None and not constraints.force_set.reference_node.visible
    assert readouts.compare.content == "" and not readouts.only_differences.visible
    assert not np.isfinite(_series(constraints.force_plot, "A's force polygon")).any()


def test_a_is_derived_once_per_pin(session: Session, monkeypatch: pytest.MonkeyPatch) -> None:
    """While A stays pinned, edits of B never derive A again (A's series, slices and
    outlines are kept), so pinning does not double the redraw cost."""
    derived: list[Any] = []
    curves = efficiency_module.efficiency_curves
    slices = constraints_module.attitude_slice

    def counting_curves(design: Any, **kw: Any) -> Any:
        derived.append(("curves", design))
        return curves(design, **kw)

    def counting_slice(design: Any, yaw: float) -> Any:
        derived.append(("slice", design))
        return slices(design, yaw)

    monkeypatch.setattr(efficiency_module, "efficiency_curves", counting_curves)
    monkeypatch.setattr(constraints_module, "attitude_slice", counting_slice)
    start = with_changes(PROTOTYPE, "airframe", tilt_deg=33.0)
    assert session.propose(start)
    assert session.state.wait_shown()
    derived.clear()
    session.pin()
    assert session.state.wait_shown()
    assert ("curves", start) in derived and ("slice", start) in derived  # A, at the pin
    derived.clear()
    for beta in (34.0, 35.5, 37.0, 38.5, 40.0):
        _tilt(session, beta)
    assert [d for _, d in derived if d == start] == []  # A is never derived again
    assert sum(kind == "curves" for kind, _ in derived) == 5  # B's curves, once per edit


def test_pin_survives_undo_redo_presets_and_swap(session: Session) -> None:
    session.pin()
    _tilt(session, 40.0)
    assert session.undo() and session.state.wait_shown()
    assert session.pinned == PROTOTYPE and session.design.airframe.tilt_deg == 30.0
    assert session.redo() and session.state.wait_shown()
    assert session.design.airframe.tilt_deg == 40.0 and session.pinned == PROTOTYPE
    assert not session.redo()  # nothing more to redo
    b = session.design
    assert session.swap() and session.state.wait_shown()
    assert session.design == PROTOTYPE and session.pinned == b
    assert session.reference == b  # drawn with the swapped pin
    assert session.undo() and session.state.wait_shown()  # undo the swap's design change
    assert session.design == b and session.pinned == b
    controls = session.controls
    assert session.propose(load_preset("dodeca-x"), key=None)
    assert session.state.wait_shown()
    assert session.pinned == b and session.reference == b
    assert "A</b> = prototype-edited" in controls.compare.status.content


def test_pin_is_per_tab(studio: StudioServer) -> None:
    first, second = FakeClient(studio.url), None
    try:
        (one,) = studio.wait_for_sessions(1)
        assert one.state.wait_shown(timeout=60)
        one.pin()
        second = FakeClient(studio.url)
        other = next(s for s in studio.wait_for_sessions(2) if s is not one)
        assert other.state.wait_shown(timeout=60)
        assert one.pinned == PROTOTYPE and other.pinned is None and other.reference is None
    finally:
        for client in (first, second):
            if client is not None:
                client.close()
        deadline = time.monotonic() + 20
        while studio.sessions and time.monotonic() < deadline:
            time.sleep(0.02)


def test_both_designs_can_be_exported(session: Session,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    session.pin()
    _tilt(session, 42.0)
    downloads = session.controls.downloads
    assert downloads.which.visible
    assert downloads.chosen_design() == session.design  # B by default
    downloads.which.value = DESIGN_CHOICES[1]
    assert downloads.chosen_design() == PROTOTYPE
    name, content = download_payload(downloads.chosen_design(), "apm")
    assert name.startswith(bundle_name(PROTOTYPE))
    with zipfile.ZipFile(BytesIO(content)) as archive:
        assert archive.namelist()
    sent: list[tuple[str, bytes]] = []
    monkeypatch.setattr(session.client, "send_file_download",
                        lambda name, data, **_kw: sent.append((name, data)))
    controls: CompareControls = session.controls.compare
    controls.download()
    ((file_name, data),) = sent
    assert file_name == f"{bundle_name(PROTOTYPE)}.toml"
    assert loads(data.decode("utf-8")) == PROTOTYPE
    session.unpin()
    assert not downloads.which.visible and downloads.chosen_design() == session.design
    assert compare_module.pinned_html(None) in controls.status.content


def test_a_lessons_comparison_pins_the_step_and_shows_the_other(session: Session) -> None:
    """A lesson step with a side-by-side design: "Show the comparison" pins the step's
    design as A and makes the other one B, so every tab shows both."""
    from studio.app.panels.learn import LearnPanel
    from studio.lessons import shipped_lessons

    learn = _panel(session, LearnPanel)
    lesson, index = next((x, i) for x in shipped_lessons() for i, s in enumerate(x.steps)
                         if s.compare is not None)
    learn.pick.value = learn.pick.options[[x.id for x in learn.lessons].index(lesson.id)]
    learn._pick()
    learn.go(index)
    step = lesson.steps[index]
    assert session.design == step.design and session.pinned is None
    learn.show_compare()
    assert session.state.wait_shown()
    assert session.pinned == step.design and session.design == step.compare
    assert session.reference == step.design
    readouts = _panel(session, ReadoutsPanel)
    assert f"A = {step.design.name}" in readouts.compare.content
    assert session.undo() and session.design == step.design  # B back, A still pinned
    assert session.pinned == step.design


def _trigger(client: FakeClient, label: str) -> None:
    uuid = client.labelled(label, message_type="RegisterCommandMessage")["uuid"]
    client.send(_messages.CommandTriggerMessage(uuid=uuid))


def test_command_palette_pins_undoes_redoes_and_unpins(
        tab: tuple[FakeClient, Session]) -> None:
    client, sess = tab
    _trigger(client, "Pin as A")
    assert wait_until(lambda: sess.pinned == PROTOTYPE)
    _tilt(sess, 41.0)
    _trigger(client, "Undo last change")
    assert wait_until(lambda: sess.design == PROTOTYPE)
    _trigger(client, "Redo")
    assert wait_until(lambda: sess.design.airframe.tilt_deg == 41.0)
    assert sess.pinned == PROTOTYPE
    _trigger(client, "Swap A ↔ B")
    assert wait_until(lambda: sess.design == PROTOTYPE and sess.pinned is not None
                  and sess.pinned.airframe.tilt_deg == 41.0)
    _trigger(client, "Unpin A")
    assert wait_until(lambda: sess.pinned is None)


def test_every_preset_draws_against_a_pinned_one(session: Session) -> None:
    """Any pair of designs can be compared — other rotor counts, a parallel (under-actuated)
    A with no force polygon or force set, or such a B: every panel draws (no panel message)
    and the table pairs the rotors of both."""
    from studio.design import preset_names

    parallel = with_changes(PROTOTYPE, "airframe", tilt_deg=0.0)
    readouts = _panel(session, ReadoutsPanel)
    for a in (parallel, load_preset("dodeca-x"), PROTOTYPE):
        assert session.propose(a) or session.design == a
        session.pin()
        for b in (parallel, *(load_preset(n) for n in preset_names())):
            if b == a:
                continue
            assert session.propose(b)
            assert session.state.wait_shown()
            assert not [slot for slot in session._box.slots() if slot.startswith(("panel:",
                                                                                   "render"))]
            keys = [r[0] for r in table_text(readouts.compare.content)]
            n = max(a.airframe.rotor_count, b.airframe.rotor_count)
            assert f"rotor {n} hover speed (rad/s)" in keys


def test_chart_ranges_hold_the_pinned_curves(session: Session) -> None:
    """A pinned A with a much larger span has higher ε_τ and isocline points than B: the
    charts' y ranges hold A's series too (nothing of A is cut off)."""
    wide = with_changes(PROTOTYPE, "airframe", cross_span_m=1.6)
    assert session.propose(wide)
    session.pin()
    assert session.propose(PROTOTYPE)
    assert session.state.wait_shown()
    efficiency = _panel(session, EfficiencyPanel)
    # (ε_n and the isoclines grow without bound towards β = 90°: the ranges cut those off)
    for plot, label in ((efficiency.torque_plot,
                         "A: ε_τx=ε_τy, A's sign relation (grey, dash-dot)"),
                        (efficiency.torque_plot, "A's design (grey dot)"),
                        (efficiency.yaw_plot, "A: ε_τz, A's sign relation (grey, dash-dot)"),
                        (efficiency.iso_plot, "A's design (β, L) (grey dot)")):
        assert np.nanmax(_series(plot, label)) <= plot.scales["y"]["range"][1], label
    a_curve = _series(efficiency.torque_plot, "A: ε_τx=ε_τy, A's sign relation (grey, dash-dot)")
    b_curve = _series(efficiency.torque_plot, "ε_τx=ε_τy, sgn α = −q₁ (solid)")
    assert np.nanmax(a_curve) > 1.5 * np.nanmax(b_curve)
    assert np.nanmax(b_curve) < 0.5 * efficiency.torque_plot.scales["y"]["range"][1]
