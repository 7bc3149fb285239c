"""Form submits whose echo follows the redraw they cause (issue 21's latency).

When a typed field's form is submitted (Enter), viser hands a synchronous submit callback
to its thread pool and at once broadcasts the form's ``GuiFormSubmitMessage`` back to the
page (it clears the form's dirty mark). The page does not count that message as GUI-only
(:mod:`studio.app.viser_compat`, upstream note 8), so it renders a 3D frame for it — one
software-WebGL frame of the whole airframe, 15–30 ms — and the redraw the submit causes,
arriving a few milliseconds later, waits behind that frame.

viser *awaits* a coroutine submit callback before it broadcasts. So the studio's submit
callbacks are coroutines (:func:`after_redraw`): the commit runs on a worker thread (the
event loop is never blocked), then the callback waits until the redraw of the committed
design has been handed to the socket — at most :data:`SUBMIT_WAIT_S`, so a slow derive or
a refused commit never keeps the dirty mark for long — and only then returns. The page
receives the redraw first and the echo after it, and the dirty mark clears when the value
is on screen. Each incoming message is handled in its own task by viser, so the wait holds
back nothing else the page sends.

No viser here: the callback is handed to ``GuiFormHandle.on_submit``, which accepts
coroutines (public API).
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from studio.app.session_api import SessionAPI

SUBMIT_WAIT_S = 0.5
"""Longest wait (s) for a submit's redraw before the form's echo is let go."""


def after_redraw(session: SessionAPI, commit: Callable[[Any], object], *,
                 wait_s: float = SUBMIT_WAIT_S) -> Callable[[Any], Awaitable[None]]:
    """A coroutine submit callback: ``commit(event)`` (guarded like every widget callback:
    errors shown, skipped while widgets sync) on a worker thread, then a wait of at most
    ``wait_s`` for the session's latest design to be on screen."""
    guarded = session.guarded(commit)

    def commit_then_wait(event: Any) -> None:
        guarded(event)
        session.state.wait_shown(timeout=wait_s)

    async def submit(event: Any) -> None:
        await asyncio.get_running_loop().run_in_executor(None, commit_then_wait, event)

    return submit


__all__ = ["SUBMIT_WAIT_S", "after_redraw"]
