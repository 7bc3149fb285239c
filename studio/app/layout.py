"""Where things sit in the 3D scene, so that nothing overlaps at any design or playback time.

Pure geometry (no viser): axis-aligned boxes (m, FLU world = body frame at the origin) of

- the airframe: rotor discs (as spheres of the disc radius, any tilt), thrust arrows, rotor
  numbers, the body-frame axes, the hub and the manipulator arm's reach;
- the playback envelope: every position the Simulate playback vehicle can take in the
  shipped scenarios (:data:`PLAYBACK_TRAVEL_LO_M` … :data:`PLAYBACK_TRAVEL_HI_M`) grown by
  the vehicle's radius, so the vehicle may have any attitude;
- the two 3D polytopes (attitude polytope, force set at zero torque) with their axes, tick
  labels and titles.

The polytopes stand in a column on the airframe's right (−y, the right of the screen in the
default view), :data:`GAP_M` beyond the union of airframe and playback envelope; the
playback flies towards +y and +z (seed-6.3 ends at (0.25, 0.5, 1) m, translate-flat at
(0, 1, 0) m), away from them. :func:`camera_view` frames the airframe and the polytopes in
the part of the canvas between the two side panels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from studio.analysis.props import prop_diameter_m
from studio.design import Design
from studio.geometry import rotor_geometry

Vec = NDArray[np.float64]

THRUST_ARROW_M = 0.22
"""Drawn length of each thrust-axis arrow (m)."""
LABEL_HALF_M = 0.05
"""Half the size a label is given in the boxes (m; labels are drawn in screen pixels)."""
LABEL_TEXT_M = 0.3
"""Room for label text beyond the polytopes on the screen's right (m)."""
LABEL_GAP_M = 0.06
"""Clearance between a rotor number and the edge of any disc (m)."""
LABEL_SPACING_M = 0.16
"""Least distance between two rotor numbers (m)."""
BODY_AXES_M = 0.26
"""Reach of the body-frame axes and their "x (front)" label (m)."""
HUB_RADIUS_M = 0.08
"""Hub plate radius (m), as in :func:`studio.app.meshes.hub`."""
ARM_EXTRA_M = 0.1
"""Servo bodies and the tool frame's axes beyond the arm's link lengths (m)."""
PLAYBACK_TRAVEL_LO_M = (-0.15, -0.15, -0.15)
"""Lowest corner of every playback position of the shipped scenarios (m), with room for
overshoot and gust deviations (seed-6.3 moves to (0.25, 0.5, 1), translate-flat to (0, 1, 0);
the others hold hover)."""
PLAYBACK_TRAVEL_HI_M = (0.4, 1.15, 1.15)
"""Highest corner of every playback position of the shipped scenarios (m)."""
VEHICLE_AXES_M = 0.12
"""Axes drawn on the playback vehicle (m)."""
GAP_M = 0.15
"""Clearance between the airframe/playback envelope and each polytope, and between the two
polytopes (m)."""
ATTITUDE_SIZE_M = 0.44
"""Drawn size of the attitude polytope's largest extent (m)."""
ATTITUDE_AXIS_REACH = 0.7
"""Attitude axes reach this fraction of :data:`ATTITUDE_SIZE_M` from its centre."""
FORCE_SET_HEIGHT_M = 0.5
"""Drawn size of the force set's largest coordinate (m)."""
POLYTOPE_LABEL_M = 0.14
"""Room around a polytope's box for its axis names, tick labels and title (m)."""
DEFAULT_CANVAS_PX = (550, 720)
"""3D canvas size assumed before the browser reports its own (px): a 1280 × 720 window
less the two docked side panels (420 and 310 px)."""
DEFAULT_FOV_RAD = math.radians(75.0)
"""viser's initial vertical field of view (rad)."""
MARGIN = 0.1
"""Fraction of the canvas's half-size kept free around the framed box."""
VIEW_DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "Top": (-1e-3, 0.0, 1.0),
    "Front": (1.0, 0.0, 0.12),
    "Side": (0.0, -1.0, 0.12),
    "Isometric": (-1.0, -1.0, 1.0),
    "Reset": (-1.6, -0.86, 0.66),
}
"""Camera presets: direction from the look-at point to the camera (FLU). Top looks down
with the front up on the screen; Front from ahead; Side from the right; Reset is the
initial view (behind, right and above)."""


