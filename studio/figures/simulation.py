"""§6.3 simulation figures (Fig 6.12–6.14) from the studio's ``seed-6.3`` scenario.

The run itself is :func:`studio.scenarios.run_scenario` (shared through
:class:`studio.figures.base.FigureContext`, so it is flown once for the three figures).
"""

from __future__ import annotations

from typing import Any

from studio.exports.escape import html_text
from studio.figures.base import COLOURS, FigureContext


def _verdict(ctx: FigureContext) -> str:
    r = ctx.seed63
    return "criterion met" if r.passed else "criterion NOT met"


def pose_fig612(ctx: FigureContext) -> Any:
    """Fig 6.12: position and attitude against the quartic–linear–quartic reference."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    sim = ctx.seed63.sim
    t, ref = sim.t, sim.reference
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.1,
                        subplot_titles=("(a) position (m)", "(b) attitude, ZYX Euler (rad)"))
    for k, name in enumerate("xyz"):
        fig.add_trace(go.Scatter(x=t, y=sim.states[:, k], name=name,
                                 line={"color": COLOURS[k]}), row=1, col=1)
        fig.add_trace(go.Scatter(x=t, y=ref.position[:, k], name=f"{name} reference",
                                 line={"color": COLOURS[k], "dash": "dash"}), row=1, col=1)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        fig.add_trace(go.Scatter(x=t, y=sim.euler[:, k], name=name,
                                 line={"color": COLOURS[3 + k]}), row=2, col=1)
        fig.add_trace(go.Scatter(x=t, y=ref.euler[:, k], name=f"{name} reference",
                                 line={"color": COLOURS[3 + k], "dash": "dash"}), row=2, col=1)
    fig.update_xaxes(title_text="t (s)", row=2, col=1)
    fig.update_layout(title=f"Simulated pose of {html_text(ctx.design.name)} on the §6.3 reference "
                            f"({sim.mode}; {_verdict(ctx)})")
    return fig


def rotor_speeds_fig613(ctx: FigureContext) -> Any:
    """Fig 6.13: filtered (motor lag) and saturated rotor speeds with the limits 0 and ω_max."""
    import plotly.graph_objects as go

    sim = ctx.seed63.sim
    fig = go.Figure()
    for i in range(sim.rotor_speeds.shape[1]):
        fig.add_trace(go.Scatter(x=sim.t, y=sim.rotor_speeds[:, i], name=f"ω{i + 1}",
                                 line={"color": COLOURS[i % len(COLOURS)]}))
    for level, label in ((0.0, "0"), (sim.max_speed_rad_s, "ω_max")):
        fig.add_hline(y=level, line={"color": "black", "dash": "dash"},
                      annotation_text=label, annotation_position="top left")
    fig.update_layout(title=f"Rotor speeds of {html_text(ctx.design.name)} (peak "
                            f"{float(sim.peak_rotor_speed_rad_s.max()):.1f} rad/s, mixer "
                            f"clipped {100 * sim.saturation_fraction:.1f} % of steps)",
                      xaxis_title="t (s)", yaxis_title="ω (rad/s)")
    return fig


def wrench_fig614(ctx: FigureContext) -> Any:
    """Fig 6.14: the rotor wrench A·(ω∘ω) in the body frame (force and torque)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    sim = ctx.seed63.sim
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.1,
                        subplot_titles=("(a) force, body frame (N)",
                                        "(b) torque, body frame (N·m)"))
    for k, name in enumerate(("Fx", "Fy", "Fz")):
        fig.add_trace(go.Scatter(x=sim.t, y=sim.wrench[:, k], name=name,
                                 line={"color": COLOURS[k]}), row=1, col=1)
    for k, name in enumerate(("τx", "τy", "τz")):
        fig.add_trace(go.Scatter(x=sim.t, y=sim.wrench[:, 3 + k], name=name,
                                 line={"color": COLOURS[3 + k]}), row=2, col=1)
    fig.update_xaxes(title_text="t (s)", row=2, col=1)
    fig.update_layout(title=f"Control effort of {html_text(ctx.design.name)}: rotor wrench A·(ω∘ω)")
    return fig
