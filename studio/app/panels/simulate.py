"""The Simulate panel: run a scenario of :mod:`studio.scenarios` without freezing the page,
plot its results (seed Fig 6.12–6.14) and play the flight back in the 3D scene.

Tab "Simulate": scenario picker, duration, Run (the simulation runs on a thread of its
own and reports through a progress bar; Cancel stops it), a verdict with the key numbers,
playback controls (Play/Pause, speed 1×–10×, a time slider to scrub) and uPlot charts of
position, attitude, rotor speeds with their limits and the rotor wrench.

Scene tree (per client)::

    /simulate/vehicle               moved to the simulated pose during playback
    /simulate/vehicle/hub, rotor_i  a translucent copy of the flown airframe (spin colours)
    /simulate/path, /simulate/ref   flown path and reference path (drawn once per run)

The playback vehicle is drawn lazily, the first time a result is played back or scrubbed,
with the geometry of the design that was flown (``result.design``); a later result only
moves, recolours or rescales its existing rotor nodes (and adds or removes rotors when the
count differs). It is shown only during playback (playing, paused mid-flight, or placed by
the time slider) and hidden before any playback, when a playback reaches its end and when a
new run starts, so it never sits on top of the static airframe otherwise.

The run's thread and the playback vehicle live in :mod:`studio.app.sim_runs`.
``update`` never touches the 3D scene: a design change only marks the results as stale
(the verdict is re-sent only when that flag changes), so it costs microseconds.
"""

from __future__ import annotations

import html
import threading
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from studio.app import plots, sim_charts
from studio.app.sim_runs import GHOST_RGB, PlaybackVehicle, SimulationJob
from studio.design import Design
from studio.scenarios import SCENARIOS, ScenarioResult
from studio.scenarios.output import display_value

if TYPE_CHECKING:
    from studio.app.session import Session

Mat = NDArray[np.float64]

SPEEDS: dict[str, float] = {"1× (real time)": 1.0, "2×": 2.0, "5×": 5.0, "10×": 10.0}
"""Playback speeds offered."""
PLOT_POINTS = 600
"""Samples per chart series (results are decimated for the page)."""
FRAME_S = 1.0 / 30.0
"""Playback frame period (s of wall time)."""


def decimate(n_samples: int, max_points: int = PLOT_POINTS) -> NDArray[np.int64]:
    """Indices of at most ``max_points`` evenly spread samples, always keeping the last."""
    if n_samples <= max_points:
        return np.arange(n_samples)
    idx = np.linspace(0, n_samples - 1, max_points).round().astype(np.int64)
    return np.unique(idx)


def sample_at(t: Mat, time_s: float) -> int:
    """Index of the last sample at or before ``time_s`` (clamped to the run)."""
    return int(np.clip(np.searchsorted(t, time_s, side="right") - 1, 0, t.size - 1))


def chart_data(result: ScenarioResult) -> dict[str, tuple[Mat, ...]]:
    """uPlot data tuples (x first) of the four charts, decimated."""
    sim = result.sim
    k = decimate(sim.t.size)
    t = sim.t[k]
    ref = sim.reference
    n = sim.rotor_speeds.shape[1]
    limit = np.full(t.size, sim.max_speed_rad_s)
    return {
        "position": (t, *sim.states[k, 0:3].T, *ref.position[k].T),
        "attitude": (t, *sim.euler[k].T, *ref.euler[k].T),
        "rotors": (t, *sim.rotor_speeds[k].T[:n], np.zeros(t.size), limit),
        "wrench": (t, *sim.wrench[k].T),
    }


COMMON_KEYS = frozenset((
    "scenario", "design", "design_hash", "criterion", "passed", "failure", "dt_s", "steps",
    "max_speed_rad_s", "rotor_count", "mode", "duration_s", "wall_time_s", "steps_per_s",
    "min_rotor_speed_rad_s", "peak_rotor_speed_rad_s"))
"""Summary keys shown in the verdict's header line or not at all (the rest go in the table)."""


def _shown(key: str, value: Any) -> str:
    return display_value(key, value, digits=4)  # passed/failed, yes/no, — for none


