"""Calls that wait until a drag has settled, on one thread per session.

:meth:`Debouncer.call` (``key``, ``fn``, ``delay_s``) runs ``fn()`` once no call with the
same ``key`` came for ``delay_s`` seconds; a newer call with the key replaces the pending
one. One long-lived daemon thread runs every due call in turn, so a call costs a lock and a
dictionary write — a ``threading.Timer`` per call started (and cancelled) an OS thread on
every redraw of a drag, about 1 ms of each redraw (issue 21's latency).

No viser here, so the timing is unit-tested directly.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable


class Debouncer:
    """Pending calls by key, each with the monotonic time it is due; one worker thread."""

    def __init__(self, *, name: str = "studio-debounce") -> None:
        self._name = name
        self._cond = threading.Condition()
        self._pending: dict[str, tuple[float, Callable[[], None]]] = {}
        self._thread: threading.Thread | None = None
        self._closed = False
        self._wake_at: float | None = None
        """When the sleeping worker wakes by itself (``None``: not asleep on a deadline)."""

    def call(self, key: str, fn: Callable[[], None], *, delay_s: float) -> None:
        """Run ``fn()`` ``delay_s`` seconds from now unless another call with ``key`` comes
        first (it then replaces this one). Ignored once :meth:`close` was called."""
        with self._cond:
            if self._closed:
                return
            due = time.monotonic() + max(0.0, float(delay_s))
            self._pending[key] = (due, fn)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=self._name, daemon=True)
                self._thread.start()
            elif self._wake_at is not None and self._wake_at <= due:
                return  # the worker wakes before this call is due anyway: leave it asleep
            self._cond.notify()

    def pending(self) -> list[str]:
        """The keys of the calls still waiting (for tests and diagnostics)."""
        with self._cond:
            return sorted(self._pending)

    def close(self, timeout: float = 2.0) -> None:
        """Drop every pending call and stop the thread (a call already running finishes)."""
        with self._cond:
            self._closed = True
            self._pending.clear()
            self._cond.notify()
            thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._closed:
                    now = time.monotonic()
                    due = [k for k, (at, _) in self._pending.items() if at <= now]
                    if due:
                        break
                    soonest = min((at for at, _ in self._pending.values()), default=None)
                    self._wake_at = soonest
                    self._cond.wait(None if soonest is None else max(soonest - now, 0.0))
                    self._wake_at = None
                if self._closed:
                    return
                key = min(due, key=lambda k: self._pending[k][0])
                _, fn = self._pending.pop(key)
            try:
                fn()
            except Exception:  # a failing call never stops the others
                traceback.print_exc()


__all__ = ["Debouncer"]
