"""The "Wrench → rotor speeds" demonstrator (issue 14): ask for a force and torque, watch the
rotors answer.

Six sliders (Fx, Fy, Fz in N, τx, τy, τz in N·m, FLU body frame) and, with "Show in 3D",
a draggable force gizmo (the green arrow from the body origin to it is F) and a torque
ring gizmo above the vehicle (its rotation vector is τ) set the desired wrench w. The
panel shows ω² = A⁺·w for the design's own allocation (:mod:`studio.analysis.demonstrator`):
one speed bar per rotor, one thrust arrow per rotor in the scene, and the verdict
(feasible with the margin / rotor k saturates / rotor k would have to spin backwards / the
wrench lies outside the column space of A). A toggle asks the same wrench of the
parallel comparator (β = 0).

The wrench is panel state, not part of the design: moving a slider redraws only this
panel (``timings`` records each redraw's server-side seconds).

Scene tree::

    /demonstrator                   root (hidden unless "Show in 3D"; its arrows are only
                                    updated while shown, and redrawn when it is turned on)
    /demonstrator/thrust            n arrows: rotor i's thrust b·ω_i² along its axis
    /demonstrator/force_gizmo       translate-only gizmo; its position is F·FORCE_M/force range
    /demonstrator/force             arrow from the body origin to the gizmo (F)
    /demonstrator/achieved          grey arrow: the force A·A⁺·w actually produced
    /demonstrator/torque_gizmo      rotate-only gizmo (the torque ring); rotation vector ∝ τ
    /demonstrator/torque            arrow along τ from the ring's centre
"""

from __future__ import annotations

import html
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np
import viser.transforms as vtf

from studio.analysis.demonstrator import (
    AXIS_LABELS,
    AXIS_UNITS,
    FEASIBLE,
    UNREACHABLE,
    WrenchResponse,
    design_response,
    slider_ranges,
)
from studio.analysis.efficiency import comparator_design
from studio.analysis.wrench_set import hover_wrench
from studio.design import Design
from studio.geometry import rotor_geometry

if TYPE_CHECKING:
    from studio.app.session import Session

TAB = "Demonstrator"
"""Label of the panel's tab."""
FORCE_M = 0.8
"""Drawn length (m) of a force equal to the force slider's half-range."""
TORQUE_M = 0.25
"""Drawn length (m) of a torque equal to the torque slider's half-range."""
THRUST_M = 0.35
"""Drawn length (m) of one rotor's thrust at ω_max."""
VIEW = ((0.95, -0.85, 0.55), (0.0, 0.0, 0.12))
"""Camera (position, look-at) in m when "Show in 3D" is switched on: close on the vehicle."""
RING_AT = np.array([0.0, 0.0, 0.45])
"""Centre of the torque ring (m, body frame)."""
NOTE = """**What am I looking at?** The rotors of a multirotor produce the body wrench
Γ = A·(ω∘ω) (Eq 3.2): A is the 6×n allocation matrix of this design, acting on squared rotor
speeds. Asking for a wrench w, the studio solves the minimum-norm ω² = A⁺·w (the Moore–Penrose
inverse). The bars show each ω_i against ω_max; the wrench is *feasible* only when every
0 ≤ ω_i² ≤ ω_max². A negative ω² would mean spinning the propeller backwards. The **margin** is
the distance (rad/s) of the nearest rotor from 0 or ω_max (negative: how far beyond).
With **parallel comparator**, the same wrench is asked of the β = 0 frame: its thrust axes are
all vertical, A has rank 4, and any lateral force lies outside the column space of A."""


def _colour(status: str) -> tuple[str, str]:
    return {FEASIBLE: ("#e8f5e9", "#1b5e20"), UNREACHABLE: ("#f3e5f5", "#4a148c")}.get(
        status, ("#fdecea", "#b71c1c"))


