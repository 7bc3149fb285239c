"""A session's design state: the accepted design, undo, and coalesced rendering.

No viser here, so the logic is unit-tested without a browser.

- :meth:`DesignState.propose` validates a new design *immediately* (a refused
  edit raises :class:`~studio.design.DesignError` and changes nothing), then
  runs the ``accept`` check (the session derives everything its panels will
  draw; a design that cannot be derived is refused the same way) and only then
  makes it the accepted design; drawing happens later on the worker thread.
  So the page, the downloaded design and undo never hold a design the redraw
  cannot handle.
- The worker renders the *latest* accepted design whenever it differs from the
  one on screen. While a render runs, further edits only replace the pending
  slot, so during a fast slider drag the stale intermediate designs are dropped
  and the last one is always shown.
- A *reference* design A can be pinned beside the accepted design B (:meth:`pin`):
  it is drawn with B (the render callback reads :attr:`rendering_reference`), and it is
  not part of the undo history, so undo and redo change B and leave A pinned.
- Undo restores the accepted design before the last change, redo takes an undone
  change again (a new change clears what could be redone). Consecutive edits of
  the same control within ``merge_window_s`` (a slider drag, keys typed into the
  slider's own number box) count as one change; typed fields commit whole values
  and never merge (:mod:`studio.app.entries`).
- An edit made with a control (a ``key`` is given) renames the design when it
  still carries the name it was loaded with: ``prototype`` becomes
  ``prototype-edited`` (:func:`edited_name`), so the status line, the simulation
  verdict and every export name say it is no longer the preset. Editing back to
  exactly the start design gives back its name; loads, uploads and reset keep the
  loaded name.
"""

from __future__ import annotations

import dataclasses
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from studio.design import Design
from studio.design.limits import NAME_MAX_CHARS

EDITED_SUFFIX = "-edited"
"""Appended to the name of a loaded design once a control has changed it."""


def edited_name(name: str) -> str:
    """``name`` marked as edited (``prototype`` → ``prototype-edited``), at most
    :data:`~studio.design.limits.NAME_MAX_CHARS` characters (the base is cut to fit);
    a name already marked is returned unchanged."""
    if name.endswith(EDITED_SUFFIX):
        return name
    base = name[:NAME_MAX_CHARS - len(EDITED_SUFFIX)].rstrip(" ")
    return base + EDITED_SUFFIX


def name_after_edit(new: Design, current: Design, initial: Design) -> Design:
    """``new`` (made from ``current`` by a control) with the name it should carry: the
    start design's name when ``new`` is the start design again, else an edited name when
    the control left the name alone."""
    if new.name != current.name:  # the edit named the design itself
        return new
    if new.name != initial.name and dataclasses.replace(new, name=initial.name) == initial:
        return dataclasses.replace(new, name=initial.name)
    if new == initial:
        return new
    renamed = edited_name(new.name)
    return new if renamed == new.name else dataclasses.replace(new, name=renamed)

Render = Callable[[Design, Design | None], None]
"""``render(design, previous)``: show ``design`` (``previous`` = what was shown)."""
Accept = Callable[[Design], None]
"""``accept(design)``: raise :class:`~studio.design.DesignError` to refuse ``design``."""


@dataclass(frozen=True)
class RenderRecord:
    """Timing of one render (for the benchmark and the status line)."""

    seq: int
    """Sequence number of the rendered design (1 = the initial design)."""
    seconds: float
    """Wall time of the whole render (derivation + every panel + flush), s."""
    finished: float = 0.0
    """``time.time()`` when the render ended (s since the epoch)."""


