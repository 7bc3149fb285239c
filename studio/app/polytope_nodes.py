"""Scene pieces of the constraint polytopes: triangles and edges of a polytope's facets and
a pool of tick labels (used by :mod:`studio.app.panels.constraints`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from studio.app.session import Session


def triangles(vertices: np.ndarray, facets: tuple[tuple[int, ...], ...]) -> np.ndarray:
    """(T, 3) vertex indices: each convex facet (a vertex loop) as a triangle fan."""
    tris = [(f[0], f[j], f[j + 1]) for f in facets for j in range(1, len(f) - 1)]
    return np.asarray(tris, dtype=np.uint32).reshape(-1, 3)


def edges(vertices: np.ndarray, facets: tuple[tuple[int, ...], ...]) -> np.ndarray:
    """(E, 2, 3) end points of every facet edge, each edge once."""
    seen: set[tuple[int, int]] = set()
    for f in facets:
        for j in range(len(f)):
            a, b = f[j], f[(j + 1) % len(f)]
            seen.add((min(a, b), max(a, b)))
    return np.array([[vertices[a], vertices[b]] for a, b in sorted(seen)], dtype=float)


def loop(vertices: np.ndarray) -> np.ndarray:
    """(k, 2, 3) segments closing the polygon ``vertices`` (k, 3) into a loop."""
    v = np.asarray(vertices, dtype=float)
    return np.stack([v, np.roll(v, -1, axis=0)], axis=1)


class Ticks:
    """Tick marks (one line-segments node) and a reusable pool of tick labels."""

    def __init__(self, session: Session, base: str, color: tuple[int, int, int],
                 visible: bool) -> None:
        self._scene = session.scene
        self._base = base
        self.lines = self._scene.add_line_segments(f"{base}/ticks", np.zeros((1, 2, 3)), color,
                                                   thickness=0.003, visible=visible)
        self.labels: list[Any] = []
        self.visible = visible
        self._count = 0

    def set(self, segments: np.ndarray, labels: list[tuple[str, np.ndarray]]) -> None:
        self.lines.points = segments
        for j, (text, position) in enumerate(labels):
            if j < len(self.labels):
                node = self.labels[j]
                if node.text != text:
                    node.text = text
                if not np.allclose(node.position, position):
                    node.position = position
                node.visible = self.visible
            else:
                self.labels.append(self._scene.add_label(
                    f"{self._base}/tick_{j}", text, position=position, font_screen_scale=0.6,
                    visible=self.visible))
        for node in self.labels[len(labels):]:
            node.visible = False
        self._count = len(labels)

    def show(self, visible: bool) -> None:
        self.visible = visible
        self.lines.visible = visible
        for j, node in enumerate(self.labels):
            node.visible = visible and j < self._count
