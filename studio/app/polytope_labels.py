"""Pure texts and scales of the Constraints tab: the force polygon in physical directions
(its caption and the sense of its axes follow the α sign, SPEC-NOTES "errata confirmed after
the first build"), N·m per effort ratio at hover, and tick marks for the 3D polytopes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from studio.analysis.decomposition import decomposition
from studio.analysis.polytopes import force_polygon
from studio.analysis.wrench_set import hover_margins
from studio.app import layout
from studio.design import Design


@dataclass(frozen=True)
class ForcePolygonView:
    """The force polygon in physical directions: x forward (+x of the body), y left (+y)."""

    vertices: np.ndarray
    """(m, 2) vertices (F_x-direction effort, F_y-direction effort), ratios to u′₃."""
    signs: tuple[int, int]
    """(sign b₁, sign b₂): +1 when u′₁ (u′₂) points to body +x (+y), −1 when it is mirrored."""
    edges: int
    """Number of sides."""
    cp_forward: float
    """Power factor c_p reached along body +x."""
    cp_lateral: float
    """Power factor c_p reached along body +y."""
    cp_backward: float
    """Power factor c_p reached along body −x."""
    caption: str
    """The sentence under the plot."""


def polygon_signs(design: Design) -> tuple[int, int]:
    """(sign b₁, sign b₂) of A = diag(b)·E: the physical sense of the effort axes u′₁, u′₂
    (+1 when the design has no decomposition, where the effort axes are taken as drawn)."""
    dec = decomposition(design)
    if dec is None:
        return (1, 1)
    return (-1 if dec.b[0] < 0 else 1, -1 if dec.b[1] < 0 else 1)


def force_polygon_view(design: Design) -> ForcePolygonView | None:
    """The force polygon of ``design`` mirrored into physical directions, with its power
    factors and caption (None when the design has no independent planar force)."""
    poly = force_polygon(design)
    if poly is None:
        return None
    sx, sy = polygon_signs(design)
    verts = np.asarray(poly.vertices, dtype=float) * np.array([sx, sy], dtype=float)
    forward = poly.extent([float(sx), 0.0]) ** 2
    lateral = poly.extent([0.0, float(sy)]) ** 2
    backward = poly.extent([-float(sx), 0.0]) ** 2
    mirrored = (" Drawn in physical directions: for this design (b₁ < 0) the effort axis u′₁ "
                "points backward, so the polygon is mirrored." if sx < 0 else "")
    caption = (f"The force polygon of n = {design.airframe.rotor_count} has "
               f"<b>{poly.edges}</b> sides; it reaches c_p = {forward:.3f} forward (+x), "
               f"{lateral:.3f} lateral and {backward:.3f} backward (−x).{mirrored}")
    return ForcePolygonView(verts, (sx, sy), poly.edges, forward, lateral, backward, caption)


def hover_torque_per_ratio(design: Design) -> np.ndarray | None:
    """(3,) roll, pitch, yaw torque (N·m) per unit effort ratio u′ₖ/u′₃ while the thrust
    holds the weight (τₖ = bₖ·u′ₖ, m·g = b₃·u′₃), or None without a decomposition."""
    dec = decomposition(design)
    if dec is None or dec.b[2] <= 0:
        return None
    weight = float(hover_margins(design).wrench[2])
    return np.asarray(dec.b[3:6], dtype=float) / float(dec.b[2]) * weight


TICK_M = 0.025
"""Half-length of a tick mark on the 3D polytopes' axes (m)."""


def axis_ticks(lo: Any, hi: Any, scale: float, units: tuple[str, str, str], *,
               count: int = 1) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    """Axes, tick marks and tick labels of a drawn polytope.

    ``lo``/``hi`` (3,): its extent in its own unit (N, or an effort ratio); ``scale``: m per
    unit. Returns the line segments (k, 2, 3) in m (one axis line per axis from ``lo`` to
    ``hi``, one cross mark per tick) and ``(text, position m)`` per tick, the text in
    ``units`` (one per axis, e.g. ``"N"``)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    segments: list[np.ndarray] = []
    labels: list[tuple[str, np.ndarray]] = []
    for k in range(3):
        a, b = np.zeros(3), np.zeros(3)
        a[k], b[k] = lo[k] * scale, hi[k] * scale
        segments.append(np.stack([a, b]))
        across = np.zeros(3)
        across[(k + 1) % 3 if k != 2 else 0] = TICK_M
        for value in layout.nice_ticks(float(lo[k]), float(hi[k]), count=count):
            at = np.zeros(3)
            at[k] = value * scale
            segments.append(np.stack([at - across, at + across]))
            unit = f" {units[k]}" if units[k] else ""
            labels.append((f"{value:g}{unit}", at + 1.6 * across))
    return np.asarray(segments, dtype=float), labels
