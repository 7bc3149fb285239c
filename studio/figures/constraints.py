"""Chapter 4 constraint-space figures for n = 4–12 (Fig 4.1–4.28).

Everything drawn comes from :mod:`studio.analysis.polytopes` (force polygon,
attitude polytope, roll/pitch slice) and :func:`studio.analysis.efficiency.power_factors`
(the c_p circles); the only geometry done here is the 2-D outline of a projected
polytope for the front and side views (a convex hull of its vertices).
"""

from __future__ import annotations

import itertools
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

from studio.analysis.efficiency import power_factors
from studio.analysis.polytopes import Polygon, attitude_polytope, attitude_slice, force_polygon
from studio.design import Design, load_preset, with_changes
from studio.figures.base import FigureContext

ROTOR_NAMES: dict[int, str] = {4: "quadrotor", 6: "hexrotor", 8: "octorotor", 10: "decarotor",
                               12: "dodecarotor"}
"""Names of the rotor counts drawn in Chapter 4."""


@lru_cache(maxsize=16)
def tilted_design(n: int) -> Design:
    """The prototype with ``n`` rotors (S1, β = 30°): the shapes depend on n only."""
    return with_changes(load_preset("prototype"), "airframe", rotor_count=n)


def _closed(v: np.ndarray) -> tuple[list[float], list[float]]:
    loop = np.vstack([v, v[:1]])
    return loop[:, 0].tolist(), loop[:, 1].tolist()


def polygon_sides(n: int) -> int | None:
    """Sides of the n-rotor force polygon (None without planar force)."""
    poly = force_polygon(tilted_design(n))
    return None if poly is None else poly.edges


def force_polygon_figure(n: int) -> Any:
    """The force polygon (u′1/u′3, u′2/u′3) of an n-rotor with its c_p circles (Fig 4.1 for
    n = 6; 4.17, 4.21, 4.25 for 8, 10, 12). x is the first basis axis (forward for s_α = +1)."""
    import plotly.graph_objects as go

    poly = force_polygon(tilted_design(n))
    fig = go.Figure()
    if poly is None:
        fig.add_annotation(text=f"n = {n}: no independent planar force (forward ∥ pitch)",
                           showarrow=False, x=0, y=0)
        fig.update_layout(title=f"Force polygon, n = {n}: none")
        return fig
    # Page: right = −u′2 (lateral left is +y), up = +u′1 (forward), like the seed's BX up.
    xs, ys = _closed(np.column_stack([-poly.vertices[:, 1], poly.vertices[:, 0]]))
    fig.add_trace(go.Scatter(x=xs, y=ys, fill="toself", mode="lines+markers",
                             name=f"force polygon ({poly.edges} sides)",
                             line={"color": "#2ca02c", "width": 2},
                             fillcolor="rgba(44,160,44,0.25)"))
    cp = power_factors(n)
    theta = np.linspace(0, 2 * np.pi, 241)
    shown: list[float] = []
    for key, label in (("x_plus", "+u′1 (forward)"), ("lateral", "±u′2 (lateral)"),
                       ("x_minus", "−u′1 (backward)")):
        value = cp[key]
        if any(abs(value - s) < 1e-9 for s in shown):
            continue
        shown.append(value)
        r = float(np.sqrt(value))
        fig.add_trace(go.Scatter(x=r * np.cos(theta), y=r * np.sin(theta), mode="lines",
                                 line={"dash": "dash", "width": 1.5},
                                 name=f"c_p = {value:.4g} along {label}"))
    fig.add_trace(go.Scatter(x=[0], y=[0], mode="markers", marker={"color": "black"},
                             name="hover (no planar force)"))
    lim = 1.08 * max(float(np.max(np.abs(poly.vertices))), float(np.sqrt(max(shown))))
    fig.update_xaxes(title_text="−u′2/u′3 (right)", range=[-lim, lim], zeroline=True)
    fig.update_yaxes(title_text="u′1/u′3 (forward for s_α = +1)", range=[-lim, lim],
                     scaleanchor="x", scaleratio=1, zeroline=True)
    fig.update_layout(title=f"Force constraints of a fully-actuated {ROTOR_NAMES.get(n, n)} "
                            f"(n = {n}): {poly.edges}-sided polygon")
    return fig