def status_html(r: WrenchResponse, *, parallel: bool) -> str:
    """The verdict box (``data-status`` carries :attr:`WrenchResponse.status`)."""
    bg, fg = _colour(r.status)
    who = "parallel comparator (β = 0)" if parallel else "this design"
    return (f"<div id='studio-demo-status' data-status='{r.status}' "
            f"data-margin='{r.margin_rad_s:.3f}' style='background:{bg};color:{fg};"
            f"padding:0.4em 0.6em;border-radius:4px;margin:0.2em 0.5em;font-size:0.85em'>"
            f"<b>{html.escape(who)}:</b> {html.escape(r.text())}</div>")


def _bar(fraction: float) -> str:
    """A signed bar: 0 … ω_max fills left to right; backwards and beyond ω_max are red."""
    bad = fraction < 0 or fraction > 1
    width = min(abs(fraction), 1.0) * 100
    colour = "#c62828" if bad else ("#ef6c00" if fraction > 0.85 else "#2e7d32")
    stripes = ("repeating-linear-gradient(45deg,#c62828,#c62828 4px,#ef9a9a 4px,#ef9a9a 8px)"
               if fraction < 0 else colour)
    return (f"<div style='background:#eee;width:100%;height:0.8em;border-radius:3px'>"
            f"<div style='background:{stripes};width:{width:.1f}%;height:100%;"
            f"border-radius:3px'></div></div>")


def rotors_html(r: WrenchResponse) -> str:
    """One row per rotor: ω (rad/s, signed), share of ω_max, bar."""
    rows = []
    for i, (w, f) in enumerate(zip(r.speeds_rad_s, r.speed_fractions, strict=True)):
        note = " ⟲ backwards" if i + 1 in r.backwards else (
            " ⚠ saturates" if i + 1 in r.saturated else "")
        rows.append(
            f"<tr data-rotor='{i + 1}' data-speed='{w:.3f}'><td style='padding:0 4px'>{i + 1}</td>"
            f"<td style='padding:0 4px;text-align:right;font-family:monospace'>{w:.0f}</td>"
            f"<td style='padding:0 4px;text-align:right;font-family:monospace'>{100 * f:.0f}%"
            f"</td><td style='width:50%'>{_bar(float(f))}</td>"
            f"<td style='font-size:0.85em;color:#b71c1c'>{note}</td></tr>")
    return ("<div id='studio-demo-rotors' style='padding:0 0.5em;font-size:0.8em'>"
            f"<b>Rotor speeds</b> ω = √(A⁺·w) against ω_max = {r.max_speed_rad_s:g} rad/s"
            "<table style='width:100%;border-collapse:collapse'><tr style='color:#666'>"
            "<td>#</td><td style='text-align:right'>rad/s</td><td style='text-align:right'>"
            "of ω_max</td><td></td><td></td></tr>" + "".join(rows) + "</table></div>")


