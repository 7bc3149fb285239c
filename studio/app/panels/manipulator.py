"""Manipulator workspace: reachable tool positions and composite-CoG cloud by hover margin.

Numbers come from :mod:`studio.manipulator` (the CoG workspace of
:func:`~studio.manipulator.workspace.workspace` and
:func:`~studio.manipulator.report.manipulator_report`); this panel only draws
them. Its widgets sit in the "Arm" tab under the joint sliders of
:class:`studio.app.panels.arm.ArmPanel`: the payload slider edits
``[manipulator] payload_kg``, the tool-force input is a what-if load on the tool
(for the hover status at the current pose and for the cloud).

The base-wrench table, hover status, payload slider and tool force are live on
every change (they cost a few ms). The workspace cloud is an opt-in view ("Show
workspace cloud", off by default): while it is off nothing is sampled or sent.
While it is on, a change asks for a new cloud through ``session.debounce`` — a
drag samples once, after it has settled, on the debounce timer's thread (never
on the redraw path) — and only the newest request is drawn, into the existing
point-cloud nodes.
"""

from __future__ import annotations

import html
import threading
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from studio.design import Design

if TYPE_CHECKING:
    from studio.app.session import Session

SAMPLES = 5_000
"""Joint-space samples per displayed cloud (about 25 ms on one core, vectorised)."""
SETTLE_S = 0.3
"""Quiet time after the last change before the cloud is re-sampled (s)."""
DEBOUNCE_KEY = "manipulator.cloud"
"""``session.debounce`` key of the cloud sampling (one pending sampling per session)."""
INFEASIBLE_RGB = (220, 30, 30)
"""Colour of configurations the airframe cannot hold."""
PAYLOAD_MAX_KG = 8.0
"""Upper end of the payload slider (the design file accepts up to 100 kg)."""
LAYERS = {"tool_ok": 0.004, "tool_bad": 0.005, "cog_ok": 0.0025, "cog_bad": 0.003}
"""Cloud layers and their point sizes (m): small enough not to hide the airframe."""

NOTE = """\
**What am I looking at?** Tick **Show workspace cloud** to sample the arm's joint
space within its limits (§5.2, Fig 5.1–5.2): every dot is one configuration — large
dots are where the tool can be, small dots the composite centre of gravity of
body + arm + payload in that configuration.
Colour is the static-hover margin min(ω², ω_max² − ω²)/ω_max² of the rotor nearest
a limit when the level airframe holds that CoG (Eq 2.22 through A⁺), from yellow
(the smallest margin in this cloud) through green to blue (the largest; both
printed above), **red: infeasible** (a rotor would saturate or reverse, or the
airframe cannot make that wrench). The cloud is re-sampled once a change has
settled. The tool force is a constant load on the tool (body axes): the hover
status at the current pose includes it, and the cloud shows the region where the
airframe can hold it. The base wrench is the iterative Newton–Euler reaction of
the posed, still arm on the body (App. B); the black dot is the composite CoG now.
"""

_STYLE = "padding:0 0.6em;font-size:0.8em"


def margin_colors(margin: NDArray[np.float64], low: float = 0.0,
                  high: float = 0.5) -> NDArray[np.uint8]:
    """(N, 3) RGB of feasible margins: yellow at ``low`` → green → blue at ``high``."""
    span = max(high - low, 1e-9)
    t = np.clip((np.asarray(margin, dtype=float) - low) / span, 0.0, 1.0)[:, None]
    stops = np.array([[250, 210, 40], [40, 170, 90], [40, 90, 200]], dtype=float)
    low = stops[0] + (stops[1] - stops[0]) * np.clip(2 * t, 0, 1)
    high = stops[1] + (stops[2] - stops[1]) * np.clip(2 * t - 1, 0, 1)
    return np.where(t < 0.5, low, high).astype(np.uint8)


def cloud_layers(design: Design, *, tool_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 samples: int = SAMPLES, seed: int = 0) -> dict[str, Any]:
    """Points and colours of the four cloud layers (tool/CoG × feasible/infeasible)."""
    from studio.manipulator.workspace import workspace

    ws = workspace(design, samples=samples, tool_force_n=tool_force_n, seed=seed)
    ok = np.asarray(ws.feasible)
    good = ws.margin[ok]
    # Colour over the feasible margins of this cloud (an absolute scale would paint a
    # comfortable airframe one flat colour); the range is printed next to the plot.
    low, high = (float(good.min()), float(good.max())) if good.size else (0.0, 0.5)
    colors = margin_colors(good, low, high)
    return {
        "tool_ok": (ws.tool_positions[ok], colors),
        "tool_bad": (ws.tool_positions[~ok], INFEASIBLE_RGB),
        "cog_ok": (ws.composite_cog[ok], colors),
        "cog_bad": (ws.composite_cog[~ok], INFEASIBLE_RGB),
        "samples": int(samples),
        "feasible_fraction": ws.feasible_fraction,
        "margin_range": (float(ws.margin.min()), float(ws.margin.max())),
        "color_range": (low, high),
    }


