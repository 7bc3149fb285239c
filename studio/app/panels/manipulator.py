"""Manipulator workspace: reachable tool positions and composite-CoG cloud by hover margin.

Numbers come from :mod:`studio.manipulator` (the CoG workspace of
:func:`~studio.manipulator.workspace.workspace` and
:func:`~studio.manipulator.report.manipulator_report`); this panel only draws
them. Its widgets sit in the "Arm" tab under the joint sliders of
:class:`studio.app.panels.arm.ArmPanel`: the payload slider edits
``[manipulator] payload_kg``, the tool-force input is a what-if load for the
cloud only. The cloud is sampled on a thread of its own (it never blocks a
slider drag); the base wrench of the posed arm is updated on every change.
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

SAMPLES = 20_000
"""Joint-space samples per cloud (about 60 ms on one core)."""
INFEASIBLE_RGB = (220, 30, 30)
"""Colour of configurations the airframe cannot hold."""
PAYLOAD_MAX_KG = 8.0
"""Upper end of the payload slider (the design file accepts up to 100 kg)."""

NOTE = """\
**What am I looking at?** Every dot is one arm configuration sampled within the
joint limits (§5.2, Fig 5.1–5.2): large dots are where the tool can be, small dots
the composite centre of gravity of body + arm + payload in that configuration.
Colour is the static-hover margin min(ω², ω_max² − ω²)/ω_max² of the rotor nearest
a limit when the level airframe holds that CoG (Eq 2.22 through A⁺), from yellow
(the smallest margin in this cloud) through green to blue (the largest; both
printed above), **red: infeasible** (a rotor would saturate or reverse, or the
airframe cannot make that wrench). The tool force is a
constant load on the tool (body axes) for this cloud only — the region where the
airframe can hold it. The base wrench is the iterative Newton–Euler reaction of
the posed, still arm on the body (App. B).
"""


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
        "feasible_fraction": ws.feasible_fraction,
        "margin_range": (float(ws.margin.min()), float(ws.margin.max())),
        "color_range": (low, high),
    }


def wrench_html(report: dict[str, Any]) -> str:
    """Table of the posed arm's base wrench and hover status (from ``manipulator_report``)."""
    w = report["base_wrench"]
    cells = "".join(f"<td style='text-align:right'>{v:+.3f}</td>" for v in w)
    status = ("<b style='color:#1b5e20'>hover feasible</b>" if report["hover_feasible"]
              else "<b style='color:#b71c1c'>hover INFEASIBLE</b>")
    cog = report["composite_cog_m"]
    limit = report.get("max_payload_kg")
    limit_text = "unlimited" if limit is None else f"{limit:.2f} kg"
    return (
        "<div style='padding:0 0.6em;font-size:0.8em'>"
        "<div>Base wrench of the posed arm on the body (FLU, at the body origin):</div>"
        "<table style='width:100%;border-collapse:collapse'><tr>"
        + "".join(f"<th>{h}</th>" for h in ("Fx N", "Fy N", "Fz N", "Mx N·m", "My N·m", "Mz N·m"))
        + f"</tr><tr>{cells}</tr></table>"
        f"<div>{status}, margin {report['hover_margin']:.3f}; composite mass "
        f"{report['composite_mass_kg']:.3f} kg, CoG ({cog[0]:+.3f}, {cog[1]:+.3f}, "
        f"{cog[2]:+.3f}) m; largest payload at this pose {html.escape(limit_text)}.</div></div>"
    )


