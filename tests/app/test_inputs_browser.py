"""Inputs never lie (issue 13), in headless Chromium with real keystrokes: a typed field
applies its whole value on Enter (or when left, or when idle), scientific notation is
understood, a refused field shows the accepted value again and the message names it,
the slider's own number box tells the truth, and an edited preset is renamed in the
status line and every download name. Tests share one page and run in file order."""

from __future__ import annotations

import os
import re
import time
from pathlib import Path
from typing import Any

import pytest

from studio.exports.bundle import bundle_name

from .conftest import StudioPage, field_input

pytestmark = pytest.mark.browser

KEY_DELAY_MS = 150
"""Pause between keystrokes: a person typing, long enough for the server to see each key."""


def session_of(studio: Any) -> Any:
    return studio.wait_for_sessions(1)[0]


def type_into(page: Any, label: str, text: str, *, enter: bool = True,
              paste: bool = False) -> None:
    """Select the field's text and type ``text`` key by key (or paste it), then Enter."""
    box = field_input(page, label)
    box.click()
    page.keyboard.press("Control+A")
    if paste:
        page.keyboard.insert_text(text)
    else:
        page.keyboard.type(text, delay=KEY_DELAY_MS)
    if enter:
        page.keyboard.press("Enter")


def refusal(page: Any) -> Any:
    return page.locator(".studio-message[data-slot='refusal']")


def wait_value(page: Any, label: str, value: str) -> None:
    field_input(page, label).wait_for(timeout=20_000)
    page.wait_for_function(
        "([sel, v]) => { const e = document.evaluate(sel, document, null,"
        " XPathResult.FIRST_ORDERED_NODE_TYPE, null).singleNodeValue; return e && e.value === v; }",
        arg=[f"//label[contains(., '{label}')]/ancestor::div[contains(@class, "
             f"'mantine-Flex-root')][1]//input[contains(@class, 'mantine-TextInput-input')]",
             value], timeout=20_000)


