"""Chapter 3 figures: the allocation bases on the airframe (Fig 3.1) and the four
fully-actuated hexrotor solutions (Fig 3.2), drawn from the studio's own geometry,
basis E and efficiency metrics.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from studio.analysis.bases import nrotor_basis
from studio.analysis.decomposition import fully_actuated_solutions
from studio.analysis.efficiency import efficiency
from studio.design import Design, load_preset, with_changes
from studio.figures.base import SPIN_COLOURS, FigureContext
from studio.geometry import RotorGeometry, rotor_geometry


def hexrotor_base(design: Design) -> Design:
    """``design`` when it is a 6-rotor S1 airframe, else the prototype (Fig 3.x are hexrotors)."""
    a = design.airframe
    if a.rotor_count == 6 and a.orientation_class == "S1":
        return design
    return load_preset("prototype")


def _spin_label(q: int) -> str:
    return "CCW" if q < 0 else "CW"


def _airframe_traces(geometry: RotorGeometry, *, xaxis: str, yaxis: str,
                     show_legend: bool) -> list[Any]:
    """Top view (x forward up the page, y left) of arms, rotor discs, thrust tilt and spin."""
    import plotly.graph_objects as go

    traces: list[Any] = []
    pos = geometry.positions_m
    span = float(np.max(np.hypot(pos[:, 0], pos[:, 1])))
    disc = 0.28 * span
    theta = np.linspace(0.0, 2 * np.pi, 49)
    seen: set[int] = set()
    for i in range(geometry.rotor_count):
        # Page coordinates: right = −y (body right), up = +x (forward).
        px, py = -pos[i, 1], pos[i, 0]
        traces.append(go.Scatter(x=[0.0, px], y=[0.0, py], mode="lines", showlegend=False,
                                 line={"color": "#555555", "width": 4}, xaxis=xaxis,
                                 yaxis=yaxis, hoverinfo="skip"))
        q = int(geometry.spin[i])
        legend = show_legend and q not in seen
        seen.add(q)
        traces.append(go.Scatter(
            x=px + disc * np.cos(theta), y=py + disc * np.sin(theta), mode="lines",
            line={"color": SPIN_COLOURS[q], "width": 2}, fill="toself", opacity=0.5,
            name=f"q = {q:+d} ({_spin_label(q)} seen from above)", legendgroup=str(q),
            showlegend=legend, xaxis=xaxis, yaxis=yaxis))
        ax = geometry.axes[i]
        tip = (px - 2.5 * disc * ax[1], py + 2.5 * disc * ax[0])
        if float(np.hypot(ax[0], ax[1])) > 1e-6:  # thrust tilt (none on a parallel frame)
            traces.append(go.Scatter(x=[px, tip[0]], y=[py, tip[1]], mode="lines+markers",
                                     marker={"symbol": "arrow", "angleref": "previous",
                                             "size": 10, "color": "#222222"},
                                     line={"color": "#222222", "width": 2}, showlegend=False,
                                     xaxis=xaxis, yaxis=yaxis, hoverinfo="skip"))
        label = f"{i + 1} {'↺' if q < 0 else '↻'}"
        out = 1.0 + 2.3 * disc / max(float(np.hypot(px, py)), 1e-9)  # outside the disc
        traces.append(go.Scatter(x=[px * out], y=[py * out], mode="text", text=[label],
                                 textfont={"size": 13}, showlegend=False, xaxis=xaxis,
                                 yaxis=yaxis, hoverinfo="skip"))
    return traces


def _grid(rows: int, cols: int, titles: list[str]) -> Any:
    from plotly.subplots import make_subplots

    return make_subplots(rows=rows, cols=cols, subplot_titles=titles,
                         horizontal_spacing=0.06, vertical_spacing=0.1)


def _axis_names(fig: Any, k: int) -> tuple[str, str]:
    suffix = "" if k == 0 else str(k + 1)
    return f"x{suffix}", f"y{suffix}"


def _square_axes(fig: Any, count: int, extent: float) -> None:
    for k in range(count):
        suffix = "" if k == 0 else str(k + 1)
        fig.layout[f"xaxis{suffix}"].update(range=[-extent, extent], visible=False)
        fig.layout[f"yaxis{suffix}"].update(range=[-extent, extent], visible=False,
                                            scaleanchor=f"x{suffix}", scaleratio=1)


def four_solutions(ctx: FigureContext) -> Any:
    """Fig 3.2: the four (s_α, q1) solutions at the design's β, with ε_τx and ε_τz of each."""
    base = hexrotor_base(ctx.design)
    beta = base.airframe.tilt_deg
    sols = fully_actuated_solutions(beta)
    designs = [with_changes(base, "airframe", alpha_sign=s.alpha_sign, spin_q1=s.spin_q1)
               for s in sols]
    titles = []
    for s, d in zip(sols, designs, strict=True):
        e = efficiency(d)
        titles.append(f"({s.letter}) α1 = {90 * s.alpha_sign:+d}°, rotor 1 "
                      f"{s.rotor1_direction.upper()} — {s.sign_relation}<br>"
                      f"ε_τx = {e.eps_tau_x:.3f}, ε_τz = {e.eps_tau_z:.1f}")
    fig = _grid(2, 2, titles)
    for k, d in enumerate(designs):
        xa, ya = _axis_names(fig, k)
        for tr in _airframe_traces(rotor_geometry(d), xaxis=xa, yaxis=ya, show_legend=k == 0):
            fig.add_trace(tr)
    extent = 0.5 * base.airframe.cross_span_m * 2.0
    _square_axes(fig, 4, extent)
    fig.update_layout(title=f"Four fully-actuated hexrotor solutions at β = {beta:g}° "
                            "(top view, forward up; arrows: thrust tilt)",
                      legend={"orientation": "h", "y": -0.04})
    return fig


