"""Presentation mode and design links (issue 14), in the Learn tab.

- **Presentation mode**: large fonts, the design controls collapsed and high-contrast text
  (a style sheet added to the page), for a projector at the back of a room.
- **Copy design link**: the page's own address with ``?design=<code>`` (a design code of
  :mod:`studio.design.code`: the design file, compressed); opening it in another browser
  loads that design (the page fills the code into "Load design code" and presses Load,
  so it goes through the normal, validated edit path). The code is shown too, for
  pasting by hand.
"""

from __future__ import annotations

import html
import json
from typing import TYPE_CHECKING

from viser import _messages

from studio.app.presentation import on_change, set_presentation
from studio.design import Design
from studio.design.code import design_code, design_from_code

if TYPE_CHECKING:
    from studio.app.session import Session

TAB = "Learn"
"""The tab these controls live in."""
LOAD_LABEL = "Load design code"
"""Label of the code entry (the page script looks for it)."""
LOAD_BUTTON = "Load"
"""Label of the load button (the page script presses it)."""
LINK_MAX_CODE_CHARS = 7_000
"""Longest design code put in a link: the studio's server (the ``websockets`` HTTP parser under
viser) reads request lines of at most 8 KiB and drops longer ones without an answer, and the
address around the code takes some of it. Longer codes (possible with a long non-ASCII
description or many arm rows; every preset is under 1.2 k) are offered as a code to paste."""
LINK_JS = """(() => { const u = new URL(window.location.href); u.searchParams.set('design', CODE);
  const link = u.toString(); const el = document.getElementById('studio-design-link');
  if (el) { el.textContent = link; el.dataset.link = link; }
  try { navigator.clipboard.writeText(link).catch(() => {}); } catch (e) {} })();"""
AUTOLOAD_JS = """(() => { const code = new URLSearchParams(window.location.search).get('design');
  if (!code) return; let tries = 0;
  const press = (el) => { for (const type of ['pointerdown', 'mousedown', 'pointerup', 'mouseup',
                                              'click']) {
      const C = type.startsWith('pointer') ? PointerEvent : MouseEvent;
      el.dispatchEvent(new C(type, {bubbles: true, cancelable: true, view: window, button: 0,
                                    buttons: 1, isPrimary: true, pointerId: 1,
                                    pointerType: 'mouse'})); } };
  const attempt = () => {
    const label = [...document.querySelectorAll('label')].find(l => l.textContent.trim() === LABEL);
    const button = [...document.querySelectorAll('button')].find(
      b => b.textContent.trim() === BUTTON);
    if (!label || !button) {
      const tab = [...document.querySelectorAll('[role="tab"]')].find(
        t => t.textContent.trim() === TAB);
      if (tab && tries % 10 === 0) press(tab);
      if (tries++ < 200) setTimeout(attempt, 100);
      return; }
    let box = label; while (box && !box.querySelector('input, textarea')) box = box.parentElement;
    const input = box.querySelector('input, textarea');
    const proto = input.tagName === 'TEXTAREA' ? HTMLTextAreaElement : HTMLInputElement;
    Object.getOwnPropertyDescriptor(proto.prototype, 'value').set.call(input, code);
    input.dispatchEvent(new Event('input', {bubbles: true}));
    setTimeout(() => button.click(), 300); };
  attempt(); })();"""
"""Page script run once per tab: a ``?design=`` code in the address is loaded."""


def code_html(design: Design) -> str:
    """The design code box (``data-code`` carries the code)."""
    code = design_code(design)
    return (f"<div id='studio-design-share' data-code='{html.escape(code, quote=True)}' "
            f"style='font-size:0.75em;padding:0 0.5em'>Design code ({len(code)} characters; "
            f"paste it into “{LOAD_LABEL}” in any studio):<textarea readonly rows='2' "
            f"style='width:100%;font-family:monospace;font-size:0.9em'>{html.escape(code)}"
            f"</textarea><div id='studio-design-link' style='word-break:break-all;"
            f"color:#0d47a1'></div></div>")


class SharePanel:
    """Presentation toggle, design code and link, and the code entry."""

    def __init__(self) -> None:
        self._session: Session | None = None
        self._shown: Design | None = None

    def build(self, session: Session) -> None:
        self._session = session
        gui = session.gui
        with session.tab(TAB), gui.add_folder("Present and share", expand_by_default=True):
            self.presentation = gui.add_checkbox("Presentation mode (projector)", False)
            self.presentation.on_update(session.guarded(lambda _e: self.set_presentation(
                bool(self.presentation.value))))
            on_change(session, self._presentation_changed)
            self.copy = gui.add_button("Copy design link")
            self.copy.on_click(session.guarded(lambda _e: self.copy_link()))
            self.code = gui.add_html("")
            self.entry = gui.add_text(LOAD_LABEL, "")
            self.load = gui.add_button(LOAD_BUTTON)
            self.load.on_click(session.guarded(lambda _e: self.load_code(str(self.entry.value))))
        self._run(AUTOLOAD_JS.replace("LABEL", json.dumps(LOAD_LABEL))
                  .replace("BUTTON", json.dumps(LOAD_BUTTON)).replace("TAB", json.dumps(TAB)))

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        if design != self._shown:
            self.code.content = code_html(design)
            self._shown = design

    # -- actions -------------------------------------------------------------------------

    def set_presentation(self, on: bool) -> None:
        """Presentation mode on or off (:mod:`studio.app.presentation`: style sheet, theme,
        design controls collapsed or expanded)."""
        session = self._session
        assert session is not None
        set_presentation(session, on)

    def _presentation_changed(self, on: bool) -> None:
        """Keep the checkbox in step when the hotkey P switched presentation mode."""
        if bool(self.presentation.value) != on:
            self.presentation.value = on

    def copy_link(self) -> None:
        """Put the link of the current design on the clipboard and under the code."""
        session = self._session
        assert session is not None
        code = design_code(session.design)
        if len(code) > LINK_MAX_CODE_CHARS:
            session.show_message(
                "share", f"This design's code is {len(code):,} characters: too long for a link "
                f"(at most {LINK_MAX_CODE_CHARS:,}; a longer address gets no answer from the "
                f"studio's server). Copy the design code below into “{LOAD_LABEL}” of any "
                "studio instead, or use “Download design (.toml)”.", kind="warning")
            return
        session.clear_message("share")
        self._run(LINK_JS.replace("CODE", json.dumps(code)))

    def load_code(self, code: str) -> bool:
        """Make the design of ``code`` the session's design (validated, one undo step); a
        bad code is refused with its reason and the design stays."""
        session = self._session
        assert session is not None
        accepted = session.propose(lambda _d: design_from_code(code), key=None,
                                   info="Loaded the design of a design code.")
        if accepted:
            with session.syncing_widgets():
                self.entry.value = ""
        return accepted

    def _run(self, source: str) -> None:
        session = self._session
        assert session is not None
        session.gui._websock_interface.queue_message(  # viser's own route for page scripts
            _messages.RunJavascriptMessage(source=source))
        session.client.flush()
