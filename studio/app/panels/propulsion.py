"""Propulsion: part pickers with search, the mass budget as a bar, hover time, current and
the verdicts live, and hover time over β for the current parts (issue 19).

Every number comes from :mod:`studio.propulsion` (the chain applied to the allocation the
studio flies); the panel only shows it. A pick edits ``[propulsion]``; a design without the
section gets one from the seed's parts with a frame mass that keeps its body mass (the
button says so), so nothing changes until the user asks.
"""

from __future__ import annotations

import dataclasses
import html
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.app import plots
from studio.app.tables import Column, html_table
from studio.design import Design
from studio.propulsion import catalogue

if TYPE_CHECKING:
    from studio.app.session import Session

TILT_GRID_DEG = np.linspace(0.0, 80.0, 41)
"""β samples of the hover-time chart."""
SEED_PARTS = {"motor": "T-Motor MN4006 KV380", "propeller": "Multistar Timber T-Style 13x4.4",
              "esc": "Hobbywing X-Rotor 40A", "battery": "Turnigy 8000mAh 6S"}
"""The parts a design without ``[propulsion]`` starts from (the seed's)."""
BUDGET_COLOURS = {"frame_kg": "#9e9e9e", "motors_kg": plots.PALETTE[0],
                  "propellers_kg": plots.PALETTE[2], "escs_kg": plots.PALETTE[4],
                  "battery_kg": plots.PALETTE[1], "arm_kg": plots.PALETTE[3],
                  "payload_kg": plots.PALETTE[5]}
"""Segment colours of the mass bar."""
BUDGET_LABELS = {"frame_kg": "frame", "motors_kg": "motors", "propellers_kg": "propellers",
                 "escs_kg": "ESCs", "battery_kg": "battery", "arm_kg": "arm",
                 "payload_kg": "payload"}
TABLE_COLUMNS = (Column("quantity"), Column("value", "right", mono=True, nowrap=True))


def _fmt(x: float | None, spec: str = ".3g", unit: str = "") -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{format(x, spec)}{unit}"


def with_seed_parts(design: Design) -> Design:
    """``design`` with the seed's parts and a frame mass that keeps its body mass."""
    from studio.design.propulsion import Propulsion, body_mass_kg

    probe = Propulsion(**SEED_PARTS, frame_mass_kg=1.0)
    frame = design.body.mass_kg - (body_mass_kg(probe, design.airframe.rotor_count) - 1.0)
    section = dataclasses.replace(probe, frame_mass_kg=max(frame, 0.001))
    return dataclasses.replace(design, propulsion=section)


def mass_bar_html(budget: dict[str, float]) -> str:
    """The mass budget as one stacked bar with a legend (kg)."""
    keys = [k for k in BUDGET_COLOURS if budget.get(k, 0.0) > 0.0]
    total = sum(budget[k] for k in keys) or 1.0
    segs = "".join(
        f"<div title='{BUDGET_LABELS[k]} {budget[k]:.3f} kg' style='width:"
        f"{100 * budget[k] / total:.2f}%;background:{BUDGET_COLOURS[k]}'></div>" for k in keys)
    legend = " ".join(
        f"<span style='white-space:nowrap'><span style='display:inline-block;width:0.8em;"
        f"height:0.8em;background:{BUDGET_COLOURS[k]}'></span> {BUDGET_LABELS[k]} "
        f"{budget[k]:.3f}</span>" for k in keys)
    return (f"<div style='font-size:0.82em;padding:0 0.5em'><b>Mass budget</b> — flying "
            f"{budget['flying_kg']:.3f} kg (body {budget['body_kg']:.3f} kg; the parts add up "
            f"to {budget['parts_body_kg']:.3f} kg)"
            f"<div id='studio-mass-bar' style='display:flex;height:1.2em;margin:0.3em 0;"
            f"border:1px solid #ccc'>{segs}</div>{legend}</div>")


