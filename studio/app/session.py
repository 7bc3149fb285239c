"""One browser tab = one :class:`Session`: its own design, undo stack, GUI and scene.

A session is created in ``on_client_connect`` and closed on disconnect, so two
people designing at once never see each other's changes and a closed tab frees
its state. Design edits go through :meth:`Session.edit` / :meth:`Session.propose`
(validated at once, then derived for every panel — :meth:`Session.derive`; a
refusal is shown and the previous design stays everywhere: page, download, undo),
and the page is redrawn by the session's worker thread (:mod:`studio.app.state`),
which coalesces fast slider drags and batches each redraw in ``client.atomic()``.

Message slots at the top of the design panel: ``refusal`` (why a change was
refused, or what was loaded), ``error`` (an unexpected failure of a control),
``render`` (a failed redraw), ``export``, ``upload`` and ``panel:<Name>``
(:class:`studio.app.messages.MessageBox`). The
``error`` and ``render`` slots are cleared by the next successful change, load
or redraw.
"""

from __future__ import annotations

import contextlib
import functools
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import viser

from studio.app import analysis as app_analysis
from studio.app.controls import Controls
from studio.app.debounce import Debouncer
from studio.app.links import PageAddress, TabStart
from studio.app.messages import (
    EXCEPTION_TEXT_CHARS,
    MESSAGE_LINE_CHARS,
    TAB_STRIP_CSS,
    TRANSIENT_SLOTS,
    MessageBox,
    compact_html,
    compact_text,
    describe_exception,
    message_box_html,
    message_html,
    refusal_html,
    short_text,
    status_html,
)
from studio.app.page import (
    ANALYSIS_PANEL_WIDTH_PX,
    CAMERA_LOOK_AT,
    CAMERA_POSITION,
    CONTROL_PANEL_WIDTH_PX,
    add_analysis_panel,
    frame_page,
)
from studio.app.panels import Panel, load_panels
from studio.app.state import DesignState
from studio.design import Design, DesignError, Problem, with_changes

__all__ = [
    "ANALYSIS_PANEL_WIDTH_PX",
    "CAMERA_LOOK_AT",
    "CAMERA_POSITION",
    "CONTROL_PANEL_WIDTH_PX",
    "EXCEPTION_TEXT_CHARS",
    "MESSAGE_LINE_CHARS",
    "TAB_STRIP_CSS",
    "TRANSIENT_SLOTS",
    "RedrawRefused",
    "Session",
    "compact_html",
    "compact_text",
    "describe_exception",
    "short_text",
]

F = TypeVar("F", bound=Callable[..., Any])


class RedrawRefused(DesignError):
    """A valid design some panel cannot derive (the change is refused as a whole)."""


