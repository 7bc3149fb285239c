"""Presentation mode (studio.app.presentation): per-tab theme, collapsed controls and the style
sheet, toggled by the command palette / hotkey P; in headless Chromium at 1280×720 the page's
type is large, black and the design controls are out of the way, and a second P restores it
(``STUDIO_PRESENT_SHOTS=DIR`` keeps the screenshot as DIR/presentation-mode.png)."""

from __future__ import annotations

import io
import os
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from viser import _messages

from studio.app.presentation import (
    BRAND_DARK_BLUE,
    COMMAND_LABEL,
    HOTKEY,
    PRESENTATION_CSS,
    ROOT_FONT_PX,
    STYLE_ID,
    PresentationPanel,
    _listeners,
    on_change,
    presentation_html,
    set_presentation,
)
from studio.app.server import StudioServer
from studio.app.session import Session

from .conftest import open_studio
from .fake_client import FakeClient
from .fake_client import wait_until as _wait


def _luminance(rgb: tuple[int, int, int]) -> float:
    """WCAG relative luminance of an sRGB colour (0-255 channels)."""
    lin = [(c / 255) / 12.92 if c / 255 <= 0.03928 else ((c / 255 + 0.055) / 1.055) ** 2.4
           for c in rgb]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def _contrast(a: tuple[int, int, int], b: tuple[int, int, int]) -> float:
    hi, lo = sorted((_luminance(a), _luminance(b)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


def test_style_sheet_is_large_black_and_high_contrast() -> None:
    assert ROOT_FONT_PX >= 20
    assert f"font-size: {ROOT_FONT_PX}px" in PRESENTATION_CSS
    assert "color: #000" in PRESENTATION_CSS
    assert _contrast((255, 255, 255), BRAND_DARK_BLUE) >= 7.0  # WCAG AAA for white on it
    on, off = presentation_html(True), presentation_html(False)
    assert f"<style id='{STYLE_ID}'>" in on and f"press {HOTKEY} to leave" in on
    assert "<style" not in off and "<script" not in on + off


def test_set_presentation_without_the_panel_changes_nothing() -> None:
    assert set_presentation(SimpleNamespace(panels=[]), True) is False  # type: ignore[arg-type]


# -- a real session over a raw websocket -------------------------------------------------




def _panel(sess: Session) -> PresentationPanel:
    return next(p for p in sess.panels if isinstance(p, PresentationPanel))


def _command_uuid(client: FakeClient) -> str:
    m = client.labelled(COMMAND_LABEL, message_type="RegisterCommandMessage")
    assert m["props"]["hotkey"] == HOTKEY and m["props"]["modifier"] is None
    return str(m["uuid"])


def _themes(client: FakeClient) -> list[dict[str, Any]]:
    return client.of_type("ThemeConfigurationMessage")


def _collapsed(client: FakeClient) -> list[bool]:
    return [bool(m["collapsed"]) for m in client.of_type("GuiSetPanelCollapsedMessage")]


def _new_sessions(studio: StudioServer, known: set[int], count: int) -> list[Session]:
    assert _wait(lambda: len(set(studio.sessions) - known) >= count)
    return [s for k, s in sorted(studio.sessions.items()) if k not in known]


def test_the_command_toggles_this_tab_only(studio: StudioServer) -> None:
    known = set(studio.sessions)
    first, second = FakeClient(studio.url), FakeClient(studio.url)
    try:
        sessions = _new_sessions(studio, known, 2)
        assert all(s.state.wait_shown(timeout=60) for s in sessions)
        uuid = _command_uuid(first)  # waits for it (other commands come first)
        themes_before = len(_themes(second))

        first.send(_messages.CommandTriggerMessage(uuid=uuid))
        assert _wait(lambda: any(_panel(s).on for s in sessions))
        (mine,) = [s for s in sessions if _panel(s).on]
        (other,) = [s for s in sessions if s is not mine]
        assert f"<style id='{STYLE_ID}'>" in _panel(mine).style.content
        assert _wait(lambda: any(m["colors"] for m in _themes(first)))
        assert _wait(lambda: _collapsed(first)[-1:] == [True])
        assert "<style" not in _panel(other).style.content
        time.sleep(0.3)
        assert len(_themes(second)) == themes_before  # the other tab saw nothing

        first.send(_messages.CommandTriggerMessage(uuid=uuid))
        assert _wait(lambda: not _panel(mine).on)
        assert "<style" not in _panel(mine).style.content
        assert _wait(lambda: _themes(first)[-1]["colors"] is None)
        assert _wait(lambda: _collapsed(first)[-1:] == [False])
        heard: list[tuple[bool, bool]] = []
        on_change(mine, lambda on: heard.append((on, mine.syncing)))
        assert set_presentation(mine, True) and _panel(mine).on  # the API other controls use
        assert set_presentation(mine, False) and not _panel(mine).on
        assert heard == [(True, True), (False, True)]  # listeners run as widget syncs
    finally:
        first.close()
        second.close()
    assert _wait(lambda: mine not in _listeners)  # dropped with the tab (no leak)


def test_a_server_started_for_presenting_opens_every_tab_in_presentation_mode(
        monkeypatch: Any) -> None:
    from studio.cli.main import build_parser
    from studio.design import load_preset

    args = build_parser().parse_args(["serve", "--present"])
    assert args.present is True and build_parser().parse_args(["serve"]).present is False
    seen: dict[str, Any] = {}
    monkeypatch.setattr("studio.app.server.serve", lambda design, **kw: seen.update(kw))
    assert args.func(args) == 0 and seen["presentation"] is True

    with StudioServer(load_preset("prototype"), host="127.0.0.1", port=0,
                      presentation=True) as srv:
        client = FakeClient(srv.url)
        try:
            (sess,) = srv.wait_for_sessions(1)
            assert _wait(lambda: _panel(sess).on)
            assert _wait(lambda: _collapsed(client)[-1:] == [True])
        finally:
            client.close()


# -- headless Chromium ---------------------------------------------------------------------


def _root_px(page: Any) -> float:
    return float(page.evaluate("() => getComputedStyle(document.documentElement).fontSize")
                 .removesuffix("px"))


def test_presentation_mode_in_chromium_at_1280x720(browser: Any, studio: Any,
                                                   tmp_path: Path) -> None:
    from PIL import Image

    sp = open_studio(browser, studio.url)
    page = sp.page
    try:
        page.set_viewport_size({"width": 1280, "height": 720})
        controls = page.get_by_label("Rotor count n", exact=True)
        assert controls.is_visible() and _root_px(page) < 18
        page.mouse.click(760, 660)  # the 3D view: no text field has the focus
        page.keyboard.press(HOTKEY.lower())
        page.wait_for_selector(f"#{STYLE_ID}", state="attached", timeout=30_000)
        page.wait_for_function("() => parseFloat(getComputedStyle(document.documentElement)"
                               ".fontSize) >= 20", timeout=30_000)
        assert _root_px(page) == ROOT_FONT_PX
        page.wait_for_function("() => { const e = [...document.querySelectorAll('label')].find("
                               "l => l.textContent.trim() === 'Rotor count n');"
                               " return !e || e.getBoundingClientRect().width === 0; }",
                               timeout=30_000)
        tab = page.get_by_role("tab", name="Readouts")
        assert tab.bounding_box()["height"] >= 40  # type: ignore[index]
        colour = page.evaluate("() => getComputedStyle(document.querySelector('[role=tab]'))"
                               ".color")
        assert colour == "rgb(0, 0, 0)"
        filled = page.evaluate("() => getComputedStyle(document.documentElement)"
                               ".getPropertyValue('--mantine-primary-color-filled')").strip()
        rgb = tuple(int(filled[i:i + 2], 16) for i in (1, 3, 5))
        assert _contrast((255, 255, 255), rgb) >= 7.0, filled  # white on filled buttons
        banner = page.evaluate("() => getComputedStyle(document.body, '::after').content")
        assert f"press {HOTKEY} to leave" in banner
        folder = Path(os.environ.get("STUDIO_PRESENT_SHOTS") or tmp_path)
        folder.mkdir(parents=True, exist_ok=True)
        time.sleep(1.0)
        png = page.screenshot(path=str(folder / "presentation-mode.png"))
        pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
        assert pixels.shape == (720, 1280, 3) and pixels.std() > 20
        dark = (pixels.max(axis=2) < 60)[:, :420]  # black type in the analysis panel
        assert dark.mean() > 0.02

        page.keyboard.press(HOTKEY.lower())
        page.wait_for_selector(f"#{STYLE_ID}", state="detached", timeout=30_000)
        page.wait_for_function("() => parseFloat(getComputedStyle(document.documentElement)"
                               ".fontSize) < 18", timeout=30_000)
        controls.wait_for(state="visible", timeout=30_000)
        assert not sp.errors, sp.errors
    finally:
        page.close()
