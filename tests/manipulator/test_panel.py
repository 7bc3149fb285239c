"""The studio's manipulator panel, driven through a recording stand-in for the session.

The stand-in's ``debounce`` either keeps the newest pending call per key until the
test runs it (:meth:`_Session.settle` — deterministic, no clocks) or, with
``real_timers``, is :meth:`studio.app.session.Session.debounce` itself (its debounce
thread; the test waits on the panel's draw condition with a timeout).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import studio.app.panels.manipulator as panel_module
from studio.app.debounce import Debouncer
from studio.app.panels import PANELS, load_panels
from studio.app.panels.manipulator import (
    DEBOUNCE_KEY,
    INFEASIBLE_RGB,
    LAYERS,
    OFF_STATUS,
    SAMPLES,
    ManipulatorPanel,
    cloud_layers,
    margin_colors,
    pose_tool_load,
)
from studio.app.session import Session
from studio.design import Design, load, with_changes
from studio.manipulator.report import manipulator_report
from studio.manipulator.workspace import workspace

PROTO = load("prototype")
HEAVY = with_changes(PROTO, "manipulator", payload_kg=3.0)
"""A payload at which the feasible share of the joint space changes with β."""
CLOUD = [f"/airframe/manipulator/{name}" for name in LAYERS]


class _Handle(SimpleNamespace):
    def __init__(self, **kw: Any) -> None:
        super().__init__(**{"visible": True, "callbacks": [], **kw})

    def on_update(self, fn: Any) -> Any:
        self.callbacks.append(fn)
        return fn

    def fire(self, value: Any) -> None:
        """The user sets ``value``: assign it and run the widget's callbacks."""
        self.value = value
        for fn in self.callbacks:
            fn(SimpleNamespace(target=self))

    def __enter__(self) -> _Handle:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


class _Gui:
    def add_folder(self, label: str) -> _Handle:
        return _Handle(label=label)

    def add_html(self, content: str) -> _Handle:
        return _Handle(content=content)

    def add_markdown(self, content: str) -> _Handle:
        return _Handle(content=content)

    def add_slider(self, label: str, lo: float, hi: float, step: float, value: float,
                   **kw: Any) -> _Handle:
        return _Handle(label=label, min=lo, max=hi, value=value)

    def add_vector3(self, label: str, value: tuple, **kw: Any) -> _Handle:
        return _Handle(label=label, value=value)

    def add_checkbox(self, label: str, value: bool, **kw: Any) -> _Handle:
        return _Handle(label=label, value=value, **kw)


class _Scene:
    def __init__(self) -> None:
        self.nodes: dict[str, _Handle] = {}

    def add_point_cloud(self, name: str, points: Any, colors: Any, **kw: Any) -> _Handle:
        self.nodes[name] = _Handle(points=points, colors=colors, **kw)
        return self.nodes[name]

    def add_icosphere(self, name: str, **kw: Any) -> _Handle:
        self.nodes[name] = _Handle(position=(0, 0, 0), **kw)
        return self.nodes[name]


class _Client:
    def __init__(self) -> None:
        self.flushes = 0

    @contextlib.contextmanager
    def atomic(self) -> Iterator[None]:
        yield

    def flush(self) -> None:
        self.flushes += 1


class _Session:
    def __init__(self, design: Design, *, real_timers: bool = False) -> None:
        self.design = design
        self.gui, self.scene, self.client = _Gui(), _Scene(), _Client()
        self.edits: list[dict[str, Any]] = []
        self.messages: list[str] = []
        self.syncs: list[Any] = []
        self.debounced: list[tuple[str, float]] = []
        self.pending: dict[str, Callable[[], None]] = {}
        self.real_timers = real_timers
        # What Session.debounce needs when it runs for real.
        self._debouncer = Debouncer()
        self._closed = False

    @contextlib.contextmanager
    def tab(self, label: str) -> Iterator[None]:
        assert label == "Arm"
        yield

    def guarded(self, fn: Any) -> Any:
        return fn

    def add_sync(self, fn: Any) -> None:
        self.syncs.append(fn)

    def edit(self, section: str, **changes: Any) -> bool:
        self.edits.append({"section": section, **changes})
        return True

    def show_message(self, slot: str, text: str, **kw: Any) -> None:
        self.messages.append(text)

    def debounce(self, key: str, fn: Callable[[], None], *, delay_s: float = 0.3) -> None:
        self.debounced.append((key, delay_s))
        if self.real_timers:
            Session.debounce(self, key, fn, delay_s=delay_s)  # type: ignore[arg-type]
        else:
            self.pending[key] = fn  # replaces (cancels) the older call with this key

    def settle(self) -> int:
        """Run the pending debounced calls, as their timers would once the drag settled."""
        calls = list(self.pending.values())
        self.pending.clear()
        for fn in calls:
            fn()
        return len(calls)

    def close(self) -> None:
        self._closed = True
        self._debouncer.close()


