"""Starting the browser studio: one viser server, one :class:`Session` per tab.

:func:`serve` is what ``studio serve`` runs. :class:`StudioServer` is the
non-blocking form used by tests, the benchmark and the screenshot script.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import functools
import gc
import ipaddress
import socket
import sys
import threading
import time
from typing import Any

import viser

from studio.app import viser_compat
from studio.app.access import TOKEN_QUERY, guard, token_problem
from studio.app.links import LinkBook, TabStart, route, tab_start
from studio.app.page import CAMERA_LOOK_AT, CAMERA_POSITION
from studio.app.panels import Panel
from studio.app.presentation import set_presentation
from studio.app.session import Session
from studio.design import Design


def release_memory() -> None:
    """Collect the reference cycles a closed session leaves (bound methods, widget
    callbacks) at once and hand freed heap pages back to the system (glibc's
    ``malloc_trim``), so a server's memory falls again when its tabs close."""
    gc.collect()
    trim = _malloc_trim()
    if trim is not None:
        with contextlib.suppress(Exception):
            trim(0)


@functools.cache
def _malloc_trim() -> Any:
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):  # not glibc
        return None


ICONS = ("pin", "arrows-exchange", "pinned-off", "download", "file-download", "arrow-back-up",
         "arrow-forward-up", "history", "restore", "upload")
"""Every icon the studio's page uses (read once at start: :func:`warm_up`)."""


def warm_up(design: Design, panels: list[type[Panel]] | None) -> None:
    """Do once, before any tab connects, what the first tab would otherwise wait for (≈ 4 s
    on a loaded machine): import the panels, read the lessons and viser's icons, derive the
    default design."""
    from studio.app import analysis
    from studio.app.panels import load_panels
    from studio.lessons import shipped_lessons

    try:
        if panels is None:
            load_panels()
        shipped_lessons()
        viser_compat.warm_icons(ICONS)
        analysis.analyse(design)
    except Exception:  # a warm-up only: the first tab does it again and shows any error
        import traceback

        traceback.print_exc()


RELEASE_DELAY_S = 2.0
"""Seconds after the last closed tab before its memory is collected and returned."""


class PortBusyError(RuntimeError):
    """The requested port is already taken by another program."""


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_port(host: str, port: int) -> None:
    """Raise :class:`PortBusyError` if ``host:port`` cannot be bound (viser would silently
    move to the next port otherwise)."""
    if port == 0:
        return
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as exc:
            if exc.errno != errno.EADDRINUSE:
                raise
            raise PortBusyError(
                f"port {port} on {host} is already in use ({exc.strerror}); stop the other "
                f"program or choose another port with --port"
            ) from None


