"""Session logic without a browser: undo, refusal, coalescing (studio.app.state)."""

from __future__ import annotations

import threading

import pytest

from studio.app.state import DesignState
from studio.design import Design, DesignError, load_preset, with_changes


@pytest.fixture
def proto() -> Design:
    return load_preset("prototype")


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def tilt(design: Design, beta: float) -> Design:
    return with_changes(design, "airframe", tilt_deg=beta)


def test_propose_accepts_and_refusal_keeps_previous(proto: Design) -> None:
    state = DesignState(proto, render=lambda d, p: None)
    assert state.propose(lambda d: tilt(d, 35.0), key="tilt")
    assert state.design.airframe.tilt_deg == 35.0
    seq = state.seq
    with pytest.raises(DesignError) as err:
        state.propose(lambda d: tilt(d, 95.0), key="tilt")
    assert err.value.problems[0].key == "airframe.tilt_deg"
    assert state.design.airframe.tilt_deg == 35.0
    assert state.seq == seq
    # An unchanged design is not a change (no undo entry, no redraw).
    assert not state.propose(lambda d: tilt(d, 35.0), key="tilt")
    assert state.seq == seq


def test_undo_restores_each_previous_design(proto: Design) -> None:
    clock = Clock()
    state = DesignState(proto, render=lambda d, p: None, clock=clock, merge_window_s=0.5)
    state.propose(lambda d: tilt(d, 20.0), key="tilt")
    clock.t = 10.0
    state.propose(lambda d: with_changes(d, "body", mass_kg=4.0), key="mass")
    clock.t = 20.0
    state.propose(lambda d: tilt(d, 25.0), key="tilt")
    assert state.undo().airframe.tilt_deg == 20.0
    assert state.design.body.mass_kg == 4.0
    assert state.undo().body.mass_kg == proto.body.mass_kg
    assert state.undo() == proto
    assert state.undo() is None
    assert state.design == proto


def test_a_slider_drag_is_one_undo_step(proto: Design) -> None:
    clock = Clock()
    state = DesignState(proto, render=lambda d, p: None, clock=clock, merge_window_s=0.5)
    for k, beta in enumerate((31.0, 32.0, 33.0, 34.0)):
        clock.t = 0.1 * k
        state.propose(lambda d, b=beta: tilt(d, b), key="airframe.tilt_deg")
    assert state.design.airframe.tilt_deg == 34.0
    assert state.undo() == proto
    # A pause longer than the window starts a new step.
    clock.t = 5.0
    state.propose(lambda d: tilt(d, 40.0), key="airframe.tilt_deg")
    clock.t = 6.0
    state.propose(lambda d: tilt(d, 41.0), key="airframe.tilt_deg")
    assert state.undo().airframe.tilt_deg == 40.0


def test_reset_is_undoable(proto: Design) -> None:
    state = DesignState(proto, render=lambda d, p: None, merge_window_s=0.0)
    state.propose(lambda d: tilt(d, 10.0), key="a")
    assert state.reset()
    assert state.design == proto
    assert state.undo().airframe.tilt_deg == 10.0


def test_worker_coalesces_a_fast_drag_and_shows_the_last_value(proto: Design) -> None:
    rendered: list[float] = []
    gate = threading.Event()
    busy = threading.Event()

    def render(design: Design, previous: Design | None) -> None:
        if rendered:  # every redraw after the first is slow
            busy.set()
            gate.wait(5.0)
        rendered.append(design.airframe.tilt_deg)

    state = DesignState(proto, render=render, merge_window_s=0.0)
    state.start()
    try:
        assert state.wait_shown(timeout=5.0)
        state.propose(lambda d: tilt(d, 31.0), key="t")
        assert busy.wait(5.0)  # the 31° redraw is running (and blocked)
        for beta in (32.0, 33.0, 34.0, 35.0, 36.0):
            state.propose(lambda d, b=beta: tilt(d, b), key="t")
        gate.set()
        assert state.wait_shown(timeout=5.0)
    finally:
        state.close()
    assert rendered[0] == 30.0 and rendered[-1] == 36.0
    # 31° was being drawn while 32…35° arrived: those were dropped, 36° drawn once.
    assert rendered == [30.0, 31.0, 36.0]
    assert state.shown == state.design


def test_worker_survives_a_failing_render(proto: Design) -> None:
    errors: list[BaseException] = []
    calls: list[float] = []

    def render(design: Design, previous: Design | None) -> None:
        calls.append(design.airframe.tilt_deg)
        if design.airframe.tilt_deg == 40.0:
            raise RuntimeError("boom")

    state = DesignState(proto, render=render, on_error=errors.append, merge_window_s=0.0)
    state.start()
    try:
        state.propose(lambda d: tilt(d, 40.0), key="t")
        assert state.wait_shown(timeout=5.0)
        state.propose(lambda d: tilt(d, 41.0), key="t")
        assert state.wait_shown(timeout=5.0)
    finally:
        state.close()
    assert [str(e) for e in errors] == ["boom"]
    assert calls[-1] == 41.0
    assert state.records[-1].seq == state.seq


def test_session_debounce_runs_once_after_the_drag_settles() -> None:
    """``Session.debounce`` (used by panels for expensive work) fires once, for the last call."""
    from studio.app.session import Session

    calls: list[int] = []

    from studio.app.debounce import Debouncer

    class Stub:  # just what Session.debounce needs
        def __init__(self) -> None:
            self._debouncer = Debouncer()
            self._closed = False

        def guarded(self, fn: object) -> object:
            return fn

    stub = Stub()
    for k in range(5):
        Session.debounce(stub, "work", lambda k=k: calls.append(k), delay_s=0.05)  # type: ignore[arg-type]
    deadline = threading.Event()
    deadline.wait(0.4)
    assert calls == [4]
    stub._debouncer.close()


def test_accept_check_refuses_before_anything_changes(proto: Design) -> None:
    """A design the ``accept`` check refuses (the session derives every panel there) leaves
    design, sequence and undo untouched; the next acceptable one goes through."""
    from studio.design import Problem

    def accept(design: Design) -> None:
        if design.airframe.tilt_deg == 33.0:
            raise DesignError([Problem("redraw (Test)", "boom", "cannot be drawn")])

    rendered: list[Design] = []
    state = DesignState(proto, render=lambda d, p: rendered.append(d), accept=accept)
    assert state.propose(lambda d: tilt(d, 20.0), key="tilt")
    seq, undo = state.seq, state.can_undo
    with pytest.raises(DesignError, match="redraw"):
        state.propose(lambda d: tilt(d, 33.0), key="tilt")
    assert state.design.airframe.tilt_deg == 20.0 and state.seq == seq
    assert state.can_undo == undo
    with pytest.raises(DesignError):
        state.propose(tilt(proto, 33.0))
    assert state.undo() == proto
    assert state.undo() is None