def _open(design: Design = PROTO, **kw: Any) -> tuple[_Session, ManipulatorPanel]:
    session = _Session(design, **kw)
    panel = ManipulatorPanel()
    panel.build(session)
    panel.update(session, design, None)
    return session, panel


def _show(session: _Session, design: Design, previous: Design, panel: ManipulatorPanel) -> None:
    session.design = design
    panel.update(session, design, previous)


def _tilted(design: Design, tilt_deg: float) -> Design:
    return with_changes(design, "airframe", tilt_deg=tilt_deg)


def _cloud_nodes(session: _Session) -> list[_Handle]:
    return [session.scene.nodes[name] for name in CLOUD]


@pytest.fixture
def sampled(monkeypatch: pytest.MonkeyPatch) -> list[Design]:
    """Designs the panel sampled a cloud of, in order (the real sampling still runs)."""
    calls: list[Design] = []
    real = panel_module.cloud_layers

    def counting(design: Design, **kw: Any) -> dict[str, Any]:
        calls.append(design)
        return real(design, **kw)

    monkeypatch.setattr(panel_module, "cloud_layers", counting)
    return calls


def test_panel_is_registered() -> None:
    assert "studio.app.panels.manipulator:ManipulatorPanel" in PANELS
    assert ManipulatorPanel in load_panels()


def test_margin_colours_run_yellow_to_blue() -> None:
    c = margin_colors(np.array([0.0, 0.25, 0.5, 0.9]))
    assert c[0].tolist() == [250, 210, 40] and c[1].tolist() == [40, 170, 90]
    assert c[2].tolist() == [40, 90, 200] and c[3].tolist() == c[2].tolist()
    narrow = margin_colors(np.array([0.38, 0.40, 0.42]), 0.38, 0.42)
    assert narrow[0].tolist() == [250, 210, 40] and narrow[2].tolist() == [40, 90, 200]


def test_layers_split_feasible_and_infeasible() -> None:
    layers = cloud_layers(HEAVY, samples=2000)
    ws = workspace(HEAVY, samples=2000)
    assert len(layers["tool_ok"][0]) == int(ws.feasible.sum()) > 0
    assert len(layers["tool_bad"][0]) == int((~ws.feasible).sum()) > 0
    assert layers["tool_bad"][1] == INFEASIBLE_RGB
    assert np.allclose(layers["cog_ok"][0], ws.composite_cog[ws.feasible])
    assert layers["samples"] == 2000


def test_default_view_samples_nothing_and_hides_the_cloud(
        monkeypatch: pytest.MonkeyPatch, sampled: list[Design]) -> None:
    started: list[str] = []
    real_start = threading.Thread.start

    def recording_start(self: threading.Thread) -> None:
        started.append(self.name)
        real_start(self)

    monkeypatch.setattr(threading.Thread, "start", recording_start)
    session, panel = _open()
    assert panel._show_cloud.label == "Show workspace cloud" and panel._show_cloud.value is False
    previous = PROTO
    for tilt in (31.0, 32.5, 34.0):  # a β drag
        design = _tilted(PROTO, tilt)
        _show(session, design, previous, panel)
        previous = design
    assert started == [] and session.debounced == [] and sampled == []
    assert not any(node.visible for node in _cloud_nodes(session))
    assert panel._status.content == OFF_STATUS
    # The cheap parts stay live: base wrench, hover status and the current composite CoG.
    report = manipulator_report(previous)
    assert f"{report['base_wrench'][2]:+.3f}" in panel._wrench.content
    assert f"margin {report['hover_margin']:.3f}" in panel._wrench.content
    marker = session.scene.nodes["/airframe/manipulator/cog_now"]
    assert marker.visible and marker.position == pytest.approx(report["composite_cog_m"])
    # The payload slider edits the design.
    panel._payload.fire(2.5)
    assert session.edits[-1] == {"section": "manipulator", "source": panel._payload,
                                 "key": "manipulator.payload_kg", "payload_kg": 2.5}
    # The tool force changes the hover status at this pose, still without sampling.
    panel._force.fire((0.0, 0.0, -40.0))
    feasible, margin = pose_tool_load(previous, (0.0, 0.0, -40.0))
    assert not feasible
    assert f"margin {margin:.3f}" in panel._wrench.content and "INFEASIBLE" in \
        panel._wrench.content.split("With the tool force")[1]
    assert started == [] and session.debounced == [] and sampled == []


