"""The studio in a real headless Chromium: load, controls, β entry, refusals, sessions,
uploads. Tests in this module share one page and run in file order."""

from __future__ import annotations

import time
import zipfile
from typing import Any

import numpy as np
import pytest

from studio.app.downloads import design_file_name
from studio.design import dumps, load_preset

from .conftest import StudioPage, field_input, open_studio

pytestmark = pytest.mark.browser

CONTROL_LABELS = (
    "Rotor count n", "Orientation class", "β exact (°)", "α sign s_α", "Spin of rotor 1",
    "Cross-span L (m)", "Comparator L_j (m)", "b (µN·s²/rad²)", "d/b (mm)", "ω_max (rad/s)",
    "Mass m (kg)", "Load preset",
)
BUTTONS = ("Undo last change", "Reset to start design", "Upload design (.toml)",
           "Download design (.toml)")


def text_input(page: Any, label: str) -> Any:
    """The input of a viser text field (its <label> is not linked to the input)."""
    return page.locator("label", has_text=label).locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]//input")


def session_of(studio: Any, index: int = 0) -> Any:
    return studio.wait_for_sessions(index + 1)[index]


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape
    return float(np.mean(np.abs(a - b).sum(axis=2) > 30))


def test_page_loads_without_console_errors(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    page.wait_for_selector("#studio-badge", timeout=30_000)
    assert "FULLY ACTUATED" in page.locator("#studio-badge").inner_text()
    pixels = first_page.canvas_pixels()
    # Not a blank canvas: the airframe, polytopes and grid cover a good part of it.
    background = np.median(pixels.reshape(-1, 3), axis=0)
    assert np.mean(np.abs(pixels - background).sum(axis=2) > 40) > 0.02
    assert first_page.errors == []


def test_controls_exist(first_page: StudioPage) -> None:
    page = first_page.page
    for label in CONTROL_LABELS:  # typed fields are text inputs (see field_input)
        assert page.get_by_label(label, exact=True).count() + field_input(page, label).count() \
            >= 1, label
    assert page.get_by_text("Tilt β (°)", exact=True).count() >= 1
    for name in BUTTONS:
        assert page.get_by_role("button", name=name).count() == 1, name
    for tab in ("Readouts", "Constraints", "Efficiency", "Scene", "Arm"):
        assert page.get_by_role("tab", name=tab).count() == 1, tab
    # Per-rotor α/β inputs are for classes other than S1 only.
    assert page.get_by_text("α_i (°)", exact=True).count() == 0
    assert text_input(page, "α_i (°)").count() == 0


def test_beta_entry_changes_scene_and_readouts(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    before_pixels = first_page.canvas_pixels()
    before_forces = page.locator("#studio-forces").inner_text()
    before_hash = first_page.status()["hash"]
    field_input(page, "β exact (°)").fill("40")
    first_page.wait_for_hash_change(before_hash)
    assert session.design.airframe.tilt_deg == 40.0
    assert session.state.wait_shown(timeout=20)
    page.wait_for_function("t => !document.getElementById('studio-forces').innerText"
                           ".includes(t)", arg=before_forces.splitlines()[1], timeout=20_000)
    after_forces = page.locator("#studio-forces").inner_text()
    assert after_forces != before_forces
    after_pixels = first_page.canvas_pixels()
    assert changed_fraction(before_pixels, after_pixels) > 0.003
    # The slider's own number box follows the exact entry.
    assert page.locator("input[value='40']").count() >= 2
    assert first_page.errors == []


def test_invalid_entry_is_refused_with_a_message(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    design = session.design
    before_hash = first_page.status()["hash"]
    field_input(page, "β exact (°)").fill("95")
    message = page.locator(".studio-message", has_text="airframe.tilt_deg")
    message.wait_for(timeout=20_000)
    text = message.inner_text()
    assert "refused" in text and "95" in text and "0 <= β < 90" in text
    assert session.design == design
    assert session.state.wait_shown(timeout=20)
    assert first_page.status()["hash"] == before_hash
    field_input(page, "Mass m (kg)").fill("-2")
    page.locator(".studio-message", has_text="body.mass_kg").wait_for(timeout=20_000)
    assert session.design == design


def test_undo_returns_to_the_design_before_the_change(first_page: StudioPage,
                                                      studio: Any) -> None:
    session = session_of(studio)
    design = session.design
    before_hash = first_page.status()["hash"]
    span = "0.83" if design.airframe.cross_span_m == 0.81 else "0.81"
    field_input(first_page.page, "Cross-span L (m)").fill(span)
    changed_hash = first_page.wait_for_hash_change(before_hash)
    assert session.design.airframe.cross_span_m == float(span)
    first_page.page.get_by_role("button", name="Undo last change").click()
    first_page.wait_for_hash_change(changed_hash)
    assert session.design == design


def test_other_classes_show_per_rotor_inputs(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    before = first_page.status()["hash"]
    page.get_by_label("Orientation class", exact=True).click()
    page.get_by_role("option", name="Q1", exact=True).click()
    first_page.wait_for_hash_change(before)
    assert session.design.airframe.orientation_class == "Q1"
    page.get_by_text("α_i (°)", exact=True).wait_for(timeout=20_000)
    alpha = text_input(page, "α_i (°)")
    assert alpha.input_value() == "90, -90, 90, -90, 90, -90"
    before = first_page.status()["hash"]
    alpha.fill("90, -90, 90, -90, 90, -80")
    first_page.wait_for_hash_change(before)
    assert session.design.airframe.alpha_deg == (90.0, -90.0, 90.0, -90.0, 90.0, -80.0)
    design = session.design
    alpha.fill("90, -90")
    message = page.locator(".studio-message", has_text="airframe.alpha_deg")
    message.wait_for(timeout=20_000)
    assert "rotor_count = 6" in message.inner_text()
    assert session.design == design


def test_download_is_the_design_file(first_page: StudioPage, studio: Any) -> None:
    session = session_of(studio)
    with first_page.page.expect_download(timeout=20_000) as info:
        first_page.page.get_by_role("button", name="Download design (.toml)").click()
    download = info.value
    assert download.suggested_filename == design_file_name(session.design)  # <name>-<hash>
    with open(download.path(), encoding="utf-8") as fh:
        assert fh.read() == dumps(session.design)


def test_export_download_is_the_cli_bundle_file(first_page: StudioPage, studio: Any) -> None:
    exports = pytest.importorskip("studio.exports.bundle")
    session = session_of(studio)
    page = first_page.page
    page.get_by_text("Export for flight controllers", exact=True).click()
    with page.expect_download(timeout=60_000) as info:
        page.get_by_role("button", name="Download export").click()
    with zipfile.ZipFile(info.value.path()) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    assert members == dict(exports.export_files(session.design, "mixer").files)
    page.locator(".studio-message", has_text="Downloaded").wait_for(timeout=20_000)


def upload(page: Any, name: str, content: bytes) -> None:
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": name, "mimeType": "text/plain", "buffer": content}])


def test_broken_toml_upload_changes_nothing(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    design = session.design
    before_hash = first_page.status()["hash"]
    upload(page, "broken.toml", b"[airframe\nrotor_count = 6\n")
    page.locator(".studio-message", has_text="not valid TOML").wait_for(timeout=20_000)
    assert session.design == design
    bad = dumps(design).replace("rotor_count = 6", "rotor_count = 7").encode()
    upload(page, "odd.toml", bad)
    message = page.locator(".studio-message", has_text="airframe.rotor_count")
    message.wait_for(timeout=20_000)
    assert "even integer from 4 to 12" in message.inner_text()
    assert session.design == design
    assert first_page.status()["hash"] == before_hash
    # A good file is loaded.
    upload(page, "hexa.toml", dumps(load_preset("hexa-x")).encode())
    first_page.wait_for_hash_change(before_hash)
    assert session.design == load_preset("hexa-x")
    page.wait_for_function("() => document.getElementById('studio-badge').innerText"
                           ".includes('UNDER-ACTUATED')", timeout=20_000)
    assert first_page.errors == []


def test_two_pages_keep_independent_designs(browser: Any, first_page: StudioPage,
                                            studio: Any) -> None:
    first = session_of(studio, 0)
    first_design = first.design
    second_page = open_studio(browser, studio.url)
    try:
        second = session_of(studio, 1)
        assert second is not first
        assert second.design == load_preset("prototype")
        before = second_page.status()["hash"]
        field_input(second_page.page, "Cross-span L (m)").fill("0.9")
        second_page.wait_for_hash_change(before)
        assert second.design.airframe.cross_span_m == 0.9
        assert first.design == first_design
        assert field_input(first_page.page, "Cross-span L (m)").input_value() \
            != "0.9"
        assert second_page.errors == []
    finally:
        second_page.page.close()
    # The closed tab's session is dropped (its worker stopped); the first one stays.
    deadline = time.monotonic() + 20
    while len(studio.sessions) > 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert list(studio.sessions.values()) == [first]
    assert second._closed
