"""Panels of the browser studio: the plug-in interface other engineers extend.

A panel is one part of a session's page (GUI widgets in a tab and/or nodes in
the 3D scene). Every browser tab gets its own :class:`~studio.app.session.Session`
and therefore its own instance of every panel.

The interface (exact)::

    class Panel(Protocol):
        def build(self, session: Session) -> None: ...
        def update(self, session: Session, design: Design, previous: Design | None) -> None: ...

- ``build(session)`` is called once, when the browser tab connects, before the
  first ``update``. Create widgets inside ``with session.tab("Label"):`` (a tab
  of the left-hand analysis panel, created on first use; pass ``order=`` to
  place it) and scene nodes under a name prefix of your own
  (``session.scene.add_*("/mypanel/...")``). Wrap every widget callback with
  ``session.guarded(...)`` so an exception is shown in the page instead of
  being lost (the server never dies from client input).
- ``update(session, design, previous)`` is called on the session's worker
  thread after every accepted design change (``previous`` is ``None`` on the
  first call), inside one ``client.atomic()`` batch together with every other
  panel. It must be fast (it runs while a slider is dragged: the whole page
  has ~30 ms at n = 6): compare ``design`` with ``previous`` and skip work whose
  inputs did not change; assign to existing handles rather than re-creating
  nodes; never block (long jobs such as simulations run on a thread of their
  own and report back through their handles). ``session.analysis`` holds the
  analysis bundle of ``design`` (``studio.analysis.summary.analyse`` when
  available, computed once per update for all panels); read numbers from the
  library, never compute physics in a panel.
- Optional ``close(session)`` is called when the tab disconnects (stop threads).
- To change the design from a panel (e.g. arm joint sliders), call
  ``session.edit(section, **changes)``; a refused change shows its message and
  keeps the previous design. ``session.design`` is the latest accepted design.

Registering a panel is a one-line edit: append ``"module.path:ClassName"`` to
:data:`PANELS` (the class is instantiated with no arguments per session). The
order of :data:`PANELS` is the order of ``build`` and ``update`` calls.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from studio.app.session import Session
    from studio.design import Design


@runtime_checkable
class Panel(Protocol):
    """One part of a session's page; see the module docstring."""

    def build(self, session: Session) -> None:
        """Create this panel's widgets and scene nodes (once per browser tab)."""

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        """Show ``design`` (``previous`` is what was shown before, ``None`` at first)."""


PANELS: list[str] = [
    "studio.app.panels.readouts:ReadoutsPanel",
    "studio.app.panels.constraints:ConstraintsPanel",
    "studio.app.panels.efficiency:EfficiencyPanel",
    "studio.app.panels.airframe:AirframePanel",
    "studio.app.panels.arm:ArmPanel",
    "studio.app.panels.manipulator:ManipulatorPanel",
    "studio.app.panels.simulate:SimulatePanel",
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