def verdict_html(result: ScenarioResult, *, stale: bool = False) -> str:
    """The verdict box: passed/failed, the criterion and the scenario's key numbers."""
    s = result.summary
    ok = result.passed
    colour = "#1b5e20" if ok else "#b71c1c"
    rows = "".join(
        f"<tr><td style='color:#555;padding-right:0.6em'>{html.escape(k)}</td>"
        f"<td>{html.escape(_shown(k, v))}</td></tr>"
        for k, v in s.items() if k not in COMMON_KEYS)
    failure = (f"<div style='color:#b71c1c'><b>{html.escape(str(s['failure']))}</b></div>"
               if s.get("failure") else "")
    note = ("<div class='simulate-stale' style='color:#8a4b00'>These results are for an earlier "
            "version of the design; run again to update.</div>" if stale else "")
    peak = max(s["peak_rotor_speed_rad_s"]) if s.get("peak_rotor_speed_rad_s") else float("nan")
    return (
        f"<div id='simulate-verdict' data-passed='{str(ok).lower()}' "
        f"style='font-size:0.8em;padding:0 0.5em'>"
        f"<div style='color:{colour};font-weight:bold'>{html.escape(result.name)} on "
        f"{html.escape(result.design.name)}: {'PASSED' if ok else 'FAILED'}</div>"
        f"<div style='color:#555'>{html.escape(result.criterion)}</div>{failure}{note}"
        f"<div>mode {html.escape(str(s.get('mode')))} · {s.get('duration_s', 0):g} s in "
        f"{s.get('wall_time_s', 0):.2f} s ({s.get('steps_per_s', 0):,.0f} steps/s) · peak rotor "
        f"speed {peak:.1f} of {s.get('max_speed_rad_s', 0):g} rad/s</div>"
        f"<details><summary>All numbers</summary><table style='border-collapse:collapse'>"
        f"{rows}</table></details></div>"
    )


