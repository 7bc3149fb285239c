"""The studio's manipulator panel, driven through a recording stand-in for the session."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from studio.app.panels import PANELS, load_panels
from studio.app.panels.manipulator import (
    INFEASIBLE_RGB,
    SAMPLES,
    ManipulatorPanel,
    cloud_layers,
    margin_colors,
)
from studio.design import load, with_changes
from studio.manipulator.report import manipulator_report
from studio.manipulator.workspace import workspace

PROTO = load("prototype")


class _Handle(SimpleNamespace):
    def __init__(self, **kw: Any) -> None:
        super().__init__(**{"visible": True, "callbacks": [], **kw})

    def on_update(self, fn: Any) -> Any:
        self.callbacks.append(fn)
        return fn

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
        return _Handle(label=label, value=value)


class _Scene:
    def __init__(self) -> None:
        self.nodes: dict[str, _Handle] = {}

    def add_point_cloud(self, name: str, points: Any, colors: Any, **kw: Any) -> _Handle:
        self.nodes[name] = _Handle(points=points, colors=colors, **kw)
        return self.nodes[name]

    def add_icosphere(self, name: str, **kw: Any) -> _Handle:
        self.nodes[name] = _Handle(position=(0, 0, 0), **kw)
        return self.nodes[name]


class _Session:
    def __init__(self, design: Any) -> None:
        self.design = design
        self.gui, self.scene = _Gui(), _Scene()
        self.edits: list[dict[str, Any]] = []
        self.messages: list[str] = []
        self.syncs: list[Any] = []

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


def _wait(panel: ManipulatorPanel, name: str = "tool_ok") -> None:
    for _ in range(400):
        if panel._counts:
            return
        time.sleep(0.01)
    raise AssertionError("the workspace thread did not report")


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
    heavy = with_changes(PROTO, "manipulator", payload_kg=3.0)
    layers = cloud_layers(heavy, samples=2000)
    ws = workspace(heavy, samples=2000)
    assert len(layers["tool_ok"][0]) == int(ws.feasible.sum()) > 0
    assert len(layers["tool_bad"][0]) == int((~ws.feasible).sum()) > 0
    assert layers["tool_bad"][1] == INFEASIBLE_RGB
    assert np.allclose(layers["cog_ok"][0], ws.composite_cog[ws.feasible])


def test_panel_draws_cloud_and_wrench_and_edits_payload() -> None:
    session = _Session(PROTO)
    panel = ManipulatorPanel()
    panel.build(session)
    panel.update(session, PROTO, None)
    _wait(panel)
    nodes = session.scene.nodes
    ok, bad = nodes["/airframe/manipulator/tool_ok"], nodes["/airframe/manipulator/tool_bad"]
    assert panel._counts["tool_ok"] + panel._counts["tool_bad"] == SAMPLES
    assert ok.visible and len(ok.points) == panel._counts["tool_ok"]
    report = manipulator_report(PROTO)
    assert f"{report['base_wrench'][2]:+.3f}" in panel._wrench.content
    assert nodes["/airframe/manipulator/cog_now"].position == pytest.approx(
        report["composite_cog_m"])
    # The payload slider edits the design.
    panel._payload.value = 2.5
    panel._payload.callbacks[0](SimpleNamespace(target=panel._payload))
    assert session.edits[-1] == {"section": "manipulator", "source": panel._payload,
                                 "key": "manipulator.payload_kg", "payload_kg": 2.5}
    # A heavy payload marks configurations infeasible in red.
    heavy = with_changes(PROTO, "manipulator", payload_kg=4.0)
    session.design = heavy
    panel._counts = {}
    panel.update(session, heavy, PROTO)
    _wait(panel)
    assert panel._counts["tool_bad"] > 0 and bad.visible
    assert np.all(bad.colors == INFEASIBLE_RGB)
    # A design without an arm hides everything.
    bare = load("quad-x")
    session.design = bare
    panel.update(session, bare, heavy)
    assert not any(n.visible for n in nodes.values())
    panel.close(session)
