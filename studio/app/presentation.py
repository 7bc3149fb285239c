"""Presentation mode (issue 14): the studio readable from the back of a room on a projector.

On: the page's root font grows to :data:`ROOT_FONT_PX` (every Mantine size is in rem, so
labels, inputs, tabs and the panels' HTML grow with it), all text turns black and bold enough
for a washed-out projector, the primary colour becomes a dark blue (white on it has
contrast 8.6:1), the right-hand design controls collapse to their rail (the 3D view gets the room)
and a banner at the bottom says how to leave (the style sheet's ``body::after``). Off:
everything back as it was; the controls expand.

The toggle is the command "Presentation mode (projector)" of viser's command palette with the
hotkey **P** (ignored while typing in a field), and :func:`set_presentation` for any other
control (e.g. a checkbox of another panel, kept in step through :func:`on_change`). It is
per tab: one presenter's projector does not change anybody else's page.

The style sheet is an ordinary ``<style>`` element inside an HTML widget of this panel (no
script, nothing run in the page), so it appears and disappears with the widget's content.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from studio.app.session import Session
    from studio.design import Design

TAB = "Readouts"
"""Tab holding the (invisible) style widget: the tab a session opens on."""
COMMAND_LABEL = "Presentation mode (projector)"
"""Label of the command-palette entry."""
HOTKEY = "P"
"""Key that toggles presentation mode (no modifier)."""
ROOT_FONT_PX = 22
"""Root font size in presentation mode (px; the studio's normal root is ≈ 15 px)."""
BRAND_DARK_BLUE = (13, 71, 161)
"""Primary colour in presentation mode (RGB 0-255): buttons, active tab, slider bars."""
STYLE_ID = "studio-presentation"
"""``id`` of the ``<style>`` element while presentation mode is on."""
BANNER_TEXT = f"Presentation mode · press {HOTKEY} to leave"
"""Banner at the bottom of the page while presentation mode is on."""


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#" + "".join(f"{c:02x}" for c in rgb)


PRESENTATION_CSS = f"""
html {{ font-size: {ROOT_FONT_PX}px !important; }}
:root {{ --mantine-primary-color-filled: {_hex(BRAND_DARK_BLUE)} !important;
  --mantine-primary-color-filled-hover: #000 !important; }}
body, label, p, li, td, th, span, .mantine-Text-root, .mantine-InputWrapper-label,
.mantine-Input-input, .mantine-Slider-markLabel, .mantine-Select-option,
[style*="color:#444"], [style*="color:#555"], [style*="color:#666"], [style*="color:#777"],
[style*="color:#888"], [style*="color: #666"], [style*="color:grey"], [style*="color:gray"],
[style*="mantine-color-dimmed"] {{ color: #000 !important; }}
body {{ font-weight: 500; }}
b, strong, th {{ font-weight: 800 !important; }}
[role="tab"], [role="tab"] * {{ color: #000 !important; opacity: 1 !important;
  font-weight: 700 !important; }}
[role="tab"][aria-selected="true"] {{ border-bottom: 0.2rem solid #000 !important; }}
.mantine-Input-input {{ border: 2px solid #000 !important; }}
code, pre {{ color: #000 !important; background: #f0f0f0 !important; }}
.js-plotly-plot text {{ fill: #000 !important; }}
.js-plotly-plot .xtick text, .js-plotly-plot .ytick text {{ font-size: 15px !important; }}
.js-plotly-plot .scatterlayer .js-line {{ stroke-width: 3px !important; }}
body::after {{ content: "{BANNER_TEXT}"; position: fixed; left: 50%; bottom: 0.3rem;
  transform: translateX(-50%); z-index: 1000; background: #000; color: #fff;
  font-size: 0.7rem; font-weight: 700; padding: 0.15rem 0.6rem; border-radius: 0.3rem;
  opacity: 0.8; pointer-events: none; }}
"""
"""Style sheet of presentation mode (pure CSS, scoped to this tab's page)."""


def presentation_html(on: bool) -> str:
    """Content of the style widget: the style sheet (banner included) when ``on``, else an
    empty marker."""
    if not on:
        return f"<div data-presentation='off' id='{STYLE_ID}-off'></div>"
    return f"<style id='{STYLE_ID}'>{PRESENTATION_CSS}</style>"


@dataclass(frozen=True)
class Theme:
    """The per-tab viser theme of one mode."""

    brand_color: tuple[int, int, int] | None
    """Primary colour (RGB 0-255); ``None`` keeps viser's default."""
    control_width: str
    """viser control width: ``"small"``, ``"medium"`` or ``"large"``."""


NORMAL_THEME = Theme(brand_color=None, control_width="large")
"""The studio's usual theme (as set when a session is built)."""
PRESENTATION_THEME = Theme(brand_color=BRAND_DARK_BLUE, control_width="large")
"""The theme of presentation mode."""


_listeners: weakref.WeakKeyDictionary[Session, list[Callable[[bool], None]]] = (
    weakref.WeakKeyDictionary())


def on_change(session: Session, listener: Callable[[bool], None]) -> None:
    """Call ``listener(on)`` whenever presentation mode of ``session``'s tab is switched (by
    the hotkey, the command palette or :func:`set_presentation`), inside
    ``session.syncing_widgets()`` so a checkbox set there does not count as a user edit.
    May be called before the panel is built (any panel order); listeners are dropped when the
    tab closes (:meth:`PresentationPanel.close`)."""
    _listeners.setdefault(session, []).append(listener)


class PresentationPanel:
    """The presentation toggle of one tab: command-palette entry, hotkey and style widget."""

    def __init__(self) -> None:
        self._session: Session | None = None
        self.on = False
        """Whether presentation mode is on in this tab."""

    def build(self, session: Session) -> None:
        self._session = session
        gui = session.gui
        with session.tab(TAB):
            self.style = gui.add_html(presentation_html(False))
        self.command = gui.add_command(
            COMMAND_LABEL, hotkey=HOTKEY,  # type: ignore[arg-type]
            description="Large type, design controls collapsed, high contrast; "
                        f"press {HOTKEY} again to leave")
        self.command.on_trigger(session.guarded(lambda _e: self.set(not self.on)))

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        """Nothing follows the design: presentation mode is a property of the page."""

    def close(self, session: Session) -> None:
        """The tab has gone: drop its listeners (they hold its panels, and so the session)."""
        _listeners.pop(session, None)

    def set(self, on: bool) -> None:
        """Presentation mode on or off in this tab (idempotent)."""
        session = self._session
        assert session is not None
        self.on = bool(on)
        theme = PRESENTATION_THEME if self.on else NORMAL_THEME
        gui = session.gui
        gui.configure_theme(control_width=theme.control_width,  # type: ignore[arg-type]
                            show_share_button=False, brand_color=theme.brand_color)
        self.style.content = presentation_html(self.on)
        if self.on:
            gui.main_panel.minimize()
        else:
            gui.main_panel.expand()
        with session.syncing_widgets():
            for listener in list(_listeners.get(session, ())):
                listener(self.on)
        session.client.flush()


def presentation_panel(session: Session) -> PresentationPanel | None:
    """The session's presentation panel (``None`` when it is not registered)."""
    return next((p for p in session.panels if isinstance(p, PresentationPanel)), None)


def set_presentation(session: Session, on: bool) -> bool:
    """Presentation mode on or off in ``session``'s tab; ``False`` when the panel is not
    registered (nothing changed)."""
    panel = presentation_panel(session)
    if panel is None:
        return False
    panel.set(on)
    return True