@dataclass(frozen=True)
class Box:
    """Axis-aligned box (m)."""

    lo: Vec
    """(3,) lowest corner."""
    hi: Vec
    """(3,) highest corner."""

    @staticmethod
    def around(points: Vec, radius: float = 0.0) -> Box:
        """Smallest box holding spheres of ``radius`` (m) around ``points`` (k, 3)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return Box(p.min(axis=0) - radius, p.max(axis=0) + radius)

    def union(self, other: Box) -> Box:
        """Smallest box holding both."""
        return Box(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def shifted(self, offset: Vec) -> Box:
        """This box moved by ``offset`` (3,) m."""
        return Box(self.lo + offset, self.hi + offset)

    def grown(self, margin: float) -> Box:
        """This box grown by ``margin`` (m) on every side."""
        return Box(self.lo - margin, self.hi + margin)

    def intersects(self, other: Box) -> bool:
        """True when the boxes share interior points."""
        return bool(np.all(self.lo < other.hi) and np.all(other.lo < self.hi))

    @property
    def center(self) -> Vec:
        """(3,) centre (m)."""
        return 0.5 * (self.lo + self.hi)

    @property
    def corners(self) -> Vec:
        """(8, 3) corners (m)."""
        return np.array([[(self.lo, self.hi)[i >> k & 1][k] for k in range(3)]
                         for i in range(8)])


def disc_radius_m(design: Design) -> float:
    """Radius of the drawn propeller discs (m): half the design's propeller diameter
    (:func:`studio.analysis.props.prop_diameter_m`; discs are drawn at their true size)."""
    return 0.5 * prop_diameter_m(design)


def rotor_label_positions(positions_m: Vec, disc_radius: float,
                          thrust_axes: Vec | None = None) -> Vec:
    """(n, 3) positions of the rotor numbers (m): radially outside rotor i, in the hub plane
    of its rotor, far enough that every number clears every disc by :data:`LABEL_GAP_M`,
    every thrust arrow (``thrust_axes`` (n, 3) unit vectors, arrows of
    :data:`THRUST_ARROW_M`) by :data:`LABEL_GAP_M`, and any two numbers are
    :data:`LABEL_SPACING_M` apart."""
    p = np.asarray(positions_m, dtype=float)
    n = p.shape[0]
    if thrust_axes is None:
        arrows = np.zeros((0, 3))
    else:
        f = np.linspace(0.0, 1.0, 9)[:, None, None] * THRUST_ARROW_M
        arrows = (p[None] + f * np.asarray(thrust_axes, dtype=float)[None]).reshape(-1, 3)
    radial = p[:, :2] / np.maximum(np.linalg.norm(p[:, :2], axis=1, keepdims=True), 1e-12)
    hub_r = np.linalg.norm(p[:, :2], axis=1)
    dist = disc_radius + LABEL_GAP_M
    step = 0.02
    for _ in range(200):
        labels = np.column_stack([(hub_r + dist)[:, None] * radial, p[:, 2]])
        to_discs = np.linalg.norm(labels[:, None, :] - p[None, :, :], axis=2)
        ok = to_discs.min() >= disc_radius + LABEL_GAP_M - 1e-9
        if arrows.size:
            to_arrows = np.linalg.norm(labels[:, None, :] - arrows[None, :, :], axis=2)
            ok = ok and to_arrows.min() >= LABEL_GAP_M - 1e-9
        if n > 1:
            apart = np.linalg.norm(labels[:, None, :] - labels[None, :, :], axis=2)
            ok = ok and apart[~np.eye(n, dtype=bool)].min() >= LABEL_SPACING_M - 1e-9
        if ok:
            return labels
        dist += step
    return labels


def arm_box(design: Design) -> Box | None:
    """Box of every pose of the manipulator arm (m), or None without an arm."""
    m = design.manipulator
    if m is None:
        return None
    reach = float(np.sum(np.abs(m.dh_a_m)) + np.sum(np.abs(m.dh_d_m))) + ARM_EXTRA_M
    return Box.around(np.asarray(m.mount_position_m, dtype=float), reach)


def airframe_box(design: Design) -> Box:
    """Box of the static airframe with its arrows, numbers, body axes and arm (m)."""
    geo = rotor_geometry(design)
    r = disc_radius_m(design)
    p = geo.positions_m
    tips = p + THRUST_ARROW_M * geo.rotations[:, :, 2]
    box = Box.around(p, r).union(Box.around(tips, 0.02))
    box = box.union(Box.around(rotor_label_positions(p, r, geo.rotations[:, :, 2]),
                               LABEL_HALF_M))
    box = box.union(Box(np.array([-HUB_RADIUS_M, -HUB_RADIUS_M, -0.03]),
                        np.array([BODY_AXES_M, HUB_RADIUS_M, BODY_AXES_M])))
    arm = arm_box(design)
    return box if arm is None else box.union(arm)


def vehicle_radius_m(design: Design) -> float:
    """Radius of a sphere holding the playback vehicle in any attitude (m)."""
    hubs = float(np.max(np.linalg.norm(rotor_geometry(design).positions_m, axis=1)))
    return max(hubs + disc_radius_m(design), VEHICLE_AXES_M) + 0.02


def playback_box(design: Design) -> Box:
    """Box of the playback vehicle over every playback time of the shipped scenarios (m)."""
    travel = Box(np.array(PLAYBACK_TRAVEL_LO_M), np.array(PLAYBACK_TRAVEL_HI_M))
    return travel.grown(vehicle_radius_m(design))


def attitude_box() -> Box:
    """Box of the attitude polytope with its axes and labels, around its own origin (m)."""
    reach = ATTITUDE_AXIS_REACH * ATTITUDE_SIZE_M + POLYTOPE_LABEL_M
    return Box(np.full(3, -reach), np.full(3, reach))


def force_set_box(drawn_vertices_m: Vec) -> Box:
    """Box of the drawn force set (vertices already scaled to m) with its axes and labels."""
    v = np.asarray(drawn_vertices_m, dtype=float)
    box = Box.around(np.vstack([v, np.zeros((1, 3))]))
    return box.grown(POLYTOPE_LABEL_M)


@dataclass(frozen=True)
class SceneLayout:
    """Placement of the 3D polytopes for one design (m)."""

    airframe: Box
    """The static airframe (with arm)."""
    playback: Box
    """The playback vehicle over all playback times."""
    attitude_origin: Vec
    """(3,) origin of ``/constraints/attitude``."""
    attitude: Box
    """The attitude polytope where it is drawn."""
    force_origin: Vec
    """(3,) origin of ``/constraints/force_set``."""
    force_set: Box
    """The force set where it is drawn."""

    @property
    def framed(self) -> Box:
        """What the camera presets keep in view: airframe and both polytopes, with room on
        the polytopes' far side (−y) for their labels' text, which runs to the right."""
        return Box.around(self.framed_points)

    @property
    def framed_points(self) -> Vec:
        """(k, 3) corners of the airframe's and each polytope's box (the polytopes' grown on
        their far side, −y, for label text running to the right): the camera presets fit
        these, which wastes less of the canvas than the corners of :attr:`framed`."""
        shift = np.array([0.0, LABEL_TEXT_M, 0.0])
        boxes = [self.airframe]
        for box in (self.attitude, self.force_set):
            boxes.append(Box(box.lo - shift, box.hi))
        return np.vstack([b.corners for b in boxes])


def scene_layout(design: Design, force_box: Box | None) -> SceneLayout:
    """Place the polytopes beside the airframe (``force_box``: the drawn force set around its
    own origin, None when there is none)."""
    return _layout(design, None if force_box is None else
                   (tuple(force_box.lo.tolist()), tuple(force_box.hi.tolist())))


@lru_cache(maxsize=64)
def _layout(design: Design, force: tuple[tuple[float, ...], tuple[float, ...]] | None
            ) -> SceneLayout:
    frame = airframe_box(design)
    play = playback_box(design)
    keep_out = frame.union(play)
    edge = float(keep_out.lo[1]) - GAP_M  # polytopes lie at y < edge
    local_f = (Box(np.array(force[0]), np.array(force[1])) if force is not None
               else Box(np.zeros(3), np.zeros(3)))
    base_z = float(frame.lo[2])
    f_origin = np.array([-float(local_f.center[0]), edge - float(local_f.hi[1]),
                         base_z - float(local_f.lo[2])])
    placed_f = local_f.shifted(f_origin)
    local_a = attitude_box()
    a_origin = np.array([0.0, edge - float(local_a.hi[1]),
                         float(placed_f.hi[2]) + GAP_M - float(local_a.lo[2])])
    return SceneLayout(frame, play, a_origin, local_a.shifted(a_origin), f_origin, placed_f)


def nice_ticks(lo: float, hi: float, *, count: int = 3) -> list[float]:
    """Round tick values (a step of 1, 2 or 5 × 10^k, the largest giving at least ``count``
    intervals over [lo, hi]) inside [lo, hi], zero excluded."""
    span = hi - lo
    if not (math.isfinite(span) and span > 0):
        return []
    raw = span / max(count, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = max(m * power for m in (1.0, 2.0, 5.0) if m * power <= raw * (1 + 1e-9))
    first = math.ceil(lo / step - 1e-9)
    ticks = [k * step for k in range(first, math.floor(hi / step + 1e-9) + 1)]
    return [round(t, 10) for t in ticks if abs(t) > 1e-12 * step]


@dataclass(frozen=True)
class CameraView:
    """A camera pose."""

    position: Vec
    """(3,) camera position (m)."""
    look_at: Vec
    """(3,) point looked at (m)."""
    up: Vec
    """(3,) up direction."""


def camera_view(name: str, framed: Box | Vec, *, fov_rad: float = DEFAULT_FOV_RAD,
                canvas_px: tuple[int, int] = DEFAULT_CANVAS_PX) -> CameraView:
    """Preset ``name`` (a key of :data:`VIEW_DIRECTIONS`) framing ``framed`` (a box, or
    (k, 3) points) in the 3D canvas (``canvas_px``: width, height; ``fov_rad``: vertical)
    with a :data:`MARGIN` border, looking at the centre of their bounding box."""
    if name not in VIEW_DIRECTIONS:
        raise ValueError(f"camera view {name!r}: must be one of {', '.join(VIEW_DIRECTIONS)}")
    width, height = canvas_px
    back = np.asarray(VIEW_DIRECTIONS[name], dtype=float)
    back /= np.linalg.norm(back)
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(-back, up)
    right /= np.linalg.norm(right)
    screen_up = np.cross(right, -back)
    half_y = (1.0 - MARGIN) * math.tan(fov_rad / 2)
    half_x = half_y * max(width, 1) / max(height, 1)
    points = framed.corners if isinstance(framed, Box) else np.asarray(framed, dtype=float)
    box = Box.around(points)
    rel = points - box.center
    xs, ys, depth = rel @ right, rel @ screen_up, rel @ back
    dist = float(np.max(np.concatenate([np.abs(xs) / half_x + depth, np.abs(ys) / half_y + depth])))
    dist = max(dist, 0.3)
    look_at = box.center
    return CameraView(look_at + dist * back, look_at, up)