class PropulsionPanel:
    """The Propulsion tab."""

    def __init__(self) -> None:
        self._curve: tuple[Design, np.ndarray | None] | None = None
        self._pickers: dict[str, Any] = {}

    def build(self, session: Session) -> None:
        gui = session.gui
        with session.tab("Propulsion"):
            self.summary = gui.add_html("")
            self.search = gui.add_text("Search parts", initial_value="",
                                       hint="filters the pickers by name, maker or source")
            for kind in catalogue.KINDS:
                options = list(catalogue.names(kind))
                label = "ESC" if kind == "esc" else kind.capitalize()
                self._pickers[kind] = gui.add_dropdown(label, options,
                                                       initial_value=SEED_PARTS[kind])
            self.add_parts = gui.add_button("Use the seed's parts (keeps the body mass)",
                                            hint="adds a [propulsion] section to this design")
            self.budget = gui.add_html("")
            self.table = gui.add_html("")
            self.worst = gui.add_html("")
            x0 = np.array([0.0, 1.0])
            self.plot = gui.add_uplot(
                (x0, x0, x0),
                ({"label": "β (°)"},
                 plots.series("hover time, these parts", plots.PALETTE[0]),
                 plots.series("this design (black dot)", "#000000", points=True,
                              show_line=False)),
                legend={"live": False}, cursor={"points": {"show": False}},  # type: ignore[arg-type]
                title="Hover time over β (same parts, arm at its pose)", aspect=1.6,
                scales=plots.scales(y=(0.0, 40.0)),
                axes=({"label": "β (°)"}, {"label": "hover time (min)"}))
            gui.add_markdown("Baseline chain of docs/PROPULSION.md: ISA air, C_T/C_P propeller, "
                             "Kv/R_m/I₀ motor, ESC η, battery fixed point, u = 0.85.")
        self.search.on_update(session.guarded(lambda _e: self._filter()))
        for kind, picker in self._pickers.items():
            picker.on_update(session.guarded(lambda _e, k=kind: self._pick(session, k)))
        self.add_parts.on_click(session.guarded(
            lambda _e: session.propose(with_seed_parts, source=self.add_parts)))
        session.add_sync(self._sync)

    def _schedule_worst(self, session: Session, design: Design) -> None:
        """The worst arm pose needs the sampled workspace: computed once a drag settles."""
        if design.manipulator is None:
            self.worst.content = ""
            return

        def run() -> None:
            from studio.propulsion.evaluate import worst_pose_hover

            if session.design != design:
                return
            worst = worst_pose_hover(design)
            text = "—" if worst is None else _fmt(worst.time_min, ".2f", " min")
            self.worst.content = (
                "<div id='studio-worst-pose' style='font-size:0.82em;padding:0 0.5em'>"
                f"Worst arm pose of 2,000 sampled: hover time {html.escape(text)}</div>")

        session.debounce("propulsion-worst-pose", run, delay_s=0.4)

    def _filter(self) -> None:
        for kind, picker in self._pickers.items():
            found = [p.name for p in catalogue.search(kind, self.search.value)]
            current = picker.value
            if current not in found:
                found = [current, *found]
            picker.options = found

    def _pick(self, session: Session, kind: str) -> None:
        design = session.design
        value = self._pickers[kind].value
        if design.propulsion is None:
            design = with_seed_parts(design)
            session.propose(dataclasses.replace(
                design, propulsion=dataclasses.replace(design.propulsion, **{kind: value})),
                source=self._pickers[kind])
            return
        if getattr(design.propulsion, kind) != value:
            session.edit("propulsion", source=self._pickers[kind], **{kind: value})

    def _sync(self, design: Design, skip: object) -> None:
        if design.propulsion is None:
            return
        for kind, picker in self._pickers.items():
            if picker is skip:
                continue
            name = getattr(design.propulsion, kind)
            if name not in picker.options:
                picker.options = [name, *picker.options]
            picker.value = name

    def derive(self, design: Design) -> dict[str, Any]:
        """Everything the tab shows for ``design`` (pure; cached library calls)."""
        from studio.propulsion.curves import hover_time_over_tilt
        from studio.propulsion.evaluate import propulsion_result

        res = propulsion_result(design, worst_pose=False)  # the workspace search is debounced
        if res is None:
            return {"result": None}
        key = dataclasses.replace(design, airframe=dataclasses.replace(design.airframe,
                                                                       tilt_deg=0.0))
        if self._curve is None or self._curve[0] != key:
            self._curve = (key, hover_time_over_tilt(design, TILT_GRID_DEG))
        return {"result": res, "curve": self._curve[1]}

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        view = self.derive(design)
        res = view["result"]
        self.add_parts.visible = res is None
        for picker in self._pickers.values():
            picker.disabled = False
        if res is None:
            self.summary.content = (
                "<div id='studio-propulsion' style='font-size:0.85em;padding:0 0.5em'>This "
                "design names no parts: pick one, or use the seed's parts, to see its mass "
                "budget, current and hover time.</div>")
            self.budget.content = self.table.content = ""
            return
        h = res.hover
        verdicts = "".join(f"<li style='color:#c62828'>{html.escape(v)}</li>"
                           for v in res.verdicts)
        warnings = "".join(f"<li style='color:#8d6e00'>{html.escape(w)}</li>"
                           for w in res.warnings)
        ok = "" if res.verdicts else "<li style='color:#2e7d32'>no problems found</li>"
        self.summary.content = (
            "<div id='studio-propulsion' style='font-size:0.85em;padding:0 0.5em'>"
            f"<div style='font-size:1.4em'><b id='studio-hover-time'>"
            f"{_fmt(h.time_min, '.1f')}</b> min hover"
            f" · {_fmt(h.battery_current_a, '.1f')} A · {_fmt(h.power_total_w, '.0f')} W</div>"
            f"<ul style='margin:0.2em 0;padding-left:1.2em'>{verdicts}{ok}{warnings}</ul></div>")
        self.budget.content = mass_bar_html(res.mass_budget)
        self._schedule_worst(session, design)
        rows = [
            ("hover time, design pose", _fmt(h.time_min, ".2f", " min")),
            ("hover time, without the arm", _fmt(res.hover_without_arm.time_min, ".2f", " min")),
            ("hover speeds", f"{_fmt(float(np.min(h.speeds_rad_s)), '.0f')}–"
                             f"{_fmt(float(np.max(h.speeds_rad_s)), '.0f')} rad/s"),
            ("pack voltage at hover", _fmt(h.battery_voltage_v, ".2f", " V")),
            ("full-throttle current", _fmt(res.full_throttle_current_a, ".1f", " A")
             + f" ({_fmt(res.full_throttle_motor_current_a, '.1f')} A per motor)"),
            ("thrust-to-weight", _fmt(res.thrust_to_weight, ".2f")),
            ("ω_max in use / from the parts",
             f"{_fmt(res.in_use['max_speed_rad_s'], '.0f')} / "
             f"{_fmt(res.from_parts['max_speed_rad_s'], '.0f')} rad/s"),
            ("b in use / from the parts", f"{res.in_use['thrust_coeff']:.3g} / "
                                          f"{res.from_parts['thrust_coeff']:.3g}"),
            ("air density", _fmt(res.air_density_kg_m3, ".4f", " kg/m³")),
        ]
        # as the readouts: clear of the panel scroll bar, which lies over its right edge
        table = html_table(TABLE_COLUMNS, [(html.escape(k), html.escape(v)) for k, v in rows],
                           header=False, full_width=True)
        self.table.content = (f"<div id='studio-propulsion-table' style='padding:0 0.5em;"
                              f"font-size:0.8em'>{table}</div>")
        curve = view["curve"]
        if curve is not None:
            beta = design.airframe.tilt_deg
            grid = plots.with_point(TILT_GRID_DEG, beta)
            times = np.interp(grid, TILT_GRID_DEG, curve)
            mark = plots.marker(grid, beta, h.time_min if math.isfinite(h.time_min) else np.nan)
            self.plot.data = (grid, times, mark)
            finite = curve[np.isfinite(curve)]
            top = max(float(finite.max()) if finite.size else 1.0, 1.0)
            plots.set_scales(self.plot, plots.scales(y=(0.0, plots.nice_ceil(1.1 * top))))


__all__ = ["PropulsionPanel", "mass_bar_html", "with_seed_parts"]
