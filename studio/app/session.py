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
``render`` (a failed redraw), ``export``, ``upload`` and ``panel:<Name>``. The
``error`` and ``render`` slots are cleared by the next successful change, load
or redraw.
"""

from __future__ import annotations

import contextlib
import functools
import html
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import viser

from studio.app import analysis as app_analysis
from studio.app.controls import Controls
from studio.app.panels import Panel, load_panels
from studio.app.state import DesignState
from studio.design import Design, DesignError, Problem, with_changes

F = TypeVar("F", bound=Callable[..., Any])

ANALYSIS_PANEL_WIDTH_PX = 420
"""Width of the left-hand analysis panel."""
CONTROL_PANEL_WIDTH_PX = 310
"""Width of the right-hand design controls."""
CAMERA_POSITION = (-1.45, -0.86, 0.86)
"""Initial camera position (m, FLU world = body frame): behind, right and above, so the
airframe's right is on the right of the screen."""
CAMERA_LOOK_AT = (0.15, 0.0, 0.2)
"""Initial camera target (m)."""
TRANSIENT_SLOTS = ("error", "render")
"""Message slots cleared by the next successful change, load or redraw."""
EXCEPTION_TEXT_CHARS = 160
"""At most this many characters of an exception's text are shown in the page."""
MESSAGE_LINE_CHARS = 140
"""A plain message longer than this (or of several lines) shows its first line and keeps the
rest in a closed ``<details>``, so a long message does not push the controls down."""
TAB_STRIP_CSS = (
    "[role='tablist']{flex-wrap:nowrap!important;overflow-x:auto!important;"
    "overflow-y:hidden!important;scrollbar-width:thin}"
    "[role='tablist']>[role='tab']{flex-shrink:0;padding:0.55em 0.5em!important}")
"""Style of every tab strip: one row (the analysis panel's nine tabs scroll sideways when
they do not fit) instead of wrapping onto a second row."""


def short_text(text: str, limit: int = EXCEPTION_TEXT_CHARS) -> str:
    """``text`` cut to ``limit`` characters (with an ellipsis), on one line."""
    flat = " ".join(text.split())
    return flat if len(flat) <= limit else flat[:limit - 1] + "…"


def compact_html(head: str, rest: str, *, more: str = "more") -> str:
    """``head`` (HTML) always shown, ``rest`` (HTML) in a closed ``<details>`` labelled
    ``more``."""
    return (f"{head}<details class='studio-more'><summary style='cursor:pointer'>"
            f"{html.escape(more)}</summary>{rest}</details>")


def compact_text(text: str, *, limit: int = MESSAGE_LINE_CHARS) -> str:
    """Plain ``text`` as HTML: its first line (cut at ``limit`` characters) in view, the
    remainder in a closed ``<details>`` (nothing is dropped)."""
    first, _, remainder = text.strip().partition("\n")
    if len(first) > limit:
        cut = first.rfind(" ", 0, limit)
        cut = cut if cut > limit // 2 else limit
        first, remainder = first[:cut], (first[cut:].lstrip() + "\n" + remainder).strip()
    if not remainder.strip():
        return html.escape(first)
    rest = html.escape(remainder.strip()).replace("\n", "<br>")
    return compact_html(html.escape(first) + " …", f"<div>{rest}</div>", more="details")


def _message_box_html(content: str) -> str:
    return f"<style>{TAB_STRIP_CSS}</style><div id='studio-messages'>{content}</div>"


