"""Server-side probes of ``bench/bench_app_parts.py``: timestamps of each step of a redraw.

Monkeypatches viser's incoming-message dispatch, its outgoing queue and window loop, and the
session's steps (propose, derive, widget sync, render) and each panel's ``update`` — in this
process only; no file under ``studio/`` is changed. :func:`split_server` turns the events into
one record per form submit.
"""

from __future__ import annotations

import collections
import functools
import threading
import time
from typing import Any


class Probe:
    """Timestamps (perf_counter, s) of server-side events, by kind."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.events: list[tuple[float, str, Any]] = []
        self.on = False

    def add(self, kind: str, data: Any = None, t: float | None = None) -> None:
        if self.on:
            with self.lock:
                self.events.append((time.perf_counter() if t is None else t, kind, data))

    def clear(self) -> None:
        with self.lock:
            self.events.clear()


PROBE = Probe()
_OWNER = threading.local()
"""Which step is queueing messages on this thread (a panel's name, ``propose``, …)."""


def _describe(message: Any) -> tuple[str, int]:
    """``Type[.prop,…]`` and the encoded size (bytes) of an outgoing message."""
    import msgspec

    buffers: list[Any] = []
    size = len(msgspec.msgpack.encode(message.as_serializable_dict(buffers)))
    size += sum(b.nbytes for b in buffers)
    updates = getattr(message, "updates", None)
    name = type(message).__name__.removesuffix("Message")
    if isinstance(updates, dict):
        name += "." + ",".join(sorted(updates))
    return name, size


def _timed(cls: Any, name: str, kind: str) -> None:
    original = getattr(cls, name)

    @functools.wraps(original)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        before = getattr(_OWNER, "name", "other")
        _OWNER.name = "render (session)" if kind == "render" else kind
        try:
            return original(*args, **kwargs)
        finally:
            _OWNER.name = before
            PROBE.add(kind, time.perf_counter() - t, t)

    setattr(cls, name, wrapper)


def install_probes() -> None:
    """Wrap viser's incoming-message dispatch and window loop and the session's steps."""
    from viser.infra import _async_message_buffer as amb
    from viser.infra import _infra

    from studio.app import session as session_mod

    handle = _infra.WebsockMessageHandler._handle_incoming_message

    async def handle_incoming(self: Any, client_id: Any, message: Any) -> None:
        PROBE.add("recv", type(message).__name__)
        await handle(self, client_id, message)

    _infra.WebsockMessageHandler._handle_incoming_message = handle_incoming  # type: ignore

    queue = _infra.WebsockMessageHandler.queue_message

    def queue_message(self: Any, message: Any) -> None:
        if PROBE.on:
            name, size = _describe(message)
            PROBE.add("queue", (getattr(_OWNER, "name", "other"), name, size))
        queue(self, message)

    _infra.WebsockMessageHandler.queue_message = queue_message  # type: ignore

    loop = amb.AsyncMessageBuffer._window_loop

    async def window_loop(self: Any, *args: Any, **kwargs: Any) -> Any:
        gen = loop(self, *args, **kwargs)
        try:
            async for window in gen:
                PROBE.add("window", collections.Counter(type(m).__name__ for m in window))
                yield window
        finally:
            await gen.aclose()

    amb.AsyncMessageBuffer._window_loop = window_loop  # type: ignore

    S = session_mod.Session
    _timed(S, "propose", "propose")
    _timed(S, "derive", "derive")
    _timed(S, "sync_widgets", "sync")
    _timed(S, "_render", "render")
    if hasattr(S, "_refresh_messages"):  # (older sessions redrew their message box here)
        _timed(S, "_refresh_messages", "refresh_messages")
    from studio.app.panels import load_panels

    for cls in load_panels():
        _owned(cls)


def _owned(cls: Any) -> None:
    """Attribute the messages queued in ``cls.update`` to the panel."""
    original = cls.update

    @functools.wraps(original)
    def update(self: Any, *args: Any, **kwargs: Any) -> Any:
        before = getattr(_OWNER, "name", "other")
        _OWNER.name = cls.__name__
        try:
            return original(self, *args, **kwargs)
        finally:
            _OWNER.name = before

    cls.update = update


def split_server(events: list[tuple[float, str, Any]]) -> list[dict[str, Any]]:
    """One record per form submit: times (ms) from its arrival to each later step, and
    the windows sent until the next submit."""
    events = sorted(events, key=lambda e: e[0])
    submits = [i for i, e in enumerate(events) if e[1] == "recv"
               and e[2] == "GuiFormSubmitMessage"]
    # viser dispatches an incoming message through the server's and the connection's
    # handler: keep the first of each pair.
    submits = [i for k, i in enumerate(submits)
               if k == 0 or events[i][0] - events[submits[k - 1]][0] > 0.005]
    out = []
    for k, i in enumerate(submits):
        t_sub = events[i][0]
        end = submits[k + 1] if k + 1 < len(submits) else len(events)
        seg = events[i + 1:end]
        rec: dict[str, Any] = {"windows": 0, "messages": 0, "types": collections.Counter()}
        for t, kind, data in seg:
            if kind == "window":
                rec["windows"] += 1
                rec["messages"] += sum(data.values())
                rec["types"].update(data)
                rec["last_window_ms"] = 1000 * (t - t_sub)
                rec.setdefault("first_window_ms", 1000 * (t - t_sub))
            elif kind in ("propose", "derive", "sync", "render", "refresh_messages"):
                if kind not in rec:
                    rec[kind + "_start_ms"] = 1000 * (t - t_sub)
                    rec[kind] = 0.0
                rec[kind] += 1000 * data
                if kind == "render":
                    rec["render_end_ms"] = 1000 * (t + data - t_sub)
                if kind == "refresh_messages":
                    rec["refresh_count"] = rec.get("refresh_count", 0) + 1
        out.append(rec)
    return out