def _mesh(n: int) -> tuple[np.ndarray, list[int], list[int], list[int]]:
    poly = attitude_polytope(tilted_design(n))
    ii: list[int] = []
    jj: list[int] = []
    kk: list[int] = []
    for facet in poly.facets:
        for a, b in itertools.pairwise(facet[1:]):
            ii.append(facet[0])
            jj.append(a)
            kk.append(b)
    return np.asarray(poly.vertices), ii, jj, kk


def _edges3d(n: int) -> tuple[list[float | None], list[float | None], list[float | None]]:
    poly = attitude_polytope(tilted_design(n))
    v = poly.vertices
    xs: list[float | None] = []
    ys: list[float | None] = []
    zs: list[float | None] = []
    for facet in poly.facets:
        for idx in (*facet, facet[0]):
            xs.append(float(v[idx, 0]))
            ys.append(float(v[idx, 1]))
            zs.append(float(v[idx, 2]))
        xs.append(None)
        ys.append(None)
        zs.append(None)
    return xs, ys, zs


def slice_polygon(n: int, yaw_ratio: float) -> Polygon | None:
    """The roll/pitch slice of the n-rotor attitude polytope at u′6/u′3 = ``yaw_ratio``."""
    return attitude_slice(tilted_design(n), yaw_ratio)


def attitude_iso_figure(n: int, yaw_ratio: float = 0.0) -> Any:
    """Isometric view of the attitude polytope with the slice at ``yaw_ratio`` (Fig 4.2, 4.5,
    4.8, 4.11, 4.14, 4.18, 4.22, 4.26)."""
    import plotly.graph_objects as go

    v, ii, jj, kk = _mesh(n)
    facets = len(attitude_polytope(tilted_design(n)).facets)
    fig = go.Figure()
    fig.add_trace(go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=ii, j=jj, k=kk, color="#17becf",
                            opacity=0.35, flatshading=True, name=f"attitude polytope "
                            f"({facets} facets)", showlegend=True))
    xs, ys, zs = _edges3d(n)
    fig.add_trace(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line={"color": "#0b5563",
                                                                      "width": 3},
                               name="edges"))
    sl = slice_polygon(n, yaw_ratio)
    if sl is not None:
        sx, sy = _closed(sl.vertices)
        fig.add_trace(go.Scatter3d(x=sx, y=sy, z=[yaw_ratio] * len(sx), mode="lines",
                                   line={"color": "black", "width": 6},
                                   name=f"roll/pitch slice at u′6/u′3 = {yaw_ratio:.4g} "
                                        f"({sl.edges} sides)"))
    fig.update_layout(
        title=f"Attitude constraints of the {ROTOR_NAMES.get(n, n)} (n = {n}), isometric view",
        scene={"xaxis_title": "u′4/u′3 (roll)", "yaxis_title": "u′5/u′3 (pitch)",
               "zaxis_title": "u′6/u′3 (yaw)", "aspectmode": "data",
               "camera": {"eye": {"x": 1.5, "y": 1.5, "z": 1.1}}},
        legend={"orientation": "h", "y": -0.02})
    return fig


def _outline(points: np.ndarray) -> np.ndarray:
    hull = ConvexHull(points)
    return points[hull.vertices]


