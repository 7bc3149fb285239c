"""Meshes of the 3D scene, built once with :mod:`trimesh` and cached.

Every mesh is at a nominal size in its own frame; nodes scale and place them,
so a change of β or L only moves nodes and never re-sends geometry. Sizes are
illustrative (m): the seed's 13-inch propellers are 0.165 m in radius.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache
from typing import TYPE_CHECKING

import numpy as np
import trimesh
import trimesh.creation
from numpy.typing import NDArray

if TYPE_CHECKING:
    from studio.design import Design

PROP_RADIUS_M = 0.165
"""Nominal propeller disc radius (13-inch propeller, seed §6.1)."""

CCW_RGB: tuple[int, int, int] = (30, 110, 230)
"""Colour of a counter-clockwise propeller (q = −1, seen from above its axis)."""
CW_RGB: tuple[int, int, int] = (240, 130, 20)
"""Colour of a clockwise propeller (q = +1)."""


def disc_scale(diameter_m: float) -> float:
    """Scale of :func:`prop_disc` (and of the spin arrow) that draws a propeller of
    ``diameter_m`` (m) at its true size. Discs are never shrunk to hide an overlap: the
    Readouts warn instead (:func:`studio.analysis.props.prop_overlap`)."""
    return float(diameter_m) / (2.0 * PROP_RADIUS_M)


@dataclass(frozen=True)
class MeshData:
    """Vertices and faces of one mesh, as viser's ``add_mesh_simple`` wants them."""

    vertices: NDArray[np.float32]
    """(V, 3) m."""
    faces: NDArray[np.uint32]
    """(F, 3) vertex indices."""


def _data(mesh: trimesh.Trimesh) -> MeshData:
    v = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    f = np.ascontiguousarray(mesh.faces, dtype=np.uint32)
    v.setflags(write=False)
    f.setflags(write=False)
    return MeshData(v, f)


def spin_rgb(q: int) -> tuple[int, int, int]:
    """Colour of a propeller of spin ``q`` (−1 CCW blue, +1 CW orange)."""
    return CCW_RGB if q < 0 else CW_RGB


@cache
def hub() -> MeshData:
    """Central plate: a flat cylinder, radius 0.08 m."""
    return _data(trimesh.creation.cylinder(radius=0.08, height=0.025, sections=40))


@cache
def arm_tube() -> MeshData:
    """Unit-length tube along +x from the origin (scale x by the arm length)."""
    tube = trimesh.creation.cylinder(radius=0.009, height=1.0, sections=16)
    tube.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    tube.apply_translation([0.5, 0.0, 0.0])
    return _data(tube)


@cache
def motor() -> MeshData:
    """Motor can along the rotor's +z axis, just below the propeller plane."""
    can = trimesh.creation.cylinder(radius=0.023, height=0.032, sections=24)
    can.apply_translation([0.0, 0.0, -0.018])
    return _data(can)


@cache
def prop_disc() -> MeshData:
    """Thin propeller disc of radius :data:`PROP_RADIUS_M` in the rotor's x–y plane."""
    disc = trimesh.creation.cylinder(radius=PROP_RADIUS_M, height=0.004, sections=36)
    return _data(disc)


@cache
def spin_arrow(q: int) -> MeshData:
    """Curved arrow around the rotor axis showing the spin direction.

    ``q = −1`` turns counter-clockwise seen from above (looking down the rotor's
    +z axis), ``q = +1`` clockwise: a 260° arc with a cone head at its end.
    """
    radius = 0.7 * PROP_RADIUS_M
    tube_r = 0.006
    sweep = np.radians(260.0)
    start = np.radians(-40.0)
    t = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    profile = np.stack([radius + tube_r * np.cos(t), tube_r * np.sin(t)], axis=1)
    profile = np.vstack([profile, profile[:1]])
    arc = trimesh.creation.revolve(profile, angle=sweep, sections=28)
    arc.apply_transform(trimesh.transformations.rotation_matrix(start, [0, 0, 1]))
    end = start + sweep
    head = trimesh.creation.cone(radius=0.018, height=0.045, sections=12)
    # Cone along +z → along the arc's tangent (+θ direction) at its end.
    tangent = np.array([-np.sin(end), np.cos(end), 0.0])
    align = trimesh.geometry.align_vectors([0, 0, 1], tangent)
    head.apply_transform(align)
    head.apply_translation([radius * np.cos(end), radius * np.sin(end), 0.0])
    arrow = trimesh.util.concatenate([arc, head])
    arrow.apply_translation([0.0, 0.0, 0.012])
    if q > 0:  # mirror y: counter-clockwise becomes clockwise
        arrow.apply_transform(np.diag([1.0, -1.0, 1.0, 1.0]))
        arrow.invert()
    return _data(arrow)


@cache
def servo_box() -> MeshData:
    """Dynamixel AX-12+ servo body, 32 × 50 × 40 mm, centred."""
    return _data(trimesh.creation.box(extents=(0.032, 0.05, 0.04)))


GHOST_CIRCLE_SEGMENTS = 32
"""Segments of each propeller circle of :func:`airframe_outline`."""


@lru_cache(maxsize=8)
def airframe_outline(design: Design) -> NDArray[np.float32]:
    """(k, 2, 3) line segments (m, body frame) outlining ``design``'s airframe: each arm
    from the hub to its rotor, each propeller's rim at its true size in the rotor's plane
    and a short thrust axis — the ghost of a pinned design drawn behind the one being
    edited (lines stay crisp where a translucent mesh would hide in the other's colours)."""
    from studio.analysis.props import prop_diameter_m
    from studio.geometry import rotor_geometry

    geometry = rotor_geometry(design)
    radius = prop_diameter_m(design) / 2
    t = np.linspace(0.0, 2 * np.pi, GHOST_CIRCLE_SEGMENTS + 1)
    rim = np.stack([radius * np.cos(t), radius * np.sin(t), np.zeros_like(t)], axis=1)
    segments = []
    for i in range(geometry.rotor_count):
        rotation, centre = geometry.rotations[i], geometry.positions_m[i]
        ring = rim @ rotation.T + centre
        segments += [np.stack([ring[:-1], ring[1:]], axis=1)]
        axis = np.array([centre, centre + 0.12 * rotation[:, 2]])
        segments += [axis[None], np.array([[np.zeros(3), centre]])]
    return np.ascontiguousarray(np.concatenate(segments), dtype=np.float32)