def describe_exception(exc: BaseException) -> str:
    """``TypeName: message`` of ``exc``, shortened for the page."""
    return short_text(f"{type(exc).__name__}: {exc}")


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
    ) -> None:
        self.client = client
        """The viser client handle of this tab."""
        self.gui = client.gui
        """Shortcut for ``client.gui`` (per-client widgets)."""
        self.scene = client.scene
        """Shortcut for ``client.scene`` (per-client scene nodes)."""
        self.analysis: Any = None
        """Analysis bundle of the design being drawn (set before panels update)."""
        self.reference: Design | None = None
        """The pinned design A drawn with the design being drawn (set before panels update;
        ``None``: nothing pinned). Panels draw it as an outline behind the design and keep
        what they derived from it until it changes (it is computed once per pin)."""
        self._local = threading.local()
        self._lock = threading.RLock()
        self._messages: dict[str, str] = {}
        self._message_seq: dict[str, int] = {}
        self._messages_lock = threading.RLock()
        self._closed = False
        self.state = DesignState(
            design, render=self._render, on_error=self._render_failed, accept=self.derive,
            merge_window_s=merge_window_s,
        )
        """Accepted design, undo stack and render worker."""
        self._tabs: dict[str, viser.GuiTabHandle] = {}
        self._syncs: list[Callable[[Design, object], None]] = []
        self._pin_syncs: list[Callable[[Design | None], None]] = []
        self._timers: dict[str, threading.Timer] = {}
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
        workspace, re-planning a trajectory); ``fn`` runs on a timer thread, guarded.
        """
        with self._lock:
            old = self._timers.pop(key, None)
            if old is not None:
                old.cancel()
            if self._closed:
                return
            timer = threading.Timer(delay_s, self.guarded(fn))
            timer.daemon = True
            self._timers[key] = timer
            timer.start()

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
        (through :class:`~studio.design.Problem`), never as Python reprs.
        """
        problems = [html.escape(str(p)) for p in exc.problems]
        head = (f"<b>{html.escape(title)}</b> — {html.escape(outcome)}:"
                + (f" <code>{problems[0]}</code>" if problems else ""))
        rest = "".join(f"<li><code>{p}</code></li>" for p in problems[1:])
        more = f"{len(problems) - 1} more problem{'s' if len(problems) > 2 else ''}"
        self.show_message("refusal", compact_html(head, f"<ul style='margin:0.2em 0'>{rest}</ul>",
                                                  more=more) if rest else head,
                          kind="error", raw=True)

    def show_message(self, slot: str, text: str, *, kind: str = "error", raw: bool = False,
                     seq: int | None = None) -> None:
        """Show ``text`` in the message box at the top of the design panel (``seq``: the
        design sequence number the message is about, default the latest; a redraw of a
        later design clears ``error`` and ``render`` messages)."""
        colours = {"error": ("#fdecea", "#b71c1c"), "info": ("#e8f1fb", "#0d47a1"),
                   "warning": ("#fff4e5", "#8a4b00")}
        bg, fg = colours.get(kind, colours["error"])
        body = text if raw else compact_text(text)
        slot_attr = html.escape(slot, quote=True)
        with self._messages_lock:
            self._messages[slot] = (
                f"<div class='studio-message studio-{kind}' data-slot='{slot_attr}' "
                f"style='background:{bg};color:{fg};padding:0.4em 0.6em;border-radius:4px;"
                f"margin:0.2em 0.5em;font-size:0.85em'>{body}</div>"
            )
            self._message_seq[slot] = self.state.seq if seq is None else seq
            self._refresh_messages()

    def clear_message(self, slot: str) -> None:
        """Remove the message in ``slot`` if there is one."""
        with self._messages_lock:
            self._message_seq.pop(slot, None)
            if self._messages.pop(slot, None) is not None:
                self._refresh_messages()

    def message(self, slot: str) -> str | None:
        """The HTML shown in ``slot`` (``None`` when the slot is empty)."""
        with self._messages_lock:
            return self._messages.get(slot)

    def _succeeded(self, *, rendered_seq: int | None = None) -> None:
        """A change, load or redraw succeeded: clear the ``error`` and ``render`` slots
        (after a redraw only messages older than the design drawn)."""
        with self._messages_lock:
            for slot in TRANSIENT_SLOTS:
                if slot not in self._messages:
                    continue
                if rendered_seq is None or self._message_seq.get(slot, 0) < rendered_seq:
                    self.clear_message(slot)

    def close(self) -> None:
        """Stop the worker and the panels (the tab has gone) and release what the session
        holds: panels, widget syncs, the analysis bundle, upload bytes and the handlers it
        registered on the connection, so nothing of the tab outlives it."""
        self._closed = True
        with self._lock:
            for timer in self._timers.values():
                timer.cancel()
            self._timers.clear()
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

    def _refresh_messages(self) -> None:
        if self._closed:
            return
        with self._messages_lock:
            content = "".join(self._messages.values())
        self._message_box.content = _message_box_html(content)
        self.client.flush()

    def _build(self, panel_classes: list[type[Panel]]) -> None:
        gui = self.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        gui.set_panel_label("Multirotor Design Studio")
        gui.main_panel.dock_right()
        gui.main_panel.set_width(CONTROL_PANEL_WIDTH_PX)
        # Shadows cost a second render pass on every frame and the image-based environment
        # lighting a costly lookup per pixel: both are slow in software WebGL, and every
        # design change redraws the scene. Plain default lights keep redraws cheap.
        self.scene.configure_default_lights(cast_shadow=False)
        self.scene.configure_environment_map(None)
        self.client.camera.position = CAMERA_POSITION
        self.client.camera.look_at = CAMERA_LOOK_AT
        self._message_box = gui.add_html(_message_box_html(""))
        self.controls = Controls(self)
        self.controls.build()
        self._status = gui.add_html(self._status_html(self.state.design, 0, None, None))
        self._analysis_panel = gui.add_panel()
        self._analysis_panel.dock_left()
        self._analysis_panel.set_width(ANALYSIS_PANEL_WIDTH_PX)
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

    def _status_html(self, design: Design, seq: int, seconds: float | None,
                     reference: Design | None) -> str:
        a = design.airframe
        digest = f"{hash(design) & 0xFFFFFFFF:08x}"  # in-process identity, cheap
        timing = "" if seconds is None else f" · last redraw {1000 * seconds:.1f} ms"
        pinned = "" if reference is None else (
            f"<br>compared with A = {html.escape(reference.name)} · "
            f"n = {reference.airframe.rotor_count}, β = {reference.airframe.tilt_deg:g}°")
        return (
            f"<div id='studio-status' data-seq='{seq}' data-hash='{digest}' "
            f"data-pinned='{'yes' if reference is not None else 'no'}' "
            f"style='font-size:0.75em;color:#666;padding:0 0.6em'>"
            f"{'B = ' if reference is not None else ''}{html.escape(design.name)} · "
            f"n = {a.rotor_count}, β = {a.tilt_deg:g}°{timing}{pinned}</div>"
        )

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
                if name not in failed and f"panel:{name}" in self._messages:
                    self.clear_message(f"panel:{name}")
            last = self.state.records[-1].seconds if self.state.records else None
            seq = self.state.rendering_seq
            self._status.content = self._status_html(design, seq, last, self.reference)
            self._succeeded(rendered_seq=seq)
        self.client.flush()
        timings["total"] = time.perf_counter() - t0
        self.timings.append(timings)

    def _render_failed(self, exc: BaseException) -> None:
        self.show_message("render", f"Redraw failed: {describe_exception(exc)}", kind="error",
                          seq=self.state.rendering_seq)