class StudioServer:
    """A running studio: a viser server whose every client gets its own session."""

    def __init__(
        self,
        design: Design,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        panels: list[type[Panel]] | None = None,
        merge_window_s: float = 0.8,
        token: str | None = None,
        presentation: bool = False,
    ) -> None:
        check_port(host, port)
        self.design = design
        """The design every new tab starts with."""
        self.presentation = presentation
        """Whether every new tab opens in presentation mode (:mod:`studio.app.presentation`)."""
        self.token = token
        """Access token every HTTP request and websocket must show (``None``: open)."""
        self._panels = panels
        self._merge_window_s = merge_window_s
        self._lock = threading.Lock()
        self.sessions: dict[int, Session] = {}
        """Live sessions by viser client id."""
        self._release_timer: threading.Timer | None = None
        self.links = LinkBook()
        """The design and lesson links asked of this server (:mod:`studio.app.links`)."""
        if token is not None and (problem := token_problem(token)) is not None:
            raise ValueError(f"access token: {problem}")

        def wrap(inner: viser_compat.ProcessRequest | None) -> viser_compat.ProcessRequest:
            routed = route(inner, self.links)
            return routed if token is None else guard(routed, token)

        self.warming = threading.Thread(target=warm_up, args=(design, panels), daemon=True,
                                        name="studio-warm-up")
        """The start-up warm-up (:func:`warm_up`); ``studio serve`` waits for it."""
        self.warming.start()
        viser_compat.read_long_request_lines()
        viser_compat.install_fast_prop_casts()
        with contextlib.redirect_stdout(sys.stderr), viser_compat.wrapping_http(wrap) as hook:
            self.viser = viser.ViserServer(host=host, port=port, label="Multirotor Design Studio",
                                           verbose=False)
        if hook.count == 0:  # fail closed: no token check, no links
            with contextlib.redirect_stdout(sys.stderr):
                self.viser.stop()
            raise RuntimeError("could not install the studio's request hook on viser's server "
                               f"(viser {viser.__version__}; see studio.app.viser_compat)")
        self.viser.gui.configure_theme(control_width="large", show_share_button=False)
        self.viser.initial_camera.position = CAMERA_POSITION
        self.viser.initial_camera.look_at = CAMERA_LOOK_AT
        self.viser.on_client_connect(self._connect)
        self.viser.on_client_disconnect(self._disconnect)

    @property
    def host(self) -> str:
        """Bound host."""
        return self.viser.get_host()

    @property
    def port(self) -> int:
        """Bound port (the real one when started with port 0)."""
        return self.viser.get_port()

    @property
    def url(self) -> str:
        """Address to open in a browser (without the token)."""
        host = self.host
        shown = f"[{host}]" if ":" in host else host
        return f"http://{shown}:{self.port}"

    def url_for(self, host: str | None = None) -> str:
        """Address to open in a browser, with ``/?token=…`` when a token is set."""
        base = self.url if host is None else f"http://{host}:{self.port}"
        return base if self.token is None else f"{base}/?{TOKEN_QUERY}={self.token}"

    def tab_start(self, client: viser.ClientHandle) -> TabStart:
        """What ``client``'s tab opens with: the design and lesson step of the link its page
        was opened with (read from its websocket handshake), or the default design."""
        try:
            shake = viser_compat.handshake(self.viser, client)
        except viser_compat.ViserChanged:
            import traceback

            traceback.print_exc()
            shake = None
        return tab_start(shake, self.links, fallback=self.url, token=self.token)

    def _connect(self, client: viser.ClientHandle) -> None:
        try:
            start = self.tab_start(client)
            session = Session(client, start.design or self.design, panels=self._panels,
                              merge_window_s=self._merge_window_s, start=start)
        except Exception as exc:  # a broken tab must not take the server down
            import traceback

            traceback.print_exc()
            with contextlib.suppress(Exception):
                client.add_notification("Studio failed to start this tab", str(exc),
                                        color="red")
            return
        with self._lock:
            self.sessions[client.client_id] = session
        if self.presentation:
            set_presentation(session, True)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()
            del session
            self._schedule_release()

    def _schedule_release(self) -> None:
        """Run :func:`release_memory` once tabs stopped closing for a moment (a full
        collection takes ~0.1–0.5 s, so twenty tabs closed together cost one)."""
        with self._lock:
            if self._release_timer is not None:
                self._release_timer.cancel()
            self._release_timer = threading.Timer(RELEASE_DELAY_S, release_memory)
            self._release_timer.daemon = True
            self._release_timer.start()

    def wait_for_sessions(self, count: int, timeout: float = 30.0) -> list[Session]:
        """Block until ``count`` sessions exist; return them (oldest first)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                if len(self.sessions) >= count:
                    return [self.sessions[k] for k in sorted(self.sessions)]
            time.sleep(0.02)
        raise TimeoutError(f"{count} session(s) did not connect within {timeout} s")

    def stop(self) -> None:
        """Close every session and stop the server."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
            if self._release_timer is not None:
                self._release_timer.cancel()
        for session in sessions:
            session.close()
        with contextlib.redirect_stdout(sys.stderr):
            self.viser.stop()

    def __enter__(self) -> StudioServer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()


def serve(design: Design, *, host: str = "127.0.0.1", port: int = 8080,
          token: str | None = None, presentation: bool = False) -> None:
    """Serve the studio on ``host:port`` until interrupted (Ctrl-C).

    ``token``: the shared secret every client must show (``None``: none; callers
    serving a non-loopback address must pass one — ``studio serve`` does).
    ``presentation``: every tab opens in presentation mode (``studio serve --present``).
    """
    if not is_loopback(host) and token is None:
        raise ValueError(f"serving on {host} (not a loopback address) needs an access token")
    server = StudioServer(design, host=host, port=port, token=token,
                          presentation=presentation)
    server.warming.join()  # the address is printed when the first tab will open at once
    local = ("" if host not in ("0.0.0.0", "::")
             else f" (on this machine: {server.url_for('127.0.0.1')})")
    if token is not None:
        print("studio: clients must show the access token; anyone with this address can "
              "open the studio, so share it only with the people meant to use it.",
              file=sys.stderr)
    print(f"studio: serving “{design.name}” at {server.url_for()}{local}  (Ctrl-C to stop)",
          flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
