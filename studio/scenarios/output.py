"""Scenario outputs as text: the CSV time series, the JSON summary and the HTML plots.

Nothing here touches the disk (the CLI writes the files atomically). The CSV comes in
blocks of rows (:func:`csv_chunks`) so a long run is written without ever holding the
whole text; the plots show at most :data:`PLOT_MAX_POINTS` samples per curve (every k-th
sample of a longer run, the last one always included; the page says so). The plots are
the seed's Fig 6.12 (position and attitude against the reference), Fig 6.13 (rotor
speeds with the limits 0 and ω_max) and Fig 6.14 (the rotor wrench), plus the CoG
estimate when the MRAC estimator ran — one self-contained interactive plotly page.
"""

from __future__ import annotations

import html
import io
import json
import math
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np

from studio.scenarios.base import ScenarioResult
from studio.simulate import SimResult


def csv_columns(rotor_count: int) -> list[str]:
    """``t, x, y, z, roll, pitch, yaw, vx, vy, vz, p, q, r, omega_1 … omega_n, Fx … Mz``."""
    return (["t", "x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "p", "q", "r"]
            + [f"omega_{i}" for i in range(1, rotor_count + 1)]
            + ["Fx", "Fy", "Fz", "Mx", "My", "Mz"])


def csv_table(sim: SimResult) -> np.ndarray:
    """(M, 19 + n) the CSV's numbers (SI units, radians; wrench = A·(Ω∘Ω), body frame)."""
    s = sim.states
    return np.column_stack([sim.t, s[:, 0:3], sim.euler, s[:, 3:6], s[:, 10:13], s[:, 13:],
                            sim.wrench])


CSV_BLOCK_ROWS = 4_000
"""Rows formatted at a time by :func:`csv_chunks`."""
PLOT_MAX_POINTS = 20_000
"""Most samples per curve in the HTML plots."""


def csv_chunks(sim: SimResult, *, block_rows: int = CSV_BLOCK_ROWS) -> Iterator[bytes]:
    """The CSV as UTF-8 blocks: the header line, then one row per sample."""
    yield (",".join(csv_columns(sim.rotor_speeds.shape[1])) + "\n").encode()
    s = sim.states
    for j in range(0, sim.t.shape[0], block_rows):
        sl = slice(j, j + block_rows)
        table = np.column_stack([sim.t[sl], s[sl, 0:3], sim.euler[sl], s[sl, 3:6],
                                 s[sl, 10:13], s[sl, 13:], sim.wrench[sl]])
        buf = io.StringIO()
        np.savetxt(buf, table, delimiter=",", fmt="%.10g")
        yield buf.getvalue().encode()


def csv_text(sim: SimResult) -> str:
    """The CSV (header line, then one row per sample)."""
    return b"".join(csv_chunks(sim)).decode()


def csv_bytes_estimate(rows: int, rotor_count: int) -> int:
    """An upper estimate of the CSV size (bytes) of ``rows`` samples."""
    return (rows + 1) * len(csv_columns(rotor_count)) * 18


def plot_indices(samples: int, *, limit: int = PLOT_MAX_POINTS) -> np.ndarray:
    """Sample indices the plots show: all, or every k-th and the last when over ``limit``."""
    if samples <= limit:
        return np.arange(samples)
    step = -(-samples // (limit - 1))
    idx = np.arange(0, samples, step)
    return idx if idx[-1] == samples - 1 else np.append(idx, samples - 1)


MIN_SPAN: dict[str, float] = {"m": 0.01, "rad": math.radians(1.0), "rad/s": 1.0, "N": 0.1,
                              "N·m": 0.01}
"""Smallest y span of a chart in each unit (1 cm, 1°, 1 rad/s, 0.1 N, 0.01 N·m): a chart of
data that varies less than this is drawn over this span, centred on the data, so
floating-point noise (1e-15 rad) never fills a chart as if it were a motion."""


def y_range(values: Iterable[Any], *, min_span: float) -> tuple[float, float] | None:
    """The fixed y range of a chart of ``values`` (arrays or numbers; NaN ignored): ``None``
    (let the chart scale itself) when the finite data spans at least ``min_span``, else the
    ``min_span`` wide range centred on the data (``None`` when there is no finite value)."""
    finite = [a[np.isfinite(a)] for a in (np.asarray(v, dtype=float).ravel() for v in values)]
    data = np.concatenate(finite) if finite else np.zeros(0)
    if data.size == 0:
        return None
    lo, hi = float(data.min()), float(data.max())
    if hi - lo >= min_span:
        return None
    mid = 0.5 * (lo + hi)
    return mid - 0.5 * min_span, mid + 0.5 * min_span


def display_value(key: str, value: Any, *, digits: int = 6) -> str:
    """A summary value in the user's words: ``passed``/``failed`` for the verdict, ``yes``/``no``
    for other flags, ``—`` for none (no failure, not measured), numbers to ``digits``
    significant digits, lists comma-separated."""
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        if key == "passed":
            return "passed" if value else "failed"
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        return f"{float(value):.{digits}g}" if math.isfinite(value) else "—"
    if isinstance(value, list | tuple | np.ndarray):
        return ", ".join(display_value(key, v, digits=digits) for v in value)
    if isinstance(value, dict):
        return "; ".join(f"{k}: {display_value(k, v, digits=digits)}" for k, v in value.items())
    return str(value)


def summary_json(result: ScenarioResult) -> str:
    """The JSON summary (pretty-printed)."""
    return json.dumps(result.summary, indent=2, sort_keys=False) + "\n"


def apply_min_span(fig: Any, values: list[Any], unit: str, *, row: int | None = None) -> None:
    """Give the y axis of ``fig`` (of subplot ``row``) at least :data:`MIN_SPAN` [unit]."""
    span = y_range(values, min_span=MIN_SPAN[unit])
    if span is not None:
        where = {} if row is None else {"row": row, "col": 1}
        fig.update_yaxes(range=list(span), autorange=False, **where)


def _figures(result: ScenarioResult) -> list[Any]:
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    sim = result.sim
    idx = plot_indices(sim.t.shape[0])
    t = sim.t[idx]
    states, euler, wrench = sim.states[idx], sim.euler[idx], sim.wrench[idx]
    ref_position, ref_euler = sim.reference.position[idx], sim.reference.euler[idx]
    speeds = sim.rotor_speeds[idx]
    figs = []
    pose = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                         subplot_titles=("Position (m)", "Attitude (rad)"))
    colours = ("#1f77b4", "#d62728", "#2ca02c")
    for k, name in enumerate("xyz"):
        pose.add_trace(go.Scatter(x=t, y=states[:, k], name=name,
                                  line={"color": colours[k]}), row=1, col=1)
        pose.add_trace(go.Scatter(x=t, y=ref_position[:, k], name=f"{name} ref",
                                  line={"color": colours[k], "dash": "dash"}), row=1, col=1)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        pose.add_trace(go.Scatter(x=t, y=euler[:, k], name=name,
                                  line={"color": colours[k]}), row=2, col=1)
        pose.add_trace(go.Scatter(x=t, y=ref_euler[:, k], name=f"{name} ref",
                                  line={"color": colours[k], "dash": "dot"}), row=2, col=1)
    apply_min_span(pose, [states[:, k] for k in range(3)] + [ref_position], "m", row=1)
    apply_min_span(pose, [euler, ref_euler], "rad", row=2)
    pose.update_layout(title="Pose and reference (seed Fig 6.12)", height=650)
    pose.update_xaxes(title_text="t (s)", row=2, col=1)
    figs.append(pose)

    rot = go.Figure()
    for i in range(speeds.shape[1]):
        rot.add_trace(go.Scatter(x=t, y=speeds[:, i], name=f"ω{i + 1}"))
    for level, label in ((0.0, "0"), (sim.max_speed_rad_s, "ω_max")):
        rot.add_hline(y=level, line={"color": "black", "dash": "dash"},
                      annotation_text=label, annotation_position="top left")
    apply_min_span(rot, [speeds, 0.0, sim.max_speed_rad_s], "rad/s")
    rot.update_layout(title="Rotor speeds with limits (seed Fig 6.13)", xaxis_title="t (s)",
                      yaxis_title="ω (rad/s)", height=420)
    figs.append(rot)

    wr = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                       subplot_titles=("Rotor force, body frame (N)",
                                       "Rotor torque, body frame (N·m)"))
    for k, name in enumerate(("Fx", "Fy", "Fz")):
        wr.add_trace(go.Scatter(x=t, y=wrench[:, k], name=name), row=1, col=1)
    for k, name in enumerate(("Mx", "My", "Mz")):
        wr.add_trace(go.Scatter(x=t, y=wrench[:, 3 + k], name=name), row=2, col=1)
    apply_min_span(wr, [wrench[:, 0:3]], "N", row=1)
    apply_min_span(wr, [wrench[:, 3:6]], "N·m", row=2)
    wr.update_layout(title="Control effort: rotor wrench A·(ω∘ω) (seed Fig 6.14)", height=600)
    wr.update_xaxes(title_text="t (s)", row=2, col=1)
    figs.append(wr)

    if "true_cog_offset_m" in result.summary:
        truth = result.summary["true_cog_offset_m"]
        cog = go.Figure()
        for k, name in enumerate("xyz"):
            cog.add_trace(go.Scatter(x=t, y=sim.cog_estimate[idx, k], name=f"P̂_C,{name}",
                                     line={"color": colours[k]}))
            cog.add_hline(y=truth[k], line={"color": colours[k], "dash": "dash"})
        apply_min_span(cog, [sim.cog_estimate[idx, :3], truth], "m")
        cog.update_layout(title="CoG offset estimate vs truth (seed Fig 7.7)",
                          xaxis_title="t (s)", yaxis_title="m", height=420)
        figs.append(cog)
    extra = getattr(result, "extra_figures", None)  # scenarios may add their own figures
    if callable(extra):
        figs.extend(extra())
    return figs


