"""Panels of the browser studio: the plug-in interface other engineers extend.

A panel is one part of a session's page (GUI widgets in a tab and/or nodes in
the 3D scene). Every browser tab gets its own :class:`~studio.app.session.Session`
and therefore its own instance of every panel.

The interface (exact)::

    class Panel(Protocol):
        def build(self, session: SessionAPI) -> None: ...
        def update(self, session: SessionAPI, design: Design, previous: Design | None) -> None: ...

- ``build(session)`` is called once, when the browser tab connects, before the
  first ``update``. Create widgets inside ``with session.tab("Label"):`` (a tab
  of the left-hand analysis panel, created on first use, in creation order;
  panels may share a tab) and scene nodes under a name prefix of your own
  (``session.scene.add_*("/mypanel/...")``; ``/airframe/...`` nodes move with the
  body). Wrap every widget callback with ``session.guarded(fn)``: an exception is
  shown in the page instead of being lost, a ``DesignError`` is shown as a
  refusal, and callbacks fired while the session writes the design back into
  widgets are skipped (the server never dies from client input).
- ``update(session, design, previous)`` is called on the session's worker
  thread after every accepted design change (``previous`` is ``None`` on the
  first call), inside one ``client.atomic()`` batch together with every other
  panel, followed by one flush. It must be fast — it runs while a slider is
  dragged and the whole page has ~30 ms at n = 6 (``session.timings`` records
  each panel's share; ``bench/bench_app.py`` prints it): compare ``design`` with
  ``previous`` and skip work whose inputs did not change; assign to existing
  handles rather than re-creating nodes (creating a viser node costs ~1–2 ms);
  never block: long jobs (simulations, sampling) run on a thread of their own,
  keep only the latest request, and report back through their handles.
  ``session.analysis`` is ``studio.analysis.summary.analyse(design)``, computed
  once per redraw for all panels; read numbers from the library, never compute
  physics in a panel.
- ``session.reference`` is the design A the user pinned to compare with (Compare two
  designs), or ``None``; it is set with ``session.analysis`` before the panels update, and a
  pin, replacement or unpin redraws the page even when the design is unchanged. A panel
  that can show A draws it behind the design (grey outlines, series before the design's
  own) and keeps what it derived from A until ``session.reference`` changes, so a pinned A
  costs nothing per redraw (A was accepted earlier, so it is derivable).
- Optional ``derive(design)`` computes, without touching any handle, everything
  ``update`` will need for ``design`` (call the library's cached functions). The
  session calls it for every proposed design *before* accepting it: if it raises,
  the change is refused as a whole with a message naming the panel, and the page,
  "Download design" and undo keep the last good design. Keep it pure and fast.
- Optional ``apply_view(session, options)`` applies the lesson view options
  (:data:`studio.lessons.model.VIEW_OPTIONS`, a dict) the panel owns and ignores the rest;
  the Learn panel calls it on every panel when a lesson step sets ``view``.
- Optional ``close(session)`` is called when the tab disconnects (stop threads).

Session API for panels (:class:`studio.app.session_api.SessionAPI`, which
:class:`~studio.app.session.Session` implements): ``session.design`` (latest accepted
design, which may be newer than the ``design`` being drawn), ``session.edit(section, source=widget,
key=..., **changes)`` and ``session.propose(design_or_function, source=, key=)``
(validated at once; a refusal shows its message and keeps the previous design;
``source`` is the widget being edited, ``key`` merges a drag into one undo step),
``session.pin(design=None)`` / ``session.unpin()`` / ``session.swap()`` and
``session.add_pin_sync(fn)`` (``fn(pinned)`` after every pin change, for widgets that show
what is pinned), ``session.add_sync(fn)`` (``fn(design, skip)`` writes the design into the panel's
own design widgets after undo, reset, presets and uploads — do not do that in
``update``), ``session.debounce(key, fn, delay_s=0.3)`` (run ``fn`` once a drag has settled:
the place for expensive work that need not follow every slider step; every panel's calls run
one after another on the tab's one debounce thread),
``session.show_message(slot, text, kind="error"|"info"|"warning")`` /
``session.clear_message(slot)``, ``session.syncing_widgets()`` (context in which
widget assignments are not user edits), ``session.gui``, ``session.scene`` and
``session.client`` (viser's per-client handles).

Registering a panel is a one-line edit: append ``"module.path:ClassName"`` to
:data:`PANELS` (the class is instantiated with no arguments per session). The
order of :data:`PANELS` is the order of ``build`` and ``update`` calls.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from studio.app.session_api import SessionAPI
    from studio.design import Design


@runtime_checkable
class Panel(Protocol):
    """One part of a session's page; see the module docstring."""

    def build(self, session: SessionAPI) -> None:
        """Create this panel's widgets and scene nodes (once per browser tab)."""

    def update(self, session: SessionAPI, design: Design, previous: Design | None) -> None:
        """Show ``design`` (``previous`` is what was shown before, ``None`` at first)."""


PANELS: list[str] = [
    "studio.app.panels.readouts:ReadoutsPanel",
    "studio.app.panels.constraints:ConstraintsPanel",
    "studio.app.panels.efficiency:EfficiencyPanel",
    "studio.app.panels.propulsion:PropulsionPanel",
    "studio.app.panels.airframe:AirframePanel",
    "studio.app.panels.arm:ArmPanel",
    "studio.app.panels.manipulator:ManipulatorPanel",
    "studio.app.panels.simulate:SimulatePanel",
    "studio.app.panels.optimise:OptimisePanel",
    "studio.app.panels.learn:LearnPanel",
    "studio.app.panels.share:SharePanel",
    "studio.app.panels.demonstrator:DemonstratorPanel",
    "studio.app.presentation:PresentationPanel",
]
"""Registered panels as ``"module:Class"`` import strings, in build/update order."""


def load_panels(names: list[str] | None = None) -> list[type[Panel]]:
    """Import the panel classes named in ``names`` (default :data:`PANELS`)."""
    classes: list[type[Panel]] = []
    for entry in PANELS if names is None else names:
        module_name, _, class_name = entry.partition(":")
        if not class_name:
            raise ValueError(f"panel entry {entry!r}: expected 'module.path:ClassName'")
        classes.append(getattr(importlib.import_module(module_name), class_name))
    return classes