class DesignState:
    """The accepted design of one session, its undo stack and its render worker."""

    def __init__(
        self,
        design: Design,
        *,
        render: Render,
        on_error: Callable[[BaseException], None] | None = None,
        accept: Accept | None = None,
        merge_window_s: float = 0.8,
        undo_limit: int = 200,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.initial: Design = design
        """The design the session started with (target of :meth:`reset`)."""
        self._design = design
        self._seq = 1
        self._shown: Design | None = None
        self._shown_seq = 0
        self._rendering_seq = 0
        self._render = render
        self._on_error = on_error
        self._accept = accept
        self._merge_window_s = merge_window_s
        self._clock = clock
        self._undo: deque[Design] = deque(maxlen=undo_limit)
        self._redo: deque[Design] = deque(maxlen=undo_limit)
        self._reference: Design | None = None
        self._shown_reference: Design | None = None
        self._rendering_reference: Design | None = None
        self._last_key: str | None = None
        self._last_time = -float("inf")
        self._cond = threading.Condition()
        self._closed = False
        self._rendering = False
        self._thread: threading.Thread | None = None
        self.records: deque[RenderRecord] = deque(maxlen=2000)
        """Recent renders, oldest first."""
        self.renders = 0
        """Number of renders done."""

    # -- reading -------------------------------------------------------------------------

    @property
    def design(self) -> Design:
        """The latest accepted design (what the controls show)."""
        with self._cond:
            return self._design

    @property
    def seq(self) -> int:
        """Sequence number of the latest accepted design (increments on every change)."""
        with self._cond:
            return self._seq

    @property
    def shown(self) -> Design | None:
        """The design on screen (``None`` before the first render)."""
        with self._cond:
            return self._shown

    @property
    def shown_seq(self) -> int:
        """Sequence number of the design on screen."""
        with self._cond:
            return self._shown_seq

    @property
    def rendering_seq(self) -> int:
        """Sequence number of the design being rendered (or last rendered)."""
        with self._cond:
            return self._rendering_seq

    @property
    def can_undo(self) -> bool:
        """True when there is a change to undo."""
        with self._cond:
            return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """True when there is an undone change to take again."""
        with self._cond:
            return bool(self._redo)

    @property
    def reference(self) -> Design | None:
        """The pinned reference design A (``None``: nothing pinned)."""
        with self._cond:
            return self._reference

    @property
    def rendering_reference(self) -> Design | None:
        """The reference being drawn with the design being rendered (read it inside the
        render callback: it belongs to the same snapshot as the design)."""
        with self._cond:
            return self._rendering_reference

    @property
    def shown_reference(self) -> Design | None:
        """The reference on screen."""
        with self._cond:
            return self._shown_reference

    # -- changing ------------------------------------------------------------------------

    def propose(
        self, change: Design | Callable[[Design], Design], *, key: str | None = None
    ) -> bool:
        """Accept ``change`` (a design, or a function of the current one).

        Returns ``False`` when the result equals the current design. A
        :class:`~studio.design.DesignError` raised while building it, or by the
        ``accept`` check, propagates and leaves everything unchanged (design,
        undo stack, what is drawn). ``key`` names the control for undo merging; a
        change with a ``key`` is a control edit and renames the design
        (:func:`name_after_edit`).
        """
        with self._cond:
            current = self._design
            new = change(current) if callable(change) else change
            if key is not None and new != current:
                new = name_after_edit(new, current, self.initial)
            if new == current:
                return False
            if self._accept is not None:
                self._accept(new)
            now = self._clock()
            merge = (
                key is not None
                and key == self._last_key
                and now - self._last_time <= self._merge_window_s
                and bool(self._undo)
            )
            if not merge:
                self._undo.append(current)
            self._redo.clear()
            self._last_key = key
            self._last_time = now
            self._set(new)
            return True

    def undo(self) -> Design | None:
        """Go back to the design before the last change; ``None`` if there is none."""
        with self._cond:
            if not self._undo:
                return None
            previous = self._undo.pop()
            self._redo.append(self._design)
            self._last_key = None
            self._set(previous)
            return previous

    def redo(self) -> Design | None:
        """Take the last undone change again; ``None`` if there is none."""
        with self._cond:
            if not self._redo:
                return None
            again = self._redo.pop()
            self._undo.append(self._design)
            self._last_key = None
            self._set(again)
            return again

    def pin(self, reference: Design | None) -> bool:
        """Pin ``reference`` as design A (``None`` unpins); ``False`` when unchanged. Not an
        undoable change: undo and redo keep the pin."""
        with self._cond:
            if reference == self._reference:
                return False
            self._reference = reference
            self._seq += 1
            self._cond.notify_all()
            return True

    def reset(self) -> bool:
        """Return to :attr:`initial` (an undoable change)."""
        accepted = self.propose(self.initial, key=None)
        with self._cond:
            self._last_key = None
        return accepted

    def _set(self, design: Design) -> None:
        # Caller holds the lock.
        self._design = design
        self._seq += 1
        self._cond.notify_all()

    # -- worker --------------------------------------------------------------------------

    def start(self) -> None:
        """Start the render worker (renders the current design at once)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="studio-render", daemon=True)
            self._thread.start()

    def close(self, timeout: float = 2.0) -> None:
        """Stop the worker (the current render finishes first)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout)

    def wait_shown(self, seq: int | None = None, timeout: float = 10.0) -> bool:
        """Block until the design with sequence ``seq`` (default: latest) is on screen."""
        deadline = time.monotonic() + timeout
        with self._cond:
            target = self._seq if seq is None else seq
            while self._shown_seq < target or self._rendering:
                left = deadline - time.monotonic()
                if left <= 0 or self._closed:
                    return self._shown_seq >= target
                self._cond.wait(left)
            return True

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._closed and self._shown_seq == self._seq:
                    self._cond.wait()
                if self._closed:
                    return
                design, seq, previous = self._design, self._seq, self._shown
                reference = self._reference
                self._rendering = True
                self._rendering_seq = seq
                self._rendering_reference = reference
            started = time.perf_counter()
            try:
                if design != previous or reference != self._shown_reference:
                    self._render(design, previous)
            except BaseException as exc:  # never let a render kill the worker
                if self._on_error is not None:
                    try:
                        self._on_error(exc)
                    except Exception:
                        traceback.print_exc()
                else:
                    traceback.print_exc()
            elapsed = time.perf_counter() - started
            with self._cond:
                self._shown, self._shown_seq = design, seq
                self._shown_reference = reference
                self._rendering = False
                self.renders += 1
                self.records.append(RenderRecord(seq=seq, seconds=elapsed, finished=time.time()))
                self._cond.notify_all()