def attitude_top_figure(n: int, yaw_ratios: tuple[float, ...] = (0.0,)) -> Any:
    """Top view: the roll/pitch slices at ``yaw_ratios`` inside the polytope's shadow (Fig 4.3,
    4.6, 4.9, 4.12, 4.15, 4.19, 4.23, 4.27)."""
    import plotly.graph_objects as go

    v = np.asarray(attitude_polytope(tilted_design(n)).vertices)
    shadow = _outline(v[:, :2])
    fig = go.Figure()
    sx, sy = _closed(shadow)
    fig.add_trace(go.Scatter(x=sx, y=sy, mode="lines", fill="toself",
                             line={"color": "#17becf"}, fillcolor="rgba(23,190,207,0.15)",
                             name="polytope seen from above"))
    palette = ("black", "#d62728", "#1f77b4", "#9467bd", "#ff7f0e", "#2ca02c")
    for k, r in enumerate(yaw_ratios):
        sl = slice_polygon(n, r)
        if sl is None:
            continue
        px, py = _closed(sl.vertices)
        fig.add_trace(go.Scatter(x=px, y=py, mode="lines+markers",
                                 line={"color": palette[k % len(palette)], "width": 2.5},
                                 name=f"u′6/u′3 = {r:.4g}: {sl.edges} sides"))
    fig.update_xaxes(title_text="u′4/u′3 (roll)", zeroline=True)
    fig.update_yaxes(title_text="u′5/u′3 (pitch)", scaleanchor="x", scaleratio=1, zeroline=True)
    fig.update_layout(title=f"Attitude constraints of the {ROTOR_NAMES.get(n, n)} (n = {n}), "
                            "top view with roll/pitch slices")
    return fig


def projection_sides(n: int) -> tuple[int, int]:
    """(front, side) outline vertex counts: projections onto (u′5, u′6) and (u′4, u′6)."""
    v = np.asarray(attitude_polytope(tilted_design(n)).vertices)
    return len(_outline(v[:, [1, 2]])), len(_outline(v[:, [0, 2]]))


def attitude_front_side_figure(n: int, yaw_ratio: float = 0.0) -> Any:
    """(a) front view (along the roll axis: u′5 against u′6) and (b) side view (along the pitch
    axis: u′4 against u′6), with the slice plane at ``yaw_ratio`` (Fig 4.4, 4.7, 4.10, 4.13,
    4.16, 4.20, 4.24, 4.28)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    v = np.asarray(attitude_polytope(tilted_design(n)).vertices)
    front, side = projection_sides(n)
    fig = make_subplots(rows=1, cols=2, subplot_titles=(f"(a) front view ({front}-gon)",
                                                        f"(b) side view ({side}-gon)"))
    for col, (axis, label) in enumerate(((1, "u′5/u′3 (pitch)"), (0, "u′4/u′3 (roll)")),
                                        start=1):
        out = _outline(v[:, [axis, 2]])
        px, py = _closed(out)
        fig.add_trace(go.Scatter(x=px, y=py, mode="lines", fill="toself",
                                 line={"color": "#17becf"}, fillcolor="rgba(23,190,207,0.2)",
                                 showlegend=col == 1, name="polytope outline"), row=1, col=col)
        lo, hi = float(out[:, 0].min()), float(out[:, 0].max())
        sl = slice_polygon(n, yaw_ratio)
        if sl is not None:
            a, b = float(sl.vertices[:, axis].min()), float(sl.vertices[:, axis].max())
            fig.add_trace(go.Scatter(x=[a, b], y=[yaw_ratio, yaw_ratio], mode="lines",
                                     line={"color": "black", "width": 4}, showlegend=col == 1,
                                     name=f"slice at u′6/u′3 = {yaw_ratio:.4g}"), row=1, col=col)
        fig.update_xaxes(title_text=label, range=[1.1 * lo, 1.1 * hi], row=1, col=col)
        fig.update_yaxes(title_text="u′6/u′3 (yaw)", row=1, col=col)
    fig.update_layout(title=f"Attitude constraints of the {ROTOR_NAMES.get(n, n)} (n = {n}): "
                            "front and side views")
    return fig


def yaw_slice_sweep_figure(ctx: FigureContext) -> Any:
    """Studio figure: the hexrotor slice shrinking from a hexagon to a triangle (§4.2)."""
    return attitude_top_figure(6, (0.0, 0.15, 0.25, 1 / 3, 0.5))