def pose_tool_load(design: Design, tool_force_n: tuple[float, float, float]) -> tuple[bool, float]:
    """``(feasible, margin)`` of level hover at the design's arm pose with ``tool_force_n``."""
    from studio.manipulator.arm import arm_model
    from studio.manipulator.workspace import workspace

    q = arm_model(design).q_default
    ws = workspace(design, joint_positions=q[None, :], tool_force_n=tool_force_n)
    return bool(ws.feasible[0]), float(ws.margin[0])


def _feasibility(feasible: bool) -> str:
    return ("<b style='color:#1b5e20'>hover feasible</b>" if feasible
            else "<b style='color:#b71c1c'>hover INFEASIBLE</b>")


def wrench_html(report: dict[str, Any], *,
                tool_load: tuple[tuple[float, ...], bool, float] | None = None) -> str:
    """Table of the posed arm's base wrench and hover status (from ``manipulator_report``).

    ``tool_load`` is ``(tool force N, feasible, margin)`` of :func:`pose_tool_load`,
    shown as one more line when a tool force is set.
    """
    w = report["base_wrench"]
    cells = "".join(f"<td style='text-align:right'>{v:+.3f}</td>" for v in w)
    cog = report["composite_cog_m"]
    limit = report.get("max_payload_kg")
    limit_text = "unlimited" if limit is None else f"{limit:.2f} kg"
    extra = ""
    if tool_load is not None:
        force, feasible, margin = tool_load
        extra = (f"<div>With the tool force ({force[0]:+g}, {force[1]:+g}, {force[2]:+g}) N "
                 f"at this pose: {_feasibility(feasible)}, margin {margin:.3f}.</div>")
    return (
        f"<div style='{_STYLE}'>"
        "<div>Base wrench of the posed arm on the body (FLU, at the body origin):</div>"
        "<table style='width:100%;border-collapse:collapse'><tr>"
        + "".join(f"<th>{h}</th>" for h in ("Fx N", "Fy N", "Fz N", "Mx N·m", "My N·m", "Mz N·m"))
        + f"</tr><tr>{cells}</tr></table>"
        f"<div>{_feasibility(report['hover_feasible'])}, margin {report['hover_margin']:.3f}; "
        f"composite mass {report['composite_mass_kg']:.3f} kg, CoG ({cog[0]:+.3f}, "
        f"{cog[1]:+.3f}, {cog[2]:+.3f}) m; largest payload at this pose "
        f"{html.escape(limit_text)}.</div>{extra}</div>"
    )


def _note(text: str, colour: str = "#666") -> str:
    return f"<div style='{_STYLE};color:{colour}'>{text}</div>"


OFF_STATUS = _note(f"Workspace cloud off: tick <b>Show workspace cloud</b> to sample "
                   f"{SAMPLES:,} arm configurations.")
"""Status line while the cloud is off."""
SAMPLING_STATUS = _note(f"sampling {SAMPLES:,} configurations once the change settles…")
"""Status line while a cloud is pending."""


def cloud_status(layers: dict[str, Any]) -> str:
    """Status line of a drawn cloud: feasible share, margin range and colour scale."""
    lo, hi = layers["margin_range"]
    c_lo, c_hi = layers["color_range"]
    return (
        f"<div style='{_STYLE}'>"
        f"{layers['samples']:,} samples: <b>{layers['feasible_fraction']:.1%}</b> of the joint "
        f"space can be held in level hover (margin {lo:+.3f} … {hi:+.3f}). Colour: "
        f"<span style='color:#b08800'>yellow</span> = margin {c_lo:.3f} → "
        f"<span style='color:#2856c8'>blue</span> = {c_hi:.3f}; "
        "<span style='color:#dc1e1e'>red = infeasible</span>.</div>")