class SimulatePanel:
    """Scenario runs, their plots and a 3D playback (see the module docstring)."""

    def __init__(self) -> None:
        self._session: Session | None = None
        self._job: SimulationJob | None = None
        self._result: ScenarioResult | None = None
        self._playing = threading.Event()
        self._closed = False
        self._lock = threading.Lock()
        self._vehicle: PlaybackVehicle | None = None
        self._moving_slider = False
        self._rotor_plot: Any = None
        self._rotor_n = 0
        self._design_seen: Design | None = None
        self._stale = False
        self._charts = sim_charts.ChartSet()  # empty charts until a run; the time cursor

    # -- build -----------------------------------------------------------------------------

    def build(self, session: Session) -> None:
        self._session = session
        gui = session.gui
        names = list(SCENARIOS)
        with session.tab("Simulate"):
            self.scenario = gui.add_dropdown("Scenario", names, initial_value=names[0],
                                             order=1.0)
            self.duration = gui.add_number(
                "Duration (s)", SCENARIOS[names[0]].default_duration_s, min=0.5, max=600.0,
                step=0.5, order=2.0, hint="simulated time; each scenario has its own default")
            self.run_button = gui.add_button("Run", icon=None, order=3.0)
            self.cancel_button = gui.add_button("Cancel", visible=False, order=3.5)
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True, order=4.0)
            self.verdict = gui.add_html(
                "<div id='simulate-verdict' style='font-size:0.8em;padding:0 0.5em;"
                "color:#666'>Pick a scenario and press Run.</div>", order=9.0)
            self.play_button = gui.add_button("Play", disabled=True, order=6.0)
            self.speed = gui.add_dropdown("Playback speed", list(SPEEDS),
                                          initial_value=next(iter(SPEEDS)), order=7.0)
            self.time_slider = gui.add_slider("Time (s)", 0.0, 1.0, 0.01, 0.0, disabled=True,
                                              order=8.0)
            self.position_plot = _chart(gui, "xyz", "Position (m), seed Fig 6.12", "m", 10.0,
                                        refs=True)
            self.attitude_plot = _chart(gui, ("roll", "pitch", "yaw"),
                                        "Attitude (rad), seed Fig 6.12", "rad", 11.0, refs=True)
            self.wrench_plot = _chart(
                gui, ("Fx (N)", "Fy (N)", "Fz (N)", "Mx (N·m)", "My (N·m)", "Mz (N·m)"),
                "Rotor wrench A·(ω∘ω), body frame, seed Fig 6.14", "N, N·m", 13.0)
        self._make_rotor_plot(session, session.design.airframe.rotor_count)
        self.scenario.on_update(session.guarded(lambda _e: self._scenario_changed()))
        self.run_button.on_click(session.guarded(lambda _e: self._start()))
        self.cancel_button.on_click(session.guarded(lambda _e: self._cancel()))
        self.play_button.on_click(session.guarded(lambda _e: self._toggle_play()))
        self.time_slider.on_update(session.guarded(lambda _e: self._scrub()))
        self._vehicle = PlaybackVehicle(session.scene)  # no scene node until a playback

    def _make_rotor_plot(self, session: Session, n: int) -> None:
        if self._rotor_plot is not None:
            self._rotor_plot.remove()
        limits = [plots.series(c, "#000000", dash=[6, 4], width=1.0) for c in ("0", "ω_max")]
        with session.tab("Simulate"):
            self._rotor_plot = _chart(session.gui, [f"ω{i + 1}" for i in range(n)],
                                      "Rotor speeds (rad/s) with limits, seed Fig 6.13", "rad/s",
                                      12.0, extra=limits)
        self._rotor_n = n

    # -- update ----------------------------------------------------------------------------

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        """Mark shown results stale when ``design`` is not the one flown; no scene work."""
        self._design_seen = design
        result = self._result
        if result is None:
            return
        stale = design != result.design
        if stale != self._stale:
            self._stale = stale
            self.verdict.content = verdict_html(result, stale=stale)

    def close(self, session: Session) -> None:
        self._closed = True
        self._playing.clear()
        if self._job is not None:
            self._job.cancel()

    # -- running ---------------------------------------------------------------------------

    def _scenario_changed(self) -> None:
        self.duration.value = SCENARIOS[self.scenario.value].default_duration_s

    def _start(self) -> None:
        session = self._session
        assert session is not None
        with self._lock:
            if self._job is not None and not self._job.done.is_set():
                return
            self._playing.clear()
            design = session.design
            job = SimulationJob(design, self.scenario.value, float(self.duration.value))
            self._job = job
        self._hide_vehicle()
        self.run_button.disabled = True
        self.cancel_button.visible = True
        self.progress.value = 0.0
        self.progress.visible = True
        self.verdict.content = (f"<div id='simulate-verdict' data-running='true' "
                                f"style='font-size:0.8em;padding:0 0.5em;color:#666'>Running "
                                f"{html.escape(job.scenario)} on {html.escape(design.name)}…</div>")
        job.start()
        threading.Thread(target=self._watch, args=(job,), daemon=True,
                         name="simulate-watch").start()

    def _cancel(self) -> None:
        if self._job is not None:
            self._job.cancel()

    def _watch(self, job: SimulationJob) -> None:
        """Mirror the job's progress into the page, then show its result."""
        while not job.done.wait(0.1):
            if self._closed:
                return
            self.progress.value = round(100.0 * job.progress, 1)
        if self._closed:
            return
        self.progress.visible = False
        self.cancel_button.visible = False
        self.run_button.disabled = False
        if job.result is None:
            self.verdict.content = (
                "<div id='simulate-verdict' data-passed='error' style='font-size:0.8em;"
                f"padding:0 0.5em;color:#b71c1c'>{html.escape(job.error or 'failed')}</div>")
            return
        self._show(job.result)

    def _show(self, result: ScenarioResult) -> None:
        """Plot ``result``, draw its paths and enable playback (the vehicle stays hidden)."""
        session = self._session
        assert session is not None
        self._playing.clear()
        self._hide_vehicle()
        self._result = result
        data = chart_data(result)
        n = result.sim.rotor_speeds.shape[1]
        if n != self._rotor_n:
            self._make_rotor_plot(session, n)
        self._charts.show([(plot, data[key], sim_charts.CHART_UNITS[key]) for plot, key in (
            (self.position_plot, "position"), (self.attitude_plot, "attitude"),
            (self._rotor_plot, "rotors"), (self.wrench_plot, "wrench"))], time_s=0.0)
        self._stale = self._design_seen is not None and self._design_seen != result.design
        self.verdict.content = verdict_html(result, stale=self._stale)
        sim = result.sim
        end = float(sim.t[-1])
        self._moving_slider = True
        try:
            self.time_slider.max = max(end, 0.01)
            self.time_slider.value = 0.0
        finally:
            self._moving_slider = False
        self.time_slider.disabled = False
        self.play_button.disabled = False
        k = decimate(sim.t.size, 400)
        scene = session.scene
        if k.size >= 2:
            scene.add_spline_catmull_rom("/simulate/path", sim.states[k, 0:3], color=GHOST_RGB,
                                         thickness=0.006, segments=int(k.size))
            scene.add_spline_catmull_rom("/simulate/ref", sim.reference.position[k],
                                         color=(120, 120, 120), thickness=0.003,
                                         segments=int(k.size))

    # -- playback --------------------------------------------------------------------------

    def _hide_vehicle(self) -> None:
        if self._vehicle is not None:
            self._vehicle.visible = False

    def _pose_at(self, time_s: float, result: ScenarioResult | None = None) -> None:
        """Show the playback vehicle at its pose at ``time_s`` of ``result`` (default: the
        shown result; nothing if ``result`` is no longer the shown one)."""
        result = result or self._result
        vehicle = self._vehicle
        if result is None or vehicle is None or result is not self._result:
            return
        vehicle.draw(result.design)  # in place; creates the nodes on first use
        sim = result.sim
        i = sample_at(sim.t, time_s)
        vehicle.place(sim.states[i, 0:3], sim.states[i, 6:10])
        vehicle.visible = True

    def _scrub(self) -> None:
        if self._moving_slider:
            return
        self._playing.clear()
        self.play_button.label = "Play"
        self._pose_at(float(self.time_slider.value))
        self._charts.cursor(float(self.time_slider.value))

    def _toggle_play(self) -> None:
        if self._result is None:
            return
        if self._playing.is_set():
            self._playing.clear()
            self.play_button.label = "Play"
            return
        self._playing.set()
        self.play_button.label = "Pause"
        threading.Thread(target=self._play, daemon=True, name="simulate-play").start()

    def _play(self) -> None:
        result = self._result
        if result is None:
            return
        end = float(result.sim.t[-1])
        start_sim = float(self.time_slider.value)
        if start_sim >= end - 1e-9:
            start_sim = 0.0
        speed = SPEEDS.get(self.speed.value, 1.0)
        start_wall = time.perf_counter()
        finished = False
        while self._playing.is_set() and not self._closed and self._result is result:
            now = start_sim + (time.perf_counter() - start_wall) * speed
            if now >= end:
                now = end
            self._pose_at(now, result)
            self._charts.cursor(now, throttle=now < end)
            self._moving_slider = True
            try:
                self.time_slider.value = round(now, 2)
            finally:
                self._moving_slider = False
            if now >= end:
                finished = True
                break
            time.sleep(FRAME_S)
        if finished and self._result is result:
            self._hide_vehicle()  # off the static airframe once the flight has been shown
        self._playing.clear()
        if not self._closed:
            self.play_button.label = "Play"


def _chart(gui: Any, names: Sequence[str], title: str, unit: str, order: float, *,
           refs: bool = False, extra: Sequence[dict[str, Any]] = ()) -> Any:
    """A uPlot chart against t (s): one series per name (dashed "ref" twins if ``refs``)."""
    colours = [plots.PALETTE[i % len(plots.PALETTE)] for i in range(len(names))]
    series = [plots.series(c, colours[i]) for i, c in enumerate(names)]
    if refs:
        series += [plots.series(f"{c} ref", colours[i], dash=[5, 4], width=1.0)
                   for i, c in enumerate(names)]
    series += [*extra, sim_charts.cursor_series()]
    # empty (all NaN) with a hint in the title until a run is shown (sim_charts)
    duration = next(iter(SCENARIOS.values())).default_duration_s
    return gui.add_uplot(sim_charts.placeholder(len(series), duration),
                         ({"label": "t (s)"}, *series), title=sim_charts.hinted(title),
                         aspect=1.6, scales=sim_charts.placeholder_scales(duration),
                         axes=({"label": "t (s)"}, {"label": unit}), order=order)