class DemonstratorPanel:
    """Sliders and gizmos for a desired wrench; rotor speed bars, thrust arrows, verdict."""

    def __init__(self) -> None:
        self.wrench = np.zeros(6)
        """The desired wrench (N, N·m) currently shown."""
        self.response: WrenchResponse | None = None
        """The last computed response."""
        self.timings: deque[float] = deque(maxlen=500)
        """Server-side seconds of each demonstrator redraw (compute + handles)."""
        self._lock = threading.RLock()
        self._design: Design | None = None
        self._ranges = (1.0, 1.0)
        self._session: Session | None = None

    # -- building ------------------------------------------------------------------------

    def build(self, session: Session) -> None:
        self._session = session
        gui, design = session.gui, session.design
        self.wrench = np.array(hover_wrench(design), dtype=float)
        self._ranges = slider_ranges(design)
        with session.tab(TAB):
            gui.add_markdown("**Wrench → rotor speeds.** Ask for a force and torque; the "
                             "rotors of this design answer with ω² = A⁺·w.")
            self.sliders = []
            for k in range(6):
                limit = self._ranges[k // 3]
                slider = gui.add_slider(f"{AXIS_LABELS[k]} ({AXIS_UNITS[k]})", min=-limit,
                                        max=limit, step=limit / 500,
                                        initial_value=float(np.clip(self.wrench[k], -limit,
                                                                    limit)))
                slider.on_update(session.guarded(lambda _e, k=k: self._slider(k)))
                self.sliders.append(slider)
            self.hover_button = gui.add_button("Hover wrench (m·g up)")
            self.hover_button.on_click(session.guarded(lambda _e: self.set_wrench(
                hover_wrench(session.design))))
            self.parallel = gui.add_checkbox("Ask the parallel comparator (β = 0)", False)
            self.parallel.on_update(session.guarded(lambda _e: self.redraw()))
            self.show_3d = gui.add_checkbox("Show in 3D (drag the force arrow and torque "
                                            "ring)", False)
            self.show_3d.on_update(session.guarded(lambda _e: self._toggle_3d()))
            self.status = gui.add_html("")
            self.rotors = gui.add_html("")
            gui.add_markdown(NOTE)
        scene = session.scene
        self.root = scene.add_frame("/demonstrator", show_axes=False, visible=False)
        self.thrust = scene.add_arrows("/demonstrator/thrust", np.zeros((1, 2, 3)),
                                       (40, 40, 40), shaft_radius=0.009, head_radius=0.022,
                                       head_length=0.035)
        self.force_gizmo = scene.add_transform_controls(
            "/demonstrator/force_gizmo", scale=0.25, disable_rotations=True,
            depth_test=False, position=self._force_point())
        self.force_gizmo.on_update(session.guarded(lambda _h: self._gizmo_force()))
        self.force = scene.add_arrows("/demonstrator/force", np.zeros((1, 2, 3)),
                                      (20, 160, 60), shaft_radius=0.01, head_radius=0.025,
                                      head_length=0.05)
        self.achieved = scene.add_arrows("/demonstrator/achieved", np.zeros((1, 2, 3)),
                                         (130, 130, 130), shaft_radius=0.008,
                                         head_radius=0.02, head_length=0.04, visible=False)
        self.torque_gizmo = scene.add_transform_controls(
            "/demonstrator/torque_gizmo", scale=0.22, disable_axes=True, disable_sliders=True,
            depth_test=False, position=tuple(RING_AT), wxyz=self._torque_wxyz())
        self.torque_gizmo.on_update(session.guarded(lambda _h: self._gizmo_torque()))
        self.torque = scene.add_arrows("/demonstrator/torque", np.zeros((1, 2, 3)),
                                       (140, 40, 180), shaft_radius=0.008, head_radius=0.02,
                                       head_length=0.04)

    # -- the panel interface -------------------------------------------------------------

    def derive(self, design: Design) -> tuple[float, float]:
        """Slider ranges of ``design`` (and its response to hover): raises if not derivable."""
        design_response(design, hover_wrench(design))
        comparator_design(design)
        return slider_ranges(design)

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        ranges = slider_ranges(design)
        with self._lock:
            self._design = design
            if ranges != self._ranges:
                self._ranges = ranges
                with session.syncing_widgets():
                    for k, slider in enumerate(self.sliders):
                        limit = ranges[k // 3]
                        slider.min, slider.max, slider.step = -limit, limit, limit / 500
                self._place_gizmos()
            self._draw(design)

    # -- wrench input --------------------------------------------------------------------

    def set_wrench(self, wrench: Any, *, source: object = None) -> None:
        """Make ``wrench`` (6 numbers, N and N·m, clipped to the slider ranges) the desired
        wrench: moves the sliders (but ``source``) and gizmos, then redraws."""
        session = self._session
        assert session is not None
        with self._lock:
            limits = np.repeat(np.asarray(self._ranges), 3)
            self.wrench = np.clip(np.asarray(wrench, dtype=float).reshape(6), -limits, limits)
            with session.syncing_widgets():
                for k, slider in enumerate(self.sliders):
                    if slider is not source and slider.value != float(self.wrench[k]):
                        slider.value = float(self.wrench[k])
            if source is not self.force_gizmo and source is not self.torque_gizmo:
                self._place_gizmos()
            elif source is self.force_gizmo:
                self.torque_gizmo.wxyz = self._torque_wxyz()
            self.redraw()

    def _slider(self, k: int) -> None:
        w = self.wrench.copy()
        w[k] = float(self.sliders[k].value)
        self.set_wrench(w, source=self.sliders[k])

    def _gizmo_force(self) -> None:
        w = self.wrench.copy()
        w[:3] = np.asarray(self.force_gizmo.position, dtype=float) / FORCE_M * self._ranges[0]
        self.set_wrench(w, source=self.force_gizmo)

    def _gizmo_torque(self) -> None:
        w = self.wrench.copy()
        rotvec = vtf.SO3(np.asarray(self.torque_gizmo.wxyz, dtype=float)).log()
        w[3:] = rotvec / np.pi * self._ranges[1]
        self.set_wrench(w, source=self.torque_gizmo)

    def _force_point(self) -> tuple[float, float, float]:
        p = self.wrench[:3] / self._ranges[0] * FORCE_M
        return (float(p[0]), float(p[1]), float(p[2]))

    def _torque_wxyz(self) -> np.ndarray:
        return vtf.SO3.exp(self.wrench[3:] / self._ranges[1] * np.pi).wxyz

    def _place_gizmos(self) -> None:
        self.force_gizmo.position = self._force_point()
        self.torque_gizmo.wxyz = self._torque_wxyz()

    def _toggle_3d(self) -> None:
        if self.show_3d.value:
            self.redraw()  # the arrows are only kept up to date while shown
        self.root.visible = bool(self.show_3d.value)
        if self.show_3d.value and self._session is not None:  # close up on the vehicle
            camera = self._session.client.camera
            camera.position, camera.look_at = VIEW
            self._session.client.flush()

    # -- drawing -------------------------------------------------------------------------

    def redraw(self) -> None:
        """Redraw for the current wrench (from a slider, gizmo or toggle)."""
        session = self._session
        if session is None:
            return
        with self._lock:
            design = self._design or session.design
            with session.client.atomic():
                self._draw(design)
        session.client.flush()

    def _draw(self, design: Design) -> None:
        t0 = time.perf_counter()
        parallel = bool(self.parallel.value)
        r = design_response(design, self.wrench, parallel=parallel)
        self.response = r
        _set(self.status, status_html(r, parallel=parallel))
        _set(self.rotors, rotors_html(r))
        if self.show_3d.value:  # hidden arrows are not sent: each update costs the page
            self._draw_scene(comparator_design(design) if parallel else design, r)
        self.timings.append(time.perf_counter() - t0)

    def _draw_scene(self, shown: Design, r: Any) -> None:
        """The thrust, force, achieved-force and torque arrows of response ``r``."""
        geometry = rotor_geometry(shown)
        thrust_n = shown.rotor.thrust_coeff * r.squared_speeds
        full = shown.rotor.thrust_coeff * shown.rotor.max_speed_rad_s ** 2
        length = np.where(np.abs(thrust_n) < 1e-6 * full, 1e-6 * full, thrust_n) / full * THRUST_M
        start = geometry.positions_m
        points = np.stack([start, start + geometry.axes * length[:, None]], axis=1)
        colours = np.tile(np.array([40, 40, 40], dtype=np.uint8), (r.rotor_count, 1))
        for k in r.saturated:
            colours[k - 1] = (200, 20, 20)
        for k in r.backwards:
            colours[k - 1] = (120, 0, 160)
        self.thrust.points = points.astype(np.float32)
        self.thrust.colors = colours
        self.force.points = _arrow(np.zeros(3), np.asarray(self._force_point()))
        achieved = r.achieved[:3] / self._ranges[0] * FORCE_M
        self.achieved.points = _arrow(np.zeros(3), achieved)
        self.achieved.visible = not r.in_column_space
        tau = self.wrench[3:] / self._ranges[1] * TORQUE_M
        self.torque.points = _arrow(RING_AT, RING_AT + tau)


def _arrow(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """(1, 2, 3) float32 points of one arrow (a tiny one when start ≈ end)."""
    if np.linalg.norm(end - start) < 1e-4:
        end = start + np.array([0.0, 0.0, 1e-4])
    return np.stack([start, end])[None].astype(np.float32)


def _set(handle: Any, content: str) -> None:
    if handle.content != content:
        handle.content = content