def shot(page: Any, name: str) -> None:
    folder = os.environ.get("STUDIO_TEST_SHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(folder, f"{name}.png")))


def test_typing_95_never_applies_9(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    start = session.design
    seen: list[float] = []
    session.state.records.clear()
    type_into(page, "β exact (°)", "95", enter=False)
    seen.append(session.design.airframe.tilt_deg)  # after both keys, before Enter
    page.keyboard.press("Enter")
    refusal(page).filter(has_text="β exact (°)").wait_for(timeout=20_000)
    text = refusal(page).inner_text()
    assert "β exact (°): 95 refused" in text and "the design is unchanged" in text
    assert "β exact (°) = 95: a number of degrees with 0 <= β < 90" in text
    wait_value(page, "β exact (°)", "30")  # the field shows the accepted value again
    assert seen == [30.0] and session.design == start
    assert not session.state.can_undo  # no 9° design was ever made
    shot(page, "inputs-beta-95-refused")
    # A whole value typed and entered is one change; undo goes straight back.
    before = first_page.status()["hash"]
    type_into(page, "β exact (°)", "45")
    first_page.wait_for_hash_change(before)
    assert session.design.airframe.tilt_deg == 45.0
    assert refusal(page).count() == 0  # the accepted value cleared the refusal
    page.get_by_role("button", name="Undo last change").click()
    page.wait_for_function("() => document.getElementById('studio-status')"
                           ".innerText.includes('β = 30°')", timeout=20_000)
    assert session.design == start
    assert first_page.errors == []


def test_a_field_left_alone_applies_by_itself(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    before = first_page.status()["hash"]
    type_into(page, "β exact (°)", "35", enter=False)
    first_page.wait_for_hash_change(before)  # no Enter: applied after the idle delay
    assert session.design.airframe.tilt_deg == 35.0


def test_scientific_notation_is_understood(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    design = session.design
    for paste in (False, True):
        type_into(page, "Mass m (kg)", "1e9", paste=paste)
        message = refusal(page).filter(has_text="Mass m (kg) = 1e9")
        message.wait_for(timeout=20_000)
        assert "a mass in kg from 0.01 to 1000" in message.inner_text()
        wait_value(page, "Mass m (kg)", "3.188")
        assert session.design == design  # never 19 kg
    before = first_page.status()["hash"]
    type_into(page, "Mass m (kg)", "2.5e0")
    first_page.wait_for_hash_change(before)
    assert session.design.body.mass_kg == 2.5
    wait_value(page, "Mass m (kg)", "2.5")


def test_text_gets_a_message_that_replaces_a_stale_one(first_page: StudioPage,
                                                       studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    span = session.design.airframe.cross_span_m
    type_into(page, "Mass m (kg)", "-1")
    refusal(page).filter(has_text="Mass m (kg) = -1").wait_for(timeout=20_000)
    type_into(page, "Cross-span L (m)", "abc")
    refusal(page).filter(has_text='Cross-span L (m) = "abc"').wait_for(timeout=20_000)
    assert "Mass" not in refusal(page).inner_text()  # only the latest outcome is shown
    wait_value(page, "Cross-span L (m)", f"{span:.12g}")
    wait_value(page, "Mass m (kg)", "2.5")
    shot(page, "inputs-abc-refused")


def test_refused_b_lists_only_b_in_its_units(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    type_into(page, "b (µN·s²/rad²)", "-1")
    message = refusal(page).filter(has_text="b (µN·s²/rad²) = -1")
    message.wait_for(timeout=20_000)
    text = message.inner_text()
    assert "from 0.0001 to 10000000 µN·s²/rad²" in text
    assert "drag_coeff" not in text
    assert not re.search(r"\bNone\b|\bTrue\b|\{'", text)


def test_slider_number_box_merges_and_tells_the_truth(first_page: StudioPage,
                                                      studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    start = session.design
    box = page.locator("label", has_text="Tilt β (°)").locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]"
        "//input[contains(@class, 'mantine-NumberInput-input')]")
    box.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("95", delay=KEY_DELAY_MS)
    message = refusal(page).filter(has_text="Tilt β (°)")
    message.wait_for(timeout=20_000)
    text = message.inner_text()
    kept = session.design.airframe.tilt_deg
    assert f"Tilt β (°) stays {kept:g}" in text  # what the design is now, not "unchanged"
    assert "unchanged" not in text
    if kept != start.airframe.tilt_deg:  # the box sent 9 first: one undo step back
        page.get_by_role("button", name="Undo last change").click()
        page.wait_for_function(f"() => document.getElementById('studio-status')"
                               f".innerText.includes('β = {start.airframe.tilt_deg:g}°')",
                               timeout=20_000)
        assert session.design == start


def test_an_edited_preset_is_renamed_everywhere(first_page: StudioPage, studio: Any) -> None:
    page = first_page.page
    session = session_of(studio)
    before = first_page.status()["hash"]
    type_into(page, "β exact (°)", "40")
    first_page.wait_for_hash_change(before)
    page.wait_for_function("() => document.getElementById('studio-status')"
                           ".innerText.startsWith('prototype-edited ·')", timeout=20_000)
    design = session.design
    assert design.name == "prototype-edited"
    with page.expect_download(timeout=20_000) as info:
        page.get_by_role("button", name="Download design (.toml)").click()
    assert info.value.suggested_filename == f"{bundle_name(design)}.toml"
    page.get_by_text("Export for flight controllers", exact=True).click()
    with page.expect_download(timeout=60_000) as info:
        page.get_by_role("button", name="Download export").click()
    assert info.value.suggested_filename == f"{bundle_name(design)}-mixer.zip"
    assert info.value.suggested_filename.startswith("prototype-edited-")
    shot(page, "inputs-edited-name")
    assert first_page.errors == []


def test_enter_clears_the_form_after_the_redraw(first_page: StudioPage, studio: Any) -> None:
    """Issue 21: the form's submit echo (it clears the dirty mark, and wakes the page's 3D
    render loop) is sent after the redraw the submit causes, not before it
    (studio.app.submits) — so the redraw never waits behind a frame drawn for the echo."""
    from studio.app.viser_compat import recording

    page = first_page.page
    session = session_of(studio)
    before = first_page.status()["hash"]
    with recording(session.client) as seen:
        type_into(page, "β exact (°)", "33")
        after = first_page.wait_for_hash_change(before)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and not any(
                type(m).__name__ == "GuiFormSubmitMessage" for m in list(seen)):
            time.sleep(0.05)
    messages = list(seen)
    kinds = [type(m).__name__ for m in messages]
    assert "GuiFormSubmitMessage" in kinds, kinds
    echo = kinds.index("GuiFormSubmitMessage")
    status = [i for i, m in enumerate(messages) if type(m).__name__ == "GuiUpdateMessage"
              and f"data-hash='{after}'" in str(getattr(m, "updates", {}).get("content", ""))]
    assert status, "the redraw's status line was not among the messages"
    assert status[-1] < echo, (status, echo, kinds)
    assert session.design.airframe.tilt_deg == 33.0
    assert first_page.errors == []
