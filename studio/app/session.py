"""One browser tab = one :class:`Session`: its own design, undo stack, GUI and scene.

A session is created in ``on_client_connect`` and closed on disconnect, so two
people designing at once never see each other's changes and a closed tab frees
its state. Design edits go through :meth:`Session.edit` / :meth:`Session.propose`
(validated at once; a refusal is shown and the previous design stays), and the
page is redrawn by the session's worker thread (:mod:`studio.app.state`), which
coalesces fast slider drags and batches each redraw in ``client.atomic()``.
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
from studio.design import Design, DesignError, with_changes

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
        self._local = threading.local()
        self._lock = threading.RLock()
        self._messages: dict[str, str] = {}
        self._closed = False
        self.state = DesignState(
            design, render=self._render, on_error=self._render_failed,
            merge_window_s=merge_window_s,
        )
        """Accepted design, undo stack and render worker."""
        self._tabs: dict[str, viser.GuiTabHandle] = {}
        self._syncs: list[Callable[[Design, object], None]] = []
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
                key: str | None = None) -> bool:
        """Make ``change`` the design (validated); sync the controls except ``source``.

        A :class:`DesignError` is shown in the page and the previous design stays.
        """
        with self._lock:
            try:
                accepted = self.state.propose(change, key=key)
            except DesignError as exc:
                self.show_refusal(exc)
                return False
            self.clear_message("refusal")
            if accepted:
                self.sync_widgets(self.state.design, skip=source)
            return accepted

    def undo(self) -> bool:
        """Undo the last change; ``False`` if there was none."""
        with self._lock:
            previous = self.state.undo()
            if previous is None:
                self.show_message("refusal", "Nothing to undo.", kind="info")
                return False
            self.clear_message("refusal")
            self.sync_widgets(previous)
            return True

    def reset(self) -> bool:
        """Return to the design the session started with (undoable)."""
        with self._lock:
            accepted = self.state.reset()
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
                self.show_message("error", f"{type(exc).__name__}: {exc}", kind="error")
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

    def show_refusal(self, exc: DesignError) -> None:
        """Show why a change was refused (each problem: field, value, what is allowed)."""
        lines = "".join(f"<li><code>{html.escape(str(p))}</code></li>" for p in exc.problems)
        self.show_message(
            "refusal",
            f"<b>Change refused</b> — the design is unchanged:<ul style='margin:0.2em 0'>"
            f"{lines}</ul>",
            kind="error", raw=True,
        )

    def show_message(self, slot: str, text: str, *, kind: str = "error", raw: bool = False) -> None:
        """Show ``text`` in the message box at the top of the design panel."""
        colours = {"error": ("#fdecea", "#b71c1c"), "info": ("#e8f1fb", "#0d47a1"),
                   "warning": ("#fff4e5", "#8a4b00")}
        bg, fg = colours.get(kind, colours["error"])
        body = text if raw else html.escape(text)
        self._messages[slot] = (
            f"<div class='studio-message studio-{kind}' data-slot='{slot}' style='background:{bg};"
            f"color:{fg};padding:0.4em 0.6em;border-radius:4px;margin:0.2em 0.5em;"
            f"font-size:0.85em'>{body}</div>"
        )
        self._refresh_messages()

    def clear_message(self, slot: str) -> None:
        """Remove the message in ``slot`` if there is one."""
        if self._messages.pop(slot, None) is not None:
            self._refresh_messages()

    def close(self) -> None:
        """Stop the worker and the panels (the tab has gone)."""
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

    # -- internals -----------------------------------------------------------------------

    def _refresh_messages(self) -> None:
        content = "".join(self._messages.values())
        self._message_box.content = f"<div id='studio-messages'>{content}</div>"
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
        self._message_box = gui.add_html("<div id='studio-messages'></div>")
        self.controls = Controls(self)
        self.controls.build()
        self._status = gui.add_html(self._status_html(self.state.design, 0, None))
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

    def _status_html(self, design: Design, seq: int, seconds: float | None) -> str:
        a = design.airframe
        digest = f"{hash(design) & 0xFFFFFFFF:08x}"  # in-process identity, cheap
        timing = "" if seconds is None else f" · last redraw {1000 * seconds:.1f} ms"
        return (
            f"<div id='studio-status' data-seq='{seq}' data-hash='{digest}' "
            f"style='font-size:0.75em;color:#666;padding:0 0.6em'>"
            f"{html.escape(design.name)} · n = {a.rotor_count}, "
            f"β = {a.tilt_deg:g}°{timing}</div>"
        )

    def _render(self, design: Design, previous: Design | None) -> None:
        t0 = time.perf_counter()
        self.analysis = app_analysis.analyse(design)
        timings: dict[str, float] = {"analysis": time.perf_counter() - t0}
        failed: list[str] = []
        with self.client.atomic():
            for panel in self.panels:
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
            self._status.content = self._status_html(design, self.state.rendering_seq, last)
        self.client.flush()
        timings["total"] = time.perf_counter() - t0
        self.timings.append(timings)

    def _render_failed(self, exc: BaseException) -> None:
        self.show_message("render", f"Redraw failed: {type(exc).__name__}: {exc}", kind="error")