class Session:
    """State and page of one connected browser tab."""

    def __init__(
        self,
        client: viser.ClientHandle,
        design: Design,
        *,
        panels: list[type[Panel]] | None = None,
        merge_window_s: float = 0.8,
        start: TabStart | None = None,
    ) -> None:
        self.client = client
        """The viser client handle of this tab."""
        self.gui = client.gui
        """Shortcut for ``client.gui`` (per-client widgets)."""
        self.scene = client.scene
        """Shortcut for ``client.scene`` (per-client scene nodes)."""
        self.analysis: Any = None
        """Analysis bundle of the design being drawn (set before panels update)."""
        self.start = start if start is not None else TabStart(PageAddress(""))
        """What the tab opened with: the page's address and the link's design and lesson step
        (:mod:`studio.app.links`; ``design`` is the session's start design)."""
        self.reference: Design | None = None
        """The pinned design A drawn with the design being drawn (set before panels update;
        ``None``: nothing pinned). Panels draw it as an outline behind the design and keep
        what they derived from it until it changes (it is computed once per pin)."""
        self._local = threading.local()
        self._lock = threading.RLock()
        self._box = MessageBox()
        self._closed = False
        self.state = DesignState(
            design, render=self._render, on_error=self._render_failed, accept=self.derive,
            merge_window_s=merge_window_s,
        )
        """Accepted design, undo stack and render worker."""
        self._tabs: dict[str, viser.GuiTabHandle] = {}
        self._syncs: list[Callable[[Design, object], None]] = []
        self._pin_syncs: list[Callable[[Design | None], None]] = []
        self._debouncer = Debouncer()
        """Calls waiting until a drag has settled (:meth:`debounce`), on one thread."""
        self.panels: list[Panel] = []
        """Panel instances of this session, in update order."""
        self.timings: deque[dict[str, float]] = deque(maxlen=500)
        """Per-redraw seconds spent in the analysis, in each panel and in total."""
        self._build(load_panels() if panels is None else panels)
        self.state.start()

    # -- public API for panels -----------------------------------------------------------

    @property
    def design(self) -> Design:
        """The latest accepted design."""
        return self.state.design

    def edit(self, section: str | None, *, source: object = None, key: str | None = None,
             **changes: object) -> bool:
        """Apply ``changes`` to ``section`` of the design; ``False`` if refused or unchanged."""
        key = key or f"{section}.{'/'.join(sorted(changes))}"
        return self.propose(lambda d: with_changes(d, section, **changes), source=source, key=key)

    def propose(self, change: Design | Callable[[Design], Design], *, source: object = None,
                key: str | None = None, info: str | None = None,
                on_refusal: Callable[[DesignError], None] | None = None) -> bool:
        """Make ``change`` the design (validated and derived); sync the controls except
        ``source``.

        A :class:`DesignError` (also a design the panels cannot derive) is shown in the
        page (by ``on_refusal(exc)`` when given) and the previous design stays.
        ``info`` is shown when the change is not refused (e.g. "Loaded …"). Returns
        ``True`` only for an accepted change.
        """
        with self._lock:
            try:
                accepted = self.state.propose(change, key=key)
            except DesignError as exc:
                (on_refusal or self.show_refusal)(exc)
                return False
            self._succeeded()
            if info is None:
                self.clear_message("refusal")
            else:
                self.show_message("refusal", info, kind="info")
            if accepted:
                self.sync_widgets(self.state.design, skip=source)
            return accepted

    def derive(self, design: Design) -> None:
        """Derive everything the page will draw for ``design`` — the analysis bundle and
        each panel's ``derive(design)`` — without touching the page.

        Raises :class:`RedrawRefused` naming each part that failed, so a design the
        redraw cannot handle is refused before it becomes the session's design.
        """
        failures: list[Problem] = []
        try:
            app_analysis.analyse(design)
        except Exception as exc:
            failures.append(self._redraw_problem("analysis", exc))
        else:
            for panel in list(self.panels):
                deriver = getattr(panel, "derive", None)
                if deriver is None:
                    continue
                try:
                    deriver(design)
                except Exception as exc:
                    failures.append(self._redraw_problem(type(panel).__name__, exc))
        if failures:
            raise RedrawRefused(failures)

    @staticmethod
    def _redraw_problem(part: str, exc: BaseException) -> Problem:
        if not isinstance(exc, DesignError):
            traceback.print_exc()
        return Problem(f"redraw ({part})", short_text(str(exc), 80) or type(exc).__name__,
                       f"the studio cannot draw this design ({type(exc).__name__} in "
                       f"{part}); change the values back into a drawable range")

    def undo(self) -> bool:
        """Undo the last change; ``False`` if there was none. The pinned design stays."""
        return self._step(self.state.undo, "Nothing to undo.")

    def redo(self) -> bool:
        """Take the last undone change again; ``False`` if there was none."""
        return self._step(self.state.redo, "Nothing to redo.")

    def _step(self, step: Callable[[], Design | None], nothing: str) -> bool:
        with self._lock:
            design = step()
            if design is None:
                self.show_message("refusal", nothing, kind="info")
                return False
            self._succeeded()
            self.clear_message("refusal")
            self.sync_widgets(design)
            return True

    # -- comparing with a pinned design A --------------------------------------------------

    @property
    def pinned(self) -> Design | None:
        """The pinned design A (latest; :attr:`reference` is the one being drawn)."""
        return self.state.reference

    def pin(self, design: Design | None = None) -> bool:
        """Pin ``design`` (default: the current design) as A, the reference the page draws
        behind the design being edited (B). Not an undoable change; ``False`` if unchanged."""
        with self._lock:
            changed = self.state.pin(self.state.design if design is None else design)
            self._pin_changed()
            return changed

    def unpin(self) -> bool:
        """Stop comparing (A is dropped); ``False`` when nothing was pinned."""
        with self._lock:
            changed = self.state.pin(None)
            self._pin_changed()
            return changed

    def swap(self) -> bool:
        """Make A the design being edited (one undoable change) and pin the design that was
        being edited as A; ``False`` (and nothing changes) when nothing is pinned or the
        change is refused."""
        with self._lock:
            a, b = self.state.reference, self.state.design
            if a is None:
                self.show_message("refusal", "Nothing is pinned: pin a design as A first.",
                                  kind="info")
                return False
            if a == b:
                return False
            if not self.propose(a, key=None, info=f"Swapped: editing “{a.name}”, "
                                f"“{b.name}” pinned as A."):
                return False
            self.state.pin(b)
            self._pin_changed()
            return True

    def _pin_changed(self) -> None:
        for sync in self._pin_syncs:
            try:
                sync(self.state.reference)
            except Exception:
                traceback.print_exc()

    def add_pin_sync(self, sync: Callable[[Design | None], None]) -> None:
        """Register ``sync(pinned)``, called right after A is pinned, replaced or unpinned
        (for widgets that show what is pinned; the drawing itself happens in ``update``)."""
        self._pin_syncs.append(sync)

    def reset(self) -> bool:
        """Return to the design the session started with (undoable)."""
        with self._lock:
            try:
                accepted = self.state.reset()
            except DesignError as exc:
                self.show_refusal(exc)
                return False
            self._succeeded()
            self.clear_message("refusal")
            if accepted:
                self.sync_widgets(self.state.design)
            return accepted

    def debounce(self, key: str, fn: Callable[[], None], *, delay_s: float = 0.3) -> None:
        """Run ``fn()`` once no call with the same ``key`` came for ``delay_s`` seconds.

        For expensive work that should wait until a slider drag settles (sampling a
        workspace, re-planning a trajectory); ``fn`` runs on the session's one debounce thread
        (:class:`studio.app.debounce.Debouncer`), guarded.
        """
        if not self._closed:
            self._debouncer.call(key, self.guarded(fn), delay_s=delay_s)

    def add_sync(self, sync: Callable[[Design, object], None]) -> None:
        """Register ``sync(design, skip)``: write ``design`` into a panel's own design widgets
        (all but ``skip``, the widget being edited). Called right after every accepted
        change, undo, reset, preset or upload — not from ``update``, which may run on a
        slightly older design while a slider is being dragged."""
        self._syncs.append(sync)

    def sync_widgets(self, design: Design, *, skip: object = None) -> None:
        """Show ``design`` in the controls and every registered panel widget."""
        with self.syncing_widgets():
            self.controls.sync(design, skip=skip)
            for sync in self._syncs:
                try:
                    sync(design, skip)
                except Exception:
                    traceback.print_exc()

    def guarded(self, fn: F) -> F:
        """Wrap a widget callback: skipped while the session syncs widgets; errors shown."""

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if self.syncing or self._closed:
                return None
            try:
                return fn(*args, **kwargs)
            except DesignError as exc:
                self.show_refusal(exc)
            except Exception as exc:  # never let client input kill the server
                traceback.print_exc()
                self.show_message("error", describe_exception(exc), kind="error")
            return None

        return wrapper  # type: ignore[return-value]

    @property
    def syncing(self) -> bool:
        """True on the thread that is setting widget values from the design."""
        return bool(getattr(self._local, "syncing", False))

    @contextlib.contextmanager
    def syncing_widgets(self) -> Iterator[None]:
        """Context in which widget value assignments do not count as user edits."""
        before = self.syncing
        self._local.syncing = True
        try:
            yield
        finally:
            self._local.syncing = before

    @contextlib.contextmanager
    def tab(self, label: str) -> Iterator[viser.GuiTabHandle]:
        """Context adding widgets to tab ``label`` of the analysis panel (created on first use)."""
        with self._lock:
            handle = self._tabs.get(label)
            if handle is None:
                handle = self._analysis_panel.add_tab(label)
                self._tabs[label] = handle
        with handle:
            yield handle

    def show_refusal(self, exc: DesignError, *, title: str = "Change refused",
                     outcome: str = "the design is unchanged") -> None:
        """Show why a change was refused (each problem: field, value, what is allowed).

        ``outcome`` says what the design is now (a field's refusal names the value the
        field keeps). Values are rendered by :func:`studio.design.render.render_value`
        (through :class:`~studio.design.Problem`), never as Python reprs
        (:func:`studio.app.messages.refusal_html`).
        """
        self.show_message("refusal", refusal_html(exc, title=title, outcome=outcome),
                          kind="error", raw=True)

    def show_message(self, slot: str, text: str, *, kind: str = "error", raw: bool = False,
                     seq: int | None = None) -> None:
        """Show ``text`` in the message box at the top of the design panel (``seq``: the
        design sequence number the message is about, default the latest; a redraw of a
        later design clears ``error`` and ``render`` messages)."""
        body = text if raw else compact_text(text)
        self._box.show(slot, message_html(slot, body, kind=kind),
                       seq=self.state.seq if seq is None else seq)

    def clear_message(self, slot: str) -> None:
        """Remove the message in ``slot`` if there is one."""
        self._box.clear(slot)

    def message(self, slot: str) -> str | None:
        """The HTML shown in ``slot`` (``None`` when the slot is empty)."""
        return self._box.get(slot)

    def _succeeded(self, *, rendered_seq: int | None = None) -> None:
        """A change, load or redraw succeeded: clear the ``error`` and ``render`` slots
        (after a redraw only messages older than the design drawn)."""
        self._box.clear_older(TRANSIENT_SLOTS, rendered_seq)

    def close(self) -> None:
        """Stop the worker and the panels (the tab has gone) and release what the session
        holds: panels, widget syncs, the analysis bundle, upload bytes and the handlers it
        registered on the connection, so nothing of the tab outlives it."""
        self._closed = self._box.closed = True
        self._debouncer.close()
        self.state.close()
        for panel in self.panels:
            closer = getattr(panel, "close", None)
            if closer is not None:
                try:
                    closer(self)
                except Exception:
                    traceback.print_exc()
        controls = getattr(self, "controls", None)
        guard = getattr(controls, "upload_guard", None)
        if guard is not None:
            guard.release()
            guard.close()
        self.panels = []
        self._syncs.clear()
        self._pin_syncs.clear()
        self.analysis = None
        self.reference = None
        self.timings.clear()

    # -- internals -----------------------------------------------------------------------

    def _build(self, panel_classes: list[type[Panel]]) -> None:
        gui = self.gui
        frame_page(self.client)
        self._message_box = gui.add_html(message_box_html(""))
        self._box.bind(self._message_box, self.client.flush)
        self.controls = Controls(self)
        self.controls.build()
        self._status = gui.add_html(status_html(self.state.design, 0, None, None))
        self._analysis_panel = add_analysis_panel(gui)
        for cls in panel_classes:
            panel = cls()
            try:
                panel.build(self)
            except Exception as exc:
                traceback.print_exc()
                self.show_message(f"panel:{cls.__name__}",
                                  f"{cls.__name__} could not be built: {exc}", kind="error")
                continue
            self.panels.append(panel)
        for panel in self.panels:  # a link's lesson step, before anything is drawn
            opener = getattr(panel, "begin", None)
            if opener is not None:
                try:
                    opener(self)
                except Exception:
                    traceback.print_exc()
        if self.start.refused is not None:
            self.show_refusal(self.start.refused, title=f"This {self.start.what} was not opened",
                              outcome=f"the studio opened “{self.state.design.name}” instead")

    def _render(self, design: Design, previous: Design | None) -> None:
        if self._closed:
            return
        t0 = time.perf_counter()
        self.analysis = app_analysis.analyse(design)
        self.reference = self.state.rendering_reference
        timings: dict[str, float] = {"analysis": time.perf_counter() - t0}
        failed: list[str] = []
        with self.client.atomic():
            for panel in self.panels:
                if self._closed:  # the tab went away mid-redraw: stop drawing into it
                    return
                t1 = time.perf_counter()
                try:
                    panel.update(self, design, previous)
                    timings[type(panel).__name__] = time.perf_counter() - t1
                except Exception as exc:
                    traceback.print_exc()
                    name = type(panel).__name__
                    failed.append(name)
                    self.show_message(f"panel:{name}", f"{name} failed: {exc}", kind="error")
            for panel in self.panels:
                name = type(panel).__name__
                if name not in failed and self._box.get(f"panel:{name}") is not None:
                    self.clear_message(f"panel:{name}")
            last = self.state.records[-1].seconds if self.state.records else None
            seq = self.state.rendering_seq
            self._status.content = status_html(design, seq, last, self.reference)
            self._succeeded(rendered_seq=seq)
        self.client.flush()
        timings["total"] = time.perf_counter() - t0
        self.timings.append(timings)

    def _render_failed(self, exc: BaseException) -> None:
        self.show_message("render", f"Redraw failed: {describe_exception(exc)}", kind="error",
                          seq=self.state.rendering_seq)