def test_toggling_on_draws_the_cloud_and_off_hides_it(sampled: list[Design]) -> None:
    session, panel = _open(real_timers=True)  # the real Session.debounce, on its thread
    try:
        panel._show_cloud.fire(True)
        assert session.debounced == [(DEBOUNCE_KEY, 0.0)]  # a toggle does not wait
        assert panel.wait_drawn(1, timeout=60), "the cloud was not drawn"
        nodes = dict(zip(LAYERS, _cloud_nodes(session), strict=True))
        assert panel._counts["tool_ok"] + panel._counts["tool_bad"] == SAMPLES
        assert nodes["tool_ok"].visible and nodes["cog_ok"].visible
        expected = cloud_layers(PROTO)
        assert np.allclose(nodes["tool_ok"].points, expected["tool_ok"][0], atol=1e-6)
        assert np.array_equal(nodes["cog_ok"].colors, expected["cog_ok"][1])
        assert f"{SAMPLES:,} samples" in panel._status.content
        assert panel._show_tool.visible and panel._show_cog.visible
        # Off hides the nodes; on again with unchanged inputs shows the drawn cloud at once.
        panel._show_cloud.fire(False)
        assert not any(node.visible for node in _cloud_nodes(session))
        assert panel._status.content == OFF_STATUS and not panel._show_tool.visible
        panel._show_cloud.fire(True)
        assert nodes["tool_ok"].visible and len(sampled) == 1 and panel.draws == 1
        assert len(session.debounced) == 1
        # The per-layer boxes still pick layers.
        panel._show_cog.fire(False)
        assert nodes["tool_ok"].visible and not nodes["cog_ok"].visible
    finally:
        session.close()
        panel.close(session)


def test_a_burst_while_on_samples_once_for_the_last_design(
        monkeypatch: pytest.MonkeyPatch, sampled: list[Design]) -> None:
    session, panel = _open(HEAVY)
    panel._show_cloud.fire(True)
    assert session.settle() == 1 and panel.draws == 1 and sampled == [HEAVY]
    previous = HEAVY
    burst = [_tilted(HEAVY, 30.0 + 0.5 * k) for k in range(1, 11)]
    for design in burst:
        _show(session, design, previous, panel)
        previous = design
    # Every change went through the one debounce key; nothing was sampled during the drag.
    assert [key for key, _ in session.debounced[1:]] == [DEBOUNCE_KEY] * len(burst)
    assert all(delay > 0 for _, delay in session.debounced[1:])
    assert sampled == [HEAVY] and "sampling" in panel._status.content
    assert session.settle() == 1
    assert sampled == [HEAVY, burst[-1]] and panel.draws == 2
    expected, first = cloud_layers(burst[-1]), cloud_layers(burst[0])
    assert len(expected["tool_ok"][0]) != len(first["tool_ok"][0])  # the check can tell them apart
    assert panel._counts == {name: len(expected[name][0]) for name in LAYERS}
    ok = session.scene.nodes[CLOUD[0]]
    assert np.array_equal(ok.colors, expected["tool_ok"][1])
    # The same inputs again: nothing to sample.
    _show(session, burst[-1], burst[-2], panel)
    assert session.settle() == 0


def test_latest_request_wins(monkeypatch: pytest.MonkeyPatch) -> None:
    session, panel = _open(HEAVY)
    panel._show_cloud.fire(True)
    newer = _tilted(HEAVY, 35.0)
    real = panel_module.cloud_layers

    def slow_with_a_change_meanwhile(design: Design, **kw: Any) -> dict[str, Any]:
        if design is HEAVY:  # the user moves on while this cloud is being sampled
            _show(session, newer, HEAVY, panel)
        return real(design, **kw)

    monkeypatch.setattr(panel_module, "cloud_layers", slow_with_a_change_meanwhile)
    assert session.settle() == 1
    assert panel.draws == 0 and panel.samplings == 1  # the stale cloud was dropped
    assert not any(node.visible for node in _cloud_nodes(session))
    assert session.settle() == 1 and panel.draws == 1
    assert panel._counts["tool_ok"] == len(real(newer)["tool_ok"][0])
    # Switching off while a sampling is pending drops it too.
    _show(session, HEAVY, newer, panel)
    panel._show_cloud.fire(False)
    assert session.settle() == 1 and panel.draws == 1
    assert not any(node.visible for node in _cloud_nodes(session))


def test_heavy_payload_marks_infeasible_in_red_and_no_arm_hides_all() -> None:
    session, panel = _open(with_changes(PROTO, "manipulator", payload_kg=4.0))
    panel._show_cloud.fire(True)
    session.settle()
    bad = session.scene.nodes["/airframe/manipulator/tool_bad"]
    assert panel._counts["tool_bad"] > 0 and bad.visible
    assert np.all(bad.colors == INFEASIBLE_RGB)
    assert "hover INFEASIBLE" in panel._wrench.content
    # A tool force while the cloud is on asks for a new cloud once it settles.
    panel._force.fire((-5.0, 0.0, 0.0))
    assert session.pending and "With the tool force (-5, +0, +0) N" in panel._wrench.content
    bare = load("quad-x")
    _show(session, bare, PROTO, panel)
    assert session.settle() == 1 and panel.draws == 1  # the pending cloud was dropped
    assert not any(n.visible for n in session.scene.nodes.values())
    assert panel._folder.visible is False
    panel.close(session)
