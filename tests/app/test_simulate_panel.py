"""The Simulate panel: its helpers and job without a browser, the panel on a real viser
server's scene (no browser), then one run in Chromium."""

from __future__ import annotations

import contextlib
import io
import itertools
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from studio.app.panels.simulate import (
    SimulatePanel,
    chart_data,
    decimate,
    sample_at,
    verdict_html,
)
from studio.app.sim_runs import SimulationJob
from studio.design import load, with_changes
from studio.scenarios import run_scenario

from .conftest import open_studio


def test_decimate_keeps_ends_and_bounds_the_count():
    assert decimate(10, 600).tolist() == list(range(10))
    k = decimate(10_001, 600)
    assert k[0] == 0 and k[-1] == 10_000 and len(k) <= 600
    assert np.all(np.diff(k) > 0)


def test_sample_at_clamps_and_picks_the_previous_sample():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    assert sample_at(t, -1.0) == 0
    assert sample_at(t, 0.15) == 1
    assert sample_at(t, 0.2) == 2
    assert sample_at(t, 9.0) == 3


def test_chart_data_and_verdict():
    result = run_scenario(load("prototype"), "gust", duration_s=6.0)
    data = chart_data(result)
    n = result.sim.t.size
    assert len(data["position"]) == 7 and len(data["attitude"]) == 7
    assert len(data["rotors"]) == 1 + 6 + 2 and len(data["wrench"]) == 7
    assert all(a.shape == data["position"][0].shape for a in data["rotors"])
    assert data["position"][0][-1] == result.sim.t[-1] and len(data["position"][0]) <= min(n, 600)
    np.testing.assert_allclose(data["rotors"][-1], 750.0)
    page = verdict_html(result)
    assert "data-passed='true'" in page and "PASSED" in page and "max_tilt_deg" in page
    assert "earlier version" in verdict_html(result, stale=True)


def test_job_runs_in_the_background_and_can_be_cancelled():
    job = SimulationJob(load("prototype"), "seed-6.3", 5.0).start()
    assert job.done.wait(60)
    assert job.error is None and job.result is not None and job.result.passed
    assert job.progress == 1.0
    slow = SimulationJob(load("prototype"), "cog-estimation", 600.0)
    slow.cancel()  # cancelled before its first progress report
    slow.start()
    assert slow.done.wait(60)
    assert slow.result is None and slow.error == "cancelled"
    refused = SimulationJob(load("hexa-x"), "forward-saturation", None).start()
    assert refused.done.wait(60)
    assert "fully-actuated" in (refused.error or "")


class _ServerSession:
    """The part of :class:`~studio.app.session.Session` the panel uses, on a real viser
    server's (broadcast) GUI and scene, so node creation is viser's own."""

    def __init__(self, server: Any, design: Any) -> None:
        self.gui, self.scene, self.design = server.gui, server.scene, design
        self._tabs = server.gui.add_tab_group()
        self.added: list[str] = []
        """Names passed to every ``scene.add_*`` call (recorded by :meth:`record_adds`)."""

    @contextlib.contextmanager
    def tab(self, label: str) -> Iterator[Any]:
        with self._tabs.add_tab(label) as handle:
            yield handle

    def guarded(self, fn: Any) -> Any:
        return fn

    def record_adds(self, monkeypatch: pytest.MonkeyPatch) -> None:
        """Record the node name of every ``scene.add_*`` call from now on."""
        for attr in dir(type(self.scene)):
            if not attr.startswith("add_"):
                continue
            original = getattr(self.scene, attr)

            def add(*args: Any, _original: Any = original, **kwargs: Any) -> Any:
                self.added.append(str(args[0] if args else kwargs.get("name")))
                return _original(*args, **kwargs)

            monkeypatch.setattr(self.scene, attr, add)


@pytest.fixture
def server_session() -> Iterator[_ServerSession]:
    import viser

    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield _ServerSession(server, load("prototype"))
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()


def _vehicle_nodes(names: list[str]) -> list[str]:
    return [n for n in names if n.startswith("/simulate/vehicle")]


def test_design_changes_without_playback_create_no_scene_nodes(
        server_session: _ServerSession, monkeypatch: pytest.MonkeyPatch) -> None:
    s = server_session
    proto = s.design
    panel = SimulatePanel()
    panel.build(s)
    panel.update(s, proto, None)
    s.record_adds(monkeypatch)
    tilted = with_changes(proto, "airframe", tilt_deg=proto.airframe.tilt_deg + 3.0)
    wider = with_changes(tilted, "airframe", cross_span_m=proto.airframe.cross_span_m + 0.05)
    octa = load("octa-x")
    designs = [proto, tilted, wider, octa, proto]
    for previous, design in itertools.pairwise(designs):
        s.design = design
        panel.update(s, design, previous)
    assert s.added == []
    # With a result shown but not played back: its paths are drawn, no vehicle, and
    # geometry changes still add nothing.
    result = run_scenario(proto, "translate-flat", duration_s=4.0)
    panel._show(result)
    assert set(s.added) - {"/simulate"} == {"/simulate/path", "/simulate/ref"}  # + ancestor
    s.added.clear()
    for previous, design in itertools.pairwise(designs):
        s.design = design
        panel.update(s, design, previous)
    assert s.added == []
    assert panel._vehicle is not None and not panel._vehicle.drawn
    assert "earlier version" not in panel.verdict.content  # the last design is the flown one
    panel.update(s, tilted, proto)
    assert "earlier version" in panel.verdict.content
    panel.close(s)