class ManipulatorPanel:
    """Workspace cloud, payload slider and base-wrench readout of the arm."""

    def __init__(self) -> None:
        self._layers: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._cloud_key: Any = None
        self._generation = 0
        self._lock = threading.Lock()
        self._closed = False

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
                    hint="Load on the tool in body axes (x fwd, y left, z up), cloud only")
                self._force.on_update(session.guarded(lambda _e: self._refresh_cloud(force=True)))
                self._show_tool = gui.add_checkbox("Show reachable tool positions", True)
                self._show_cog = gui.add_checkbox("Show composite-CoG cloud", True)
                for box in (self._show_tool, self._show_cog):
                    box.on_update(session.guarded(lambda _e: self._apply_visibility()))
                self._status = gui.add_html("")
                gui.add_markdown(NOTE)
        for name, size in (("tool_ok", 0.006), ("tool_bad", 0.009), ("cog_ok", 0.003),
                           ("cog_bad", 0.005)):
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

    # -- update ----------------------------------------------------------------------------

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        m = design.manipulator
        self._folder.visible = m is not None
        if m is None:
            for handle in (*self._layers.values(), self._cog_marker):
                handle.visible = False
            self._cloud_key = None
            return
        if previous is None or previous.manipulator != m or previous.body != design.body \
                or previous.airframe != design.airframe or previous.rotor != design.rotor:
            from studio.manipulator.report import manipulator_report

            report = manipulator_report(design)
            self._wrench.content = wrench_html(report)
            self._cog_marker.position = tuple(report["composite_cog_m"])
            self._cog_marker.visible = True
        self._refresh_cloud(design=design)

    def _cloud_inputs(self, design: Design) -> Any:
        m = design.manipulator
        pose_free = None if m is None else (m.joint_rows, m.joint_min_deg, m.joint_max_deg,
                                            m.dh_alpha_deg, m.dh_a_m, m.dh_d_m, m.dh_theta_deg,
                                            m.link_mass_kg, m.link_com_m, m.mount_position_m,
                                            m.mount_rpy_deg, m.payload_kg)
        return (pose_free, design.airframe, design.rotor, design.body,
                tuple(float(v) for v in self._force.value))

    def _refresh_cloud(self, design: Design | None = None, *, force: bool = False) -> None:
        design = design or self._session.design
        if design.manipulator is None:
            return
        key = self._cloud_inputs(design)
        with self._lock:
            if key == self._cloud_key and not force:
                return
            self._cloud_key = key
            self._generation += 1
            generation = self._generation
        self._status.content = ("<div style='padding:0 0.6em;font-size:0.8em;color:#666'>"
                                f"sampling {SAMPLES:,} configurations…</div>")
        tool_force = key[-1]
        thread = threading.Thread(target=self._compute, args=(design, tool_force, generation),
                                  daemon=True, name="manipulator-cloud")
        thread.start()

    def _compute(self, design: Design, tool_force: tuple[float, float, float],
                 generation: int) -> None:
        try:
            layers = cloud_layers(design, tool_force_n=tool_force)
        except Exception as exc:
            self._session.show_message("manipulator", f"workspace failed: {exc}", kind="error")
            return
        with self._lock:
            if generation != self._generation or self._closed:
                return  # a newer request superseded this one
            counts: dict[str, int] = {}
            for name in ("tool_ok", "tool_bad", "cog_ok", "cog_bad"):
                points, colors = layers[name]
                handle = self._layers[name]
                count = counts[name] = len(points)
                handle.points = np.asarray(points if count else np.zeros((1, 3)), np.float32)
                handle.colors = (np.broadcast_to(np.asarray(colors, np.uint8), (count, 3)).copy()
                                 if count else np.zeros((1, 3), np.uint8))
            self._apply_visibility(counts)
            self._counts = counts  # published last: readers see a fully drawn cloud
        lo, hi = layers["margin_range"]
        c_lo, c_hi = layers["color_range"]
        self._status.content = (
            "<div style='padding:0 0.6em;font-size:0.8em'>"
            f"{SAMPLES:,} samples: <b>{layers['feasible_fraction']:.1%}</b> of the joint space can "
            f"be held in level hover (margin {lo:+.3f} … {hi:+.3f}). Colour: "
            f"<span style='color:#b08800'>yellow</span> = margin {c_lo:.3f} → "
            f"<span style='color:#2856c8'>blue</span> = {c_hi:.3f}; "
            "<span style='color:#dc1e1e'>red = infeasible</span>.</div>")

    def _apply_visibility(self, counts: dict[str, int] | None = None) -> None:
        counts = self._counts if counts is None else counts
        shown = {"tool": self._show_tool.value, "cog": self._show_cog.value}
        has_arm = self._session.design.manipulator is not None
        for name, handle in self._layers.items():
            kind = name.split("_")[0]
            handle.visible = bool(shown[kind]) and has_arm and counts.get(name, 0) > 0

    def close(self, session: Session) -> None:
        with self._lock:
            self._closed = True
