"""Fixtures for the browser tests: a studio server on a free loopback port and a headless
Debian Chromium driven by Playwright."""

from __future__ import annotations

import contextlib
import io
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run",
]
LOAD_TIMEOUT_MS = 90_000
IGNORED_CONSOLE = ("GL Driver Message", "GPU stall due to ReadPixels")


@dataclass
class StudioPage:
    """A Playwright page on the studio plus its console errors."""

    page: Any
    errors: list[str] = field(default_factory=list)

    def status(self) -> dict[str, str]:
        """The status line's data attributes (``seq``, ``hash``)."""
        loc = self.page.locator("#studio-status")
        return {"seq": loc.get_attribute("data-seq") or "",
                "hash": loc.get_attribute("data-hash") or ""}

    def wait_for_hash_change(self, old: str, timeout_ms: int = 30_000) -> str:
        self.page.wait_for_function(
            "old => { const e = document.getElementById('studio-status');"
            " return e && e.dataset.hash && e.dataset.hash !== old; }",
            arg=old, timeout=timeout_ms)
        return self.status()["hash"]

    def canvas_pixels(self) -> np.ndarray:
        """RGB pixels of the 3D canvas (after two animation frames)."""
        from PIL import Image

        self.page.evaluate("() => new Promise(r => requestAnimationFrame(() => "
                           "requestAnimationFrame(r)))")
        time.sleep(0.3)
        png = self.page.locator("canvas[data-engine^='three.js']").screenshot()
        shots = os.environ.get("STUDIO_TEST_SHOTS")
        if shots:  # for looking at what the tests compared
            Path(shots).mkdir(parents=True, exist_ok=True)
            count = len(list(Path(shots).glob("*.png")))
            Path(shots, f"canvas-{count:02d}.png").write_bytes(png)
            self.page.screenshot(path=str(Path(shots, f"page-{count:02d}.png")))
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def open_studio(browser: Any, url: str) -> StudioPage:
    """Open ``url`` in a new page and wait until the first design is drawn."""
    page = browser.new_page(viewport={"width": 1500, "height": 950})
    result = StudioPage(page)

    def on_console(msg: Any) -> None:
        if msg.type == "error" and not any(s in msg.text for s in IGNORED_CONSOLE):
            result.errors.append(msg.text)

    page.on("console", on_console)
    page.on("pageerror", lambda exc: result.errors.append(f"pageerror: {exc}"))
    page.goto(url)
    page.wait_for_selector("#studio-status:not([data-seq='0'])", timeout=LOAD_TIMEOUT_MS)
    close = page.locator(".mantine-Notification-root button")
    if close.count():  # the "software WebGL" notice covers part of the scene
        with contextlib.suppress(Exception):
            close.first.click(timeout=3000)
    return result


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} is not installed")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def studio() -> Iterator[Any]:
    from studio.app.server import StudioServer
    from studio.design import load_preset

    server = StudioServer(load_preset("prototype"), host="127.0.0.1", port=0)
    yield server
    server.stop()


@pytest.fixture
def tab(studio: Any) -> Iterator[tuple[Any, Any]]:
    """One headless tab of the module's ``studio``: ``(FakeClient, Session)``, closed after
    the test (see :func:`tests.app.fake_client.fake_session`)."""
    from .fake_client import fake_session

    with fake_session(studio) as pair:
        yield pair


@pytest.fixture(scope="module")
def first_page(browser: Any, studio: Any) -> Iterator[StudioPage]:
    page = open_studio(browser, studio.url)
    yield page
    page.page.close()


def field_input(page: Any, label: str) -> Any:
    """The text input of the typed design field ``label`` (viser does not link a text
    field's <label> to its input, so ``get_by_label`` cannot find it)."""
    return page.locator("label", has_text=label).locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]"
        "//input[contains(@class, 'mantine-TextInput-input')]")