def test_playback_vehicle_is_drawn_once_edited_in_place_and_hidden_after_playback(
        server_session: _ServerSession, monkeypatch: pytest.MonkeyPatch) -> None:
    s = server_session
    proto = s.design
    panel = SimulatePanel()
    panel.build(s)
    panel.update(s, proto, None)
    s.record_adds(monkeypatch)
    result = run_scenario(proto, "translate-flat", duration_s=4.0)
    panel._show(result)
    vehicle = panel._vehicle
    assert vehicle is not None and not vehicle.visible
    # Scrubbing shows the flown design at the simulated pose, creating its nodes once.
    panel.time_slider.value = 2.0
    panel._scrub()
    assert vehicle.visible and len(vehicle.rotors) == 6
    i = sample_at(result.sim.t, 2.0)
    np.testing.assert_allclose(vehicle.root.position, result.sim.states[i, 0:3], atol=1e-9)
    assert len(_vehicle_nodes(s.added)) == 1 + 1 + 2 * 6  # frame, hub, 6 × (frame, disc)
    # Playing to the end at 10× moves it to the final pose, then hides it.
    s.added.clear()
    panel.speed.value = "10×"
    panel._toggle_play()
    deadline = time.time() + 20
    while time.time() < deadline and panel._playing.is_set():
        time.sleep(0.02)
    assert not panel._playing.is_set() and not vehicle.visible
    # viser skips a pose within np.allclose of the last one sent (rtol 1e-5)
    np.testing.assert_allclose(vehicle.root.position, result.sim.states[-1, 0:3], rtol=1e-4,
                               atol=1e-6)
    assert panel.time_slider.value == pytest.approx(result.sim.t[-1], abs=0.01)
    # A new result of another design: the same nodes are edited in place (8 rotors: only the
    # two extra rotors are added), and a run hides the vehicle until it is played back.
    octa = load("octa-x")
    panel._show(run_scenario(octa, "translate-flat", duration_s=4.0))
    panel._pose_at(0.5)
    assert _vehicle_nodes(s.added) == [f"/simulate/vehicle/rotor_{k}{part}" for k in (7, 8)
                                       for part in ("", "/disc")]
    assert vehicle.visible and len(vehicle.rotors) == 8
    panel._show(result)
    assert not vehicle.visible
    panel._pose_at(0.5)
    assert len(vehicle.rotors) == 6 and vehicle.visible
    panel.close(s)


def _panel(studio: Any) -> SimulatePanel:
    session = studio.wait_for_sessions(1)[0]
    return next(p for p in session.panels if isinstance(p, SimulatePanel))


@pytest.mark.browser
def test_run_plot_and_play_back_in_the_browser(browser: Any, studio: Any) -> None:
    page_info = open_studio(browser, studio.url)
    page = page_info.page
    try:
        page.get_by_role("tab", name="Simulate").click()
        run = page.get_by_role("button", name="Run")
        run.wait_for(state="visible")  # the tab's panel is shown
        run.click()
        page.wait_for_selector("#simulate-verdict[data-passed]", timeout=90_000)
        assert page.locator("#simulate-verdict").get_attribute("data-passed") == "true"
        assert page.get_by_text("Rotor speeds (rad/s) with limits", exact=False).count() >= 1
        panel = _panel(studio)
        result = panel._result
        assert result is not None and result.name == "seed-6.3"
        end = result.sim.states[-1, 0:3]
        panel.speed.value = "10×"
        page.get_by_role("button", name="Play").click()
        deadline = time.time() + 30
        while time.time() < deadline and not panel._playing.is_set():
            time.sleep(0.05)  # the click reaches the server
        while time.time() < deadline and panel._playing.is_set():
            time.sleep(0.05)  # 8 s of flight at 10× take 0.8 s
        assert not panel._playing.is_set()
        assert panel.time_slider.value == pytest.approx(result.sim.t[-1], abs=0.01)
        vehicle = panel._vehicle
        assert vehicle is not None and vehicle.drawn and not vehicle.visible  # hidden at the end
        # viser skips a pose within np.allclose of the last one sent (rtol 1e-5)
        np.testing.assert_allclose(vehicle.root.position, end, rtol=1e-4, atol=1e-6)
        # an edit after the run marks the results as stale
        session = studio.wait_for_sessions(1)[0]
        assert session.edit("body", mass_kg=3.3)
        page.wait_for_selector(".simulate-stale", timeout=30_000)
        assert page_info.errors == []
    finally:
        page.close()
