"""The studio page under refused input, in headless Chromium: a design the redraw cannot
handle, oversized and broken uploads (no "File uploaded successfully" next to a
refusal), and the access token of a studio served beyond loopback."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from studio.app.panels import load_panels
from studio.app.server import StudioServer
from studio.app.uploads import MAX_UPLOAD_BYTES
from studio.design import dumps, load_preset

from .conftest import StudioPage, field_input, open_studio
from .test_session_safety import UNDRAWABLE_TILT_DEG, FailingPanel

pytestmark = pytest.mark.browser

SUCCESS_NOTICE = "File uploaded successfully"


@pytest.fixture(scope="module")
def studio() -> Iterator[StudioServer]:
    server = StudioServer(load_preset("prototype"), host="127.0.0.1", port=0,
                          panels=[*load_panels(), FailingPanel])
    yield server
    server.stop()


def shot(page: Any, name: str) -> None:
    folder = os.environ.get("STUDIO_TEST_SHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(folder, f"{name}.png")))


def upload(page: Any, name: str, content: bytes) -> None:
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": name, "mimeType": "text/plain", "buffer": content}])


def notifications(page: Any) -> str:
    return " | ".join(page.locator(".mantine-Notification-root").all_inner_texts())


def test_undrawable_design_keeps_page_download_and_undo(first_page: StudioPage,
                                                        studio: StudioServer) -> None:
    page = first_page.page
    session = studio.wait_for_sessions(1)[0]
    start = session.design
    before = first_page.status()["hash"]
    field_input(page, "β exact (°)").fill(f"{UNDRAWABLE_TILT_DEG:g}")
    message = page.locator(".studio-message", has_text="redraw (FailingPanel)")
    message.wait_for(timeout=20_000)
    assert "the design is unchanged" in message.inner_text()
    shot(page, "undrawable-refused")
    assert session.design == start
    assert session.state.wait_shown(timeout=20)
    assert first_page.status()["hash"] == before
    with page.expect_download(timeout=20_000) as info:
        page.get_by_role("button", name="Download design (.toml)").click()
    assert Path(info.value.path()).read_text(encoding="utf-8") == dumps(start)
    page.get_by_role("button", name="Undo last change").click()
    page.locator(".studio-message", has_text="Nothing to undo").wait_for(timeout=20_000)
    assert session.design == start
    # The next good value is drawn and the refusal goes away.
    field_input(page, "β exact (°)").fill("34")
    first_page.wait_for_hash_change(before)
    assert session.design.airframe.tilt_deg == 34.0
    page.wait_for_function("() => !document.getElementById('studio-messages').innerText"
                           ".includes('redraw')", timeout=20_000)
    assert first_page.errors == []


def test_oversized_upload_is_refused_without_success_notice(first_page: StudioPage,
                                                            studio: StudioServer) -> None:
    page = first_page.page
    session = studio.wait_for_sessions(1)[0]
    design = session.design
    upload(page, "huge.toml", b"#" * (MAX_UPLOAD_BYTES + 200_000))
    message = page.locator(".studio-message", has_text="Upload refused")
    message.wait_for(timeout=30_000)
    assert f"{MAX_UPLOAD_BYTES:,} bytes" in message.inner_text()
    page.locator(".mantine-Notification-root", has_text="Upload refused").wait_for(
        timeout=20_000)
    page.wait_for_timeout(1500)  # viser's own notice would have turned to success by now
    shot(page, "oversized-upload")
    assert SUCCESS_NOTICE not in notifications(page)
    assert session.design == design
    # The button works again.
    assert page.get_by_role("button", name="Upload design (.toml)").is_enabled()


def test_broken_upload_is_refused_without_success_notice(first_page: StudioPage,
                                                         studio: StudioServer) -> None:
    page = first_page.page
    session = studio.wait_for_sessions(1)[0]
    design = session.design
    upload(page, "deep.toml", b"x = " + b"[" * 600 + b"]" * 600 + b"\n")
    page.locator(".studio-message", has_text="Upload refused").wait_for(timeout=30_000)
    page.wait_for_timeout(1500)
    shot(page, "broken-upload")
    assert SUCCESS_NOTICE not in notifications(page)
    assert "RecursionError" not in page.locator("#studio-messages").inner_text()
    assert session.design == design
    # A good upload still loads (viser's success notice may show for it).
    before = first_page.status()["hash"]
    upload(page, "hexa.toml", dumps(load_preset("hexa-x")).encode())
    first_page.wait_for_hash_change(before)
    assert session.design == load_preset("hexa-x")
    assert "Upload refused" not in page.locator("#studio-messages").inner_text()
    assert first_page.errors == []


def test_token_studio_opens_only_with_the_token(browser: Any) -> None:
    token = "browser-token-0123456789"
    server = StudioServer(load_preset("prototype"), host="0.0.0.0", port=0, token=token)
    try:
        local = f"http://127.0.0.1:{server.port}"
        assert server.url_for("127.0.0.1") == f"{local}/?token={token}"
        stranger = browser.new_context()
        try:
            page = stranger.new_page()
            response = page.goto(local + "/")
            assert response is not None and response.status == 403
            assert "access token" in page.inner_text("body")
        finally:
            stranger.close()
        assert not server.sessions
        opened = open_studio(browser, server.url_for("127.0.0.1"))
        try:
            (session,) = server.wait_for_sessions(1)
            assert session.state.wait_shown(timeout=30)
            opened.page.wait_for_selector("#studio-badge", timeout=30_000)
            shot(opened.page, "token-studio")
            assert opened.errors == []
        finally:
            opened.page.close()
    finally:
        server.stop()
