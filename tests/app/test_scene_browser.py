"""The scene in headless Chromium (issue 13): camera presets and the reset-view control move
the tab's camera, and the β = 80° discs keep their spin colours on screen."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from studio.design import load, with_changes

from .conftest import StudioPage, open_studio

TILTED = with_changes(load("prototype"), "airframe", tilt_deg=80.0)


@pytest.fixture(scope="module")
def tilted_studio() -> Iterator[Any]:
    from studio.app.server import StudioServer

    server = StudioServer(TILTED, host="127.0.0.1", port=0)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def page(browser: Any, tilted_studio: Any) -> Iterator[StudioPage]:
    studio_page = open_studio(browser, tilted_studio.url)
    yield studio_page
    studio_page.page.close()


def _spin_pixels(pixels: np.ndarray) -> tuple[int, int]:
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    blue = (b > r + 60) & (b > g + 20)
    orange = (r > b + 80) & (g > b + 20) & (r > g)
    return int(blue.sum()), int(orange.sum())


def _settled_pixels(page: StudioPage) -> np.ndarray:
    """Canvas pixels once two grabs 0.4 s apart agree (the camera has arrived)."""
    last = page.canvas_pixels()
    for _ in range(20):
        time.sleep(0.4)
        now = page.canvas_pixels()
        if now.shape == last.shape and float(np.mean(np.abs(now - last))) < 0.5:
            return now
        last = now
    return last


def test_tilted_discs_keep_their_spin_colours_on_screen(page: StudioPage,
                                                        tilted_studio: Any) -> None:
    """At β = 80° the discs stand nearly edge-on to viser's directional lights: without the
    ambient light they render grey (at 1280 × 720: ≈ 620 blue and ≈ 210 orange pixels
    against ≈ 2,700 and ≈ 640 with it)."""
    from studio.app.panels.airframe import AirframePanel

    blue, orange = _spin_pixels(_settled_pixels(page))
    session = next(iter(tilted_studio.sessions.values()))
    panel = next(p for p in session.panels if isinstance(p, AirframePanel))
    panel.ambient.intensity = 0.0  # what the scene looked like before the fix
    try:
        unlit_blue, unlit_orange = _spin_pixels(_settled_pixels(page))
    finally:
        panel.ambient.intensity = 1.0
    assert blue >= 2.5 * unlit_blue and orange >= 2.0 * unlit_orange, (
        blue, orange, unlit_blue, unlit_orange)
    assert blue >= 1000 and orange >= 300, (blue, orange)
    assert not page.errors


def _camera_reports(camera: Any, check: Any, timeout_s: float = 45.0) -> bool:
    """Wait until the camera the browser reports satisfies ``check(position, look_at)``."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        with contextlib.suppress(AssertionError):
            if check(np.asarray(camera.position), np.asarray(camera.look_at)):
                return True
        time.sleep(0.2)
    return False


def test_camera_presets_and_reset_view(page: StudioPage, tilted_studio: Any) -> None:
    from studio.app import layout
    from studio.app.panels.airframe import scene_framed_box

    p = page.page
    p.get_by_role("tab", name="Scene").click()
    session = next(iter(tilted_studio.sessions.values()))
    camera = session.client.camera
    start = _settled_pixels(page)
    p.get_by_role("button", name="Top", exact=True).click()

    def looks_down(position: np.ndarray, look_at: np.ndarray) -> bool:
        offset = position - look_at
        return bool(offset[2] > 0.99 * np.linalg.norm(offset))

    assert _camera_reports(camera, looks_down), "the camera does not look down"
    top = _settled_pixels(page)
    assert float(np.mean(np.abs(top - start))) > 3.0, "the Top view looks like the start"
    p.get_by_role("button", name="Reset view").click()
    expected = layout.camera_view("Reset", scene_framed_box(session, TILTED),
                                  fov_rad=camera.fov,
                                  canvas_px=(camera.image_width, camera.image_height))
    assert _camera_reports(camera, lambda pos, at: bool(
        np.allclose(pos, expected.position, atol=1e-3)
        and np.allclose(at, expected.look_at, atol=1e-3))), (
        "Reset view did not arrive", camera.position, camera.look_at, expected)
    back = _settled_pixels(page)
    assert float(np.mean(np.abs(back - top))) > 3.0, "Reset view looks like the Top view"
    assert not page.errors
