"""Pinning a reference design A and redo (studio.app.state.DesignState).

The pin is drawn with the accepted design B but is not part of the undo history: undo and
redo change B and leave A pinned, a new change clears redo, and (un)pinning redraws even
though B did not change — with :attr:`DesignState.rendering_reference` inside the render
callback telling which A belongs to the design being drawn.
"""

from __future__ import annotations

import pytest

from studio.app.state import DesignState
from studio.design import Design, load_preset, with_changes


@pytest.fixture
def proto() -> Design:
    return load_preset("prototype")


def tilt(design: Design, beta: float) -> Design:
    return with_changes(design, "airframe", tilt_deg=beta)


def quiet(design: Design) -> DesignState:
    return DesignState(design, render=lambda d, p: None)


def test_pin_is_not_an_undo_step(proto: Design) -> None:
    state = quiet(proto)
    assert state.reference is None
    d35 = tilt(proto, 35.0)
    assert state.propose(d35)
    assert state.pin(d35)
    assert state.reference == d35
    d40 = tilt(proto, 40.0)
    assert state.propose(d40)
    # Undo goes back over the edit, not over the pin.
    assert state.undo() == d35
    assert state.reference == d35
    assert state.undo() == proto
    assert state.reference == d35
    assert not state.can_undo and state.undo() is None
    assert state.reference == d35


def test_undo_right_after_pin_returns_the_design_before_the_last_edit(proto: Design) -> None:
    state = quiet(proto)
    d35 = tilt(proto, 35.0)
    state.propose(d35)
    state.pin(d35)
    assert state.undo() == proto
    assert state.design == proto and state.reference == d35


def test_redo_takes_undone_changes_again(proto: Design) -> None:
    state = quiet(proto)
    d35, d40 = tilt(proto, 35.0), tilt(proto, 40.0)
    state.propose(d35)
    state.propose(d40)
    assert not state.can_redo and state.redo() is None
    state.pin(proto)
    state.undo()
    state.undo()
    assert state.design == proto and state.can_redo
    seq = state.seq
    assert state.redo() == d35
    assert state.seq == seq + 1
    assert state.redo() == d40
    assert state.design == d40 and not state.can_redo and state.redo() is None
    assert state.reference == proto
    # Redo is undoable again.
    assert state.undo() == d35


def test_a_new_change_clears_redo(proto: Design) -> None:
    state = quiet(proto)
    state.propose(tilt(proto, 35.0))
    state.undo()
    assert state.can_redo
    d50 = tilt(proto, 50.0)
    assert state.propose(d50)
    assert not state.can_redo and state.redo() is None
    assert state.design == d50
    assert state.undo() == proto


def test_an_unchanged_proposal_keeps_redo(proto: Design) -> None:
    state = quiet(proto)
    state.propose(tilt(proto, 35.0))
    state.undo()
    assert not state.propose(proto)
    assert state.can_redo


def test_pin_same_returns_false_and_keeps_seq(proto: Design) -> None:
    state = quiet(proto)
    seq = state.seq
    assert not state.pin(None)  # nothing pinned yet
    assert state.seq == seq
    assert state.pin(proto)
    assert state.seq == seq + 1
    assert not state.pin(load_preset("prototype"))  # equal design, another object
    assert state.seq == seq + 1
    assert state.pin(None)
    assert state.seq == seq + 2 and state.reference is None
    assert not state.can_undo  # pinning never made an undo step


def test_pin_and_unpin_redraw_although_the_design_did_not_change(proto: Design) -> None:
    calls: list[tuple[Design, Design | None, Design | None]] = []
    holder: list[DesignState] = []

    def render(design: Design, previous: Design | None) -> None:
        calls.append((design, previous, holder[0].rendering_reference))

    state = DesignState(proto, render=render)
    holder.append(state)
    state.start()
    try:
        assert state.wait_shown(timeout=10.0)
        assert len(calls) == 1 and calls[0] == (proto, None, None)
        assert state.shown_reference is None

        reference = tilt(proto, 45.0)
        assert state.pin(reference)
        assert state.wait_shown(timeout=10.0)
        assert len(calls) == 2
        design, previous, drawn_reference = calls[1]
        assert design == proto and previous == proto  # B did not change
        assert drawn_reference == reference
        assert state.shown_reference == reference and state.shown == proto
        assert state.shown_seq == state.seq

        # Pinning the same design again draws nothing.
        seq, renders = state.seq, state.renders
        assert not state.pin(tilt(proto, 45.0))
        assert state.seq == seq
        assert state.wait_shown(timeout=2.0)
        assert state.renders == renders and len(calls) == 2

        # An edit of B is drawn with A still pinned.
        state.propose(tilt(proto, 20.0))
        assert state.wait_shown(timeout=10.0)
        assert len(calls) == 3
        assert calls[2][0].airframe.tilt_deg == 20.0 and calls[2][2] == reference

        # Undo is drawn with A still pinned too.
        state.undo()
        assert state.wait_shown(timeout=10.0)
        assert len(calls) == 4 and calls[3][0] == proto and calls[3][2] == reference

        assert state.pin(None)
        assert state.wait_shown(timeout=10.0)
        assert len(calls) == 5
        assert calls[4][0] == proto and calls[4][2] is None
        assert state.shown_reference is None and state.rendering_reference is None
    finally:
        state.close()