_BASIS_PANELS: tuple[tuple[int, str], ...] = ((2, "(a) throttle E3"), (3, "(b) roll E4"),
                                              (4, "(c) pitch E5"), (5, "(d) yaw E6"))


def basis_correspondence(ctx: FigureContext) -> Any:
    """Fig 3.1: each rotor's share of throttle, roll, pitch and yaw effort (rows of E)."""
    import plotly.graph_objects as go

    base = hexrotor_base(ctx.design)
    parallel = with_changes(base, "airframe", tilt_deg=0.0)
    geometry = rotor_geometry(parallel)
    e = nrotor_basis(geometry.rotor_count)
    fig = _grid(2, 2, [t for _, t in _BASIS_PANELS])
    pos = geometry.positions_m
    for k, (row, _) in enumerate(_BASIS_PANELS):
        xa, ya = _axis_names(fig, k)
        for tr in _airframe_traces(geometry, xaxis=xa, yaxis=ya, show_legend=k == 0):
            fig.add_trace(tr)
        values = e[row]
        scale = float(np.max(np.abs(values)))
        fig.add_trace(go.Scatter(
            x=-pos[:, 1], y=pos[:, 0], mode="markers+text",
            marker={"size": 10 + 30 * np.abs(values) / scale,
                    "color": ["#2ca02c" if v > 1e-12 else "#d62728" if v < -1e-12 else "#bbbbbb"
                              for v in values], "opacity": 0.6,
                    "line": {"color": "black", "width": 1}},
            text=[f"{v:+.2f}" for v in values], textposition="middle center",
            showlegend=False, xaxis=xa, yaxis=ya, name=f"E row {row + 1}"))
    extent = 0.5 * parallel.airframe.cross_span_m * 2.0
    _square_axes(fig, 4, extent)
    fig.update_layout(title="Basis rows E3…E6 on the parallel hexrotor (green: more speed², "
                            "red: less; marker area ∝ |E_ki|)",
                      legend={"orientation": "h", "y": -0.04})
    return fig