class ManipulatorPanel:
    """Base-wrench readout, payload slider, tool force and the opt-in workspace cloud."""

    def __init__(self) -> None:
        self._layers: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._design: Design | None = None  # the design last drawn by update()
        self._report: dict[str, Any] | None = None
        self._requested_key: Any = None  # cloud inputs of the newest request
        self._drawn_key: Any = None  # cloud inputs of the cloud in the nodes
        self._drawn_status = OFF_STATUS
        self._pending: tuple[int, Design, Any] | None = None
        self._generation = 0
        self._lock = threading.Lock()
        self._drawn = threading.Condition(self._lock)
        self._closed = False
        self.samplings = 0
        """Clouds sampled so far (including superseded ones)."""
        self.draws = 0
        """Clouds drawn into the scene so far."""

    # -- build -----------------------------------------------------------------------------

    def build(self, session: Session) -> None:
        self._session = session
        gui = session.gui
        with session.tab("Arm"):
            self._folder = gui.add_folder("Workspace and hover (Fig 5.1–5.2)")
            with self._folder:
                self._wrench = gui.add_html("")
                self._payload = gui.add_slider(
                    "Payload (kg)", 0.0, PAYLOAD_MAX_KG, 0.05, 0.0,
                    hint="[manipulator] payload_kg: point mass held at the tool")
                self._payload.on_update(session.guarded(self._set_payload))
                self._force = gui.add_vector3(
                    "Tool force (N)", (0.0, 0.0, 0.0), step=0.5,
                    hint="Load on the tool in body axes (x fwd, y left, z up): hover status "
                         "at this pose and the cloud")
                self._force.on_update(session.guarded(lambda _e: self._force_changed()))
                self._show_cloud = gui.add_checkbox(
                    "Show workspace cloud", False,
                    hint=f"Sample {SAMPLES:,} arm configurations (Fig 5.1–5.2), re-sampled "
                         "once a change settles")
                self._show_cloud.on_update(session.guarded(lambda _e: self._toggle_cloud()))
                self._show_tool = gui.add_checkbox("Show reachable tool positions", True,
                                                   visible=False)
                self._show_cog = gui.add_checkbox("Show composite-CoG cloud", True,
                                                  visible=False)
                for box in (self._show_tool, self._show_cog):
                    box.on_update(session.guarded(lambda _e: self._apply_visibility()))
                self._status = gui.add_html(OFF_STATUS)
                gui.add_markdown(NOTE)
        for name, size in LAYERS.items():
            self._layers[name] = session.scene.add_point_cloud(
                f"/airframe/manipulator/{name}", np.zeros((1, 3)), (0, 0, 0),
                point_size=size, point_shape="circle", visible=False)
        self._cog_marker = session.scene.add_icosphere(
            "/airframe/manipulator/cog_now", radius=0.012, color=(20, 20, 20), visible=False)
        session.add_sync(self._sync)

    def _sync(self, design: Design, skip: object) -> None:
        m = design.manipulator
        if m is not None and self._payload is not skip:
            value = min(float(m.payload_kg), PAYLOAD_MAX_KG)
            if self._payload.value != value:
                self._payload.value = value

    def _set_payload(self, event: Any) -> None:
        if self._session.design.manipulator is None:
            return
        self._session.edit("manipulator", source=event.target, key="manipulator.payload_kg",
                           payload_kg=float(event.target.value))

    # -- update (worker thread, inside the session's atomic batch) -------------------------

    def derive(self, design: Design) -> None:
        """The arm report of ``design`` (cached by design); raises if it cannot be derived."""
        if design.manipulator is not None:
            from studio.manipulator.report import manipulator_report

            manipulator_report(design)

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        m = design.manipulator
        self._folder.visible = m is not None
        with self._lock:
            self._design = design
            if m is None:
                self._cancel_locked()
                self._report = None
        if m is None:
            self._cog_marker.visible = False
            self._apply_visibility()
            return
        if previous is None or previous.manipulator != m or previous.body != design.body \
                or previous.airframe != design.airframe or previous.rotor != design.rotor:
            from studio.manipulator.report import manipulator_report

            self._report = manipulator_report(design)
            self._show_wrench(design)
            self._cog_marker.position = tuple(self._report["composite_cog_m"])
        self._cog_marker.visible = True
        self._request_cloud(design)

    def _tool_force(self) -> tuple[float, float, float]:
        x, y, z = (float(v) for v in self._force.value)
        return (x, y, z)

    def _show_wrench(self, design: Design) -> None:
        if self._report is None:
            return
        force = self._tool_force()
        load = None
        if any(force):
            load = (force, *pose_tool_load(design, force))
        self._wrench.content = wrench_html(self._report, tool_load=load)

    def _cloud_inputs(self, design: Design) -> Any:
        m = design.manipulator
        pose_free = None if m is None else (m.joint_rows, m.joint_min_deg, m.joint_max_deg,
                                            m.dh_alpha_deg, m.dh_a_m, m.dh_d_m, m.dh_theta_deg,
                                            m.link_mass_kg, m.link_com_m, m.mount_position_m,
                                            m.mount_rpy_deg, m.payload_kg)
        return (pose_free, design.airframe, design.rotor, design.body, self._tool_force())

    # -- the opt-in cloud ------------------------------------------------------------------

    def _request_cloud(self, design: Design, *, delay_s: float = SETTLE_S) -> None:
        """Ask for the cloud of ``design`` (no-op while the cloud is off or unchanged)."""
        if not self._show_cloud.value or design.manipulator is None:
            return
        key = self._cloud_inputs(design)
        with self._lock:
            if self._closed or key == self._requested_key:
                return
            self._requested_key = key
            if key == self._drawn_key:  # back to what is drawn: nothing to sample
                self._generation += 1
                self._pending = None
                self._status.content = self._drawn_status
                return
            self._generation += 1
            self._pending = (self._generation, design, key)
            self._status.content = SAMPLING_STATUS
        self._session.debounce(DEBOUNCE_KEY, self._sample_pending, delay_s=delay_s)

    def _sample_pending(self) -> None:
        """Sample and draw the newest requested cloud (debounce timer thread)."""
        with self._lock:
            if self._pending is None or self._closed:
                return
            generation, design, key = self._pending
        try:
            layers = cloud_layers(design, tool_force_n=key[-1])
        except Exception as exc:
            self._session.show_message("manipulator", f"workspace failed: {exc}", kind="error")
            return
        with self._lock:
            self.samplings += 1
            if generation != self._generation or self._closed:
                return  # a newer request (or the cloud switched off) superseded this one
            self._pending = None
            with self._session.client.atomic():
                counts: dict[str, int] = {}
                for name in LAYERS:
                    points, colors = layers[name]
                    handle = self._layers[name]
                    count = counts[name] = len(points)
                    handle.points = np.asarray(points if count else np.zeros((1, 3)), np.float32)
                    handle.colors = (np.broadcast_to(np.asarray(colors, np.uint8),
                                                     (count, 3)).copy()
                                     if count else np.zeros((1, 3), np.uint8))
                self._drawn_key = key
                self._drawn_status = cloud_status(layers)
                self._status.content = self._drawn_status
                self._counts = counts  # published with the drawn cloud
                self._apply_visibility_locked()
            self.draws += 1
            self._drawn.notify_all()
        self._session.client.flush()

    def _toggle_cloud(self) -> None:
        on = bool(self._show_cloud.value)
        self._show_tool.visible = on
        self._show_cog.visible = on
        if on:
            design = self._design or self._session.design
            self._request_cloud(design, delay_s=0.0)
            with self._lock:  # a cloud of older inputs stays hidden until the new one is drawn
                if self._drawn_key is not None and self._drawn_key == self._requested_key:
                    self._apply_visibility_locked()
            return
        with self._lock:
            self._cancel_locked()
            self._status.content = OFF_STATUS
            self._apply_visibility_locked()

    def _force_changed(self) -> None:
        design = self._design
        if design is None or design.manipulator is None:
            return
        self._show_wrench(design)
        self._request_cloud(design)

    def _cancel_locked(self) -> None:
        """Drop the pending request (caller holds the lock); the drawn cloud is kept hidden."""
        self._generation += 1
        self._pending = None
        self._requested_key = None

    def _apply_visibility(self) -> None:
        with self._lock:
            self._apply_visibility_locked()

    def _apply_visibility_locked(self) -> None:
        shown = {"tool": bool(self._show_tool.value), "cog": bool(self._show_cog.value)}
        on = bool(self._show_cloud.value) and self._design is not None \
            and self._design.manipulator is not None
        for name, handle in self._layers.items():
            visible = on and shown[name.split("_")[0]] and self._counts.get(name, 0) > 0
            if handle.visible != visible:
                handle.visible = visible

    def wait_drawn(self, draws: int, *, timeout: float = 30.0) -> bool:
        """Block until at least ``draws`` clouds have been drawn; ``False`` on timeout."""
        with self._drawn:
            return self._drawn.wait_for(lambda: self.draws >= draws, timeout=timeout)

    def close(self, session: Session) -> None:
        with self._lock:
            self._closed = True
            self._cancel_locked()