def _summary_rows(summary: dict[str, Any]) -> str:
    rows = []
    for key, value in summary.items():
        shown = display_value(key, value)
        rows.append(f"<tr><th>{html.escape(key)}</th><td>{html.escape(shown)}</td></tr>")
    return "\n".join(rows)


def _decimation_note(samples: int) -> str:
    shown = plot_indices(samples).shape[0]
    if shown == samples:
        return ""
    return (f"<p>The plots show {shown:,} of the {samples:,} recorded samples (evenly spaced, "
            "the last one included); the CSV has every sample.</p>")


def plots_html(result: ScenarioResult) -> str:
    """One self-contained HTML page (plotly.js inlined) with the scenario's plots."""
    figs = _figures(result)
    parts = [fig.to_html(full_html=False, include_plotlyjs=(i == 0))
             for i, fig in enumerate(figs)]
    verdict = "PASSED" if result.passed else "FAILED"
    title = f"{result.name} — {result.design.name}"
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title>"
        "<style>body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse}"
        "th,td{border:1px solid #ccc;padding:2px 8px;text-align:left;font-size:13px}</style>"
        f"</head><body><h1>{html.escape(title)}: {verdict}</h1>"
        f"<p>{html.escape(result.criterion)}</p>"
        + (f"<p><b>{html.escape(result.sim.failure)}</b></p>" if result.sim.failure else "")
        + _decimation_note(result.sim.t.shape[0])
        + "".join(parts)
        + f"<h2>Summary</h2><table>{_summary_rows(result.summary)}</table></body></html>\n"
    )
