"""The browser studio (viser): live design, 3D airframe and arm, constraints, efficiency.

Only this package imports viser. Start it with ``studio serve [DESIGN]`` or
:func:`studio.app.server.serve`. Structure:

- :mod:`studio.app.server` — the viser server; a :class:`~studio.app.session.Session`
  per browser tab (own design, undo, GUI, scene), dropped on disconnect.
- :mod:`studio.app.state` — accepted design, undo, coalesced rendering (no viser).
- :mod:`studio.app.controls` — the design controls.
- :mod:`studio.app.panels` — the panel interface and the registered panels.
- :mod:`studio.app.uploads` — the design upload, size-limited before parsing.
- :mod:`studio.app.access` — the access token of a studio served beyond loopback.
"""

from __future__ import annotations

__all__ = ["serve"]


def serve(*args: object, **kwargs: object) -> None:
    """See :func:`studio.app.server.serve` (imported lazily: viser is heavy)."""
    from studio.app.server import serve as _serve

    _serve(*args, **kwargs)  # type: ignore[arg-type]
