"""App helpers without a browser: list parsing, meshes, polygon chains, ports, the CLI."""

from __future__ import annotations

import io
import socket
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.app import meshes, plots
from studio.app.controls import _parse_list
from studio.app.server import PortBusyError, check_port, is_loopback
from studio.design import DesignError


def test_per_rotor_lists_parse_or_name_the_field() -> None:
    assert _parse_list("90, -90, 90,-90", "airframe.alpha_deg", 4, kind="float") == (
        90.0, -90.0, 90.0, -90.0)
    assert _parse_list("1, -1; 1, -1", "airframe.spin", 4, kind="sign") == (1, -1, 1, -1)
    for text, kind in (("90, 90", "float"), ("a, b, c, d", "float"), ("1, 2, 1, 1", "sign")):
        with pytest.raises(DesignError) as err:
            _parse_list(text, "airframe.alpha_deg", 4, kind=kind)
        problem = err.value.problems[0]
        assert problem.key == "airframe.alpha_deg"
        assert problem.value == text
        assert "rotor_count = 4" in problem.allowed


@pytest.mark.parametrize("q", [-1, 1])
def test_spin_arrow_turns_the_way_of_its_spin(q: int) -> None:
    """Seen from +z the arc starts at −40° and runs 260° counter-clockwise for q = −1
    (clockwise for q = +1, mirrored); the cone head sticks out past its end."""
    v = meshes.spin_arrow(q).vertices.astype(float)
    theta = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    along = theta if q < 0 else -theta  # angle measured in the direction of rotation
    rel = np.mod(along + 40.0 + 1.0, 360.0) - 1.0  # 0 at the tail, grows along the arrow
    assert rel.min() > -1.5
    assert 265.0 < rel.max() < 300.0  # the head, past the 260° arc
    wrong = np.mod(-along + 40.0 + 1.0, 360.0) - 1.0  # the opposite sense
    assert wrong.max() > 300.0
    assert meshes.spin_rgb(q) == (meshes.CCW_RGB if q < 0 else meshes.CW_RGB)


def _drawn_segments(grid: np.ndarray, *series: np.ndarray) -> np.ndarray:
    segs = []
    for y in series:
        pts = np.column_stack([grid, y])[~np.isnan(y)]
        segs += [(pts[k], pts[k + 1]) for k in range(len(pts) - 1)]
    return np.array(segs)


def _distance_to_segments(p: np.ndarray, segs: np.ndarray) -> float:
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab),
                                                                1e-300), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=3, max_value=12), st.floats(0.2, 3.0),
       st.sampled_from([0.0, np.pi / 4, np.pi / 6, np.pi / 2, 0.3]))
def test_polygon_series_draw_every_edge(k: int, radius: float, phase: float) -> None:
    """The two series together trace the whole outline, vertical end edges included
    (squares at 45° and hexagons at 30° have them), and nothing outside it."""
    angles = phase + 2 * np.pi * np.arange(k) / k
    vertices = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    grid = plots.polygon_grid([vertices], [], extent=radius * 1.2, samples=51)
    assert np.all(np.diff(grid) >= 0)
    upper, lower = plots.polygon_series(vertices, grid)
    segs = _drawn_segments(grid, upper, lower)
    for i in range(k):
        a, b = vertices[i], vertices[(i + 1) % k]
        for t in (0.0, 0.25, 0.5, 0.75):
            assert _distance_to_segments(a + t * (b - a), segs) < 1e-6 * radius
    # Nothing cuts across the inside: every drawn segment lies on an edge.
    edges = np.array([(vertices[i], vertices[(i + 1) % k]) for i in range(k)])
    for a, b in segs:
        for t in (0.0, 0.5, 1.0):
            assert _distance_to_segments(a + t * (b - a), edges) < 1e-6 * radius
    assert np.all(np.isnan(upper[grid < vertices[:, 0].min() - 1e-9]))


def test_circle_series_is_a_circle() -> None:
    grid = np.linspace(-2, 2, 101)
    up, low = plots.circle_series(1.5, grid)
    ok = ~np.isnan(up)
    assert np.allclose(grid[ok] ** 2 + up[ok] ** 2, 1.5**2)
    assert np.allclose(low[ok], -up[ok])
    assert np.all(np.isnan(up[np.abs(grid) > 1.5]))


def test_loopback_detection() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5")


def test_busy_port_is_reported() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(PortBusyError, match=f"port {port} .* already in use"):
            check_port("127.0.0.1", port)


def test_cli_serve_busy_port_and_bad_design() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        busy = subprocess.run(
            [sys.executable, "-m", "studio", "serve", "prototype", "--port", str(port)],
            capture_output=True, text=True, timeout=120)
    assert busy.returncode == 1
    assert f"port {port}" in busy.stderr and "already in use" in busy.stderr
    bad = subprocess.run([sys.executable, "-m", "studio", "serve", "no-such-preset"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert "no-such-preset" in bad.stderr and "unknown preset" in bad.stderr
    port_arg = subprocess.run([sys.executable, "-m", "studio", "serve", "--port", "70000"],
                              capture_output=True, text=True, timeout=120)
    assert port_arg.returncode == 2 and "1-65535" in port_arg.stderr


def test_export_downloads_are_the_cli_files(tmp_path: Path) -> None:
    """A download holds exactly the bytes ``studio export`` writes (zip members unchanged)."""
    exports = pytest.importorskip("studio.exports.bundle")
    from studio.app.downloads import download_payload
    from studio.design import load_preset

    design = load_preset("prototype")
    folder = exports.write_bundle(design, ["mixer", "px4"], out_dir=tmp_path)
    name, content = download_payload(design, "mixer")
    assert name.endswith("-mixer.zip")
    with zipfile.ZipFile(io.BytesIO(content)) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    assert members and set(members) == set(exports.export_files(design, "mixer").files)
    for path, data in members.items():
        assert (folder / path).read_bytes() == data
    name, content = download_payload(design, "px4")  # airframe.params + FLASHING.md
    assert name.endswith("-px4.zip")
    with zipfile.ZipFile(io.BytesIO(content)) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    assert set(members) == set(exports.export_files(design, "px4").files)
    for path, data in members.items():
        assert (folder / path).read_bytes() == data
