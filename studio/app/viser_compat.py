"""The studio's one door into viser's internals (issue 21).

Everything the app needs from viser beyond its public API is reached through this module and
nowhere else (``tests/app/test_viser_compat.py`` checks each use against the installed viser
and fails naming the version and the attribute; ``tests/test_structure.py`` checks that no
other module of ``studio/app`` names a private viser attribute). viser is pinned in
``pyproject.toml`` to the minor versions these tests pass on (:data:`TESTED_VISER`).

What is used, and why (one line each):

- ``websockets.asyncio.server.serve``, swapped while a :class:`viser.ViserServer` is created
  (:func:`wrapping_http`): viser has no hook on the HTTP requests and websocket handshakes
  it serves; the access token (:mod:`studio.app.access`) and the link routes
  (:mod:`studio.app.links`) need one. viser's server thread looks the name up on the module
  when it starts, so the swap reaches exactly that server.
- ``websockets.http11.MAX_LINE_LENGTH`` raised to :data:`MAX_REQUEST_LINE` (its
  documented setting is the ``WEBSOCKETS_MAX_LINE_LENGTH`` variable, read when viser first
  imports ``websockets``): a design link's request line carries the code, and the default
  8 KiB drops a longer link without any answer, so it could not even be refused.
- ``viser._icons.svg_from_icon`` (:func:`warm_icons`): viser reads each icon from a 1.9 MB
  zip on its first use (0.2 s an icon on a loaded machine); the server reads the studio's
  icons once at start, so the first tab is not the one that waits.
- ``ViserServer._websock_server._live_connections[client_id].request``
  (:func:`handshake`): the path and headers a client's websocket connected with; viser does
  not pass them to ``on_client_connect``, and a link must be resolved there.
- ``GuiUploadButtonHandle._impl.uuid`` (:func:`component_uuid`): the upload messages name
  their button by this uuid; viser does not expose it.
- ``ClientHandle._websock_connection`` with ``register_handler`` / ``unregister_handler`` /
  ``queue_message`` (:func:`connection`): the upload size limit must see a transfer's start
  and parts before viser buffers them (viser has no upload size limit).
- ``viser._messages.FileTransferStartUpload`` / ``FileTransferPart`` /
  ``FileTransferPartAck`` / ``RemoveNotificationMessage`` (:data:`START_UPLOAD` …): the
  upload protocol's messages, to watch transfers, finish a refused one's progress bar and
  remove viser's own "Uploading …" notification.
- ``GuiApi._current_file_upload_states`` (:func:`upload_states`): viser's buffers of
  unfinished uploads, so a refused transfer's parts are dropped at once.
- ``WebsockClientConnection.queue_message`` wrapped and ``Message.as_serializable_dict``
  (:func:`recording`, :func:`message_bytes`): ``bench/bench_app.py`` counts what a tab is
  sent per redraw (messages, bytes on the wire); viser has no public message hook.
- ``GuiUploadButtonHandle._impl.value`` (:func:`clear_upload`): the button keeps the last
  file's bytes in its value, which has no public setter.
- ``AssignablePropsBase._cast_value_recursive`` replaced by an equivalent
  (:func:`install_fast_prop_casts`): viser builds four ``npt.NDArray[...]`` aliases on
  every prop assignment to compare the hint with (~8 µs each time; ~0.45 ms of a redraw's
  ~2.5 ms at the server, issue 21); the replacement compares with aliases built once.

Notes for viser upstream — limitations the studio works around, each with a minimal
reproducer (:data:`UPSTREAM_NOTES`, also printed by ``python -m studio.app.viser_compat``).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import viser
import websockets.asyncio.server
import websockets.http11
from viser import _assignable_props_api, _icons, _messages

TESTED_VISER: tuple[tuple[int, int], ...] = ((1, 1),)
"""viser minor versions the adapter's tests pass on (``pyproject.toml``: ``viser>=1.1,<1.2``)."""

START_UPLOAD: Any = _messages.FileTransferStartUpload
"""viser's message that starts an upload (``source_component_uuid``, ``transfer_uuid``,
``filename``, ``size_bytes``, …)."""
UPLOAD_PART: Any = _messages.FileTransferPart
"""viser's message carrying one part of an upload."""
PART_ACK: Any = _messages.FileTransferPartAck
"""viser's acknowledgement of upload parts (drives the browser's progress bar)."""
REMOVE_NOTIFICATION: Any = _messages.RemoveNotificationMessage
"""viser's message removing a notification by uuid (also the browser's own upload notice)."""

MAX_REQUEST_LINE = 32_768
"""Longest HTTP request line the studio's server reads (bytes): a link with the longest design
code read (``studio.design.code.MAX_CODE_CHARS``, 20,000 characters) and its address."""

ProcessRequest = Callable[[Any, Any], Any]
"""``process_request(connection, request)`` of a ``websockets`` server: ``None`` lets the
request through (a websocket handshake proceeds), a response answers it."""
Wrap = Callable[[ProcessRequest | None], ProcessRequest]
"""Builds the studio's ``process_request`` around viser's own (its HTTP file server)."""

UPSTREAM_NOTES = """\
1. Labels name no control for TextInput and Slider (25 of the studio's 173 visible labels).
   viser's LabeledInput renders <label htmlFor={uuid}>, but TextInput sets no id on its
   <input>, and Slider puts id={uuid} on Mantine's Slider root <div> (the focusable thumb is
   [role=slider] inside it), so the label names nothing a screen reader or a test can use:
     server = viser.ViserServer()
     server.gui.add_text("Name", "x")
     server.gui.add_slider("Size", 0.0, 1.0, 0.1, 0.5)
     # Playwright: page.get_by_label("Name").count() == 0;
     #             page.get_by_label("Size") is the <div>, not the slider.
   Fix: pass id={uuid} to <TextInput>/<Textarea>; give the slider thumb the id (Mantine:
   thumbProps={{id: uuid}}) or aria-labelledby on the thumb.
2. The page's query string never reaches the server. The client opens its websocket at the
   page URL without the query (App.tsx getDefaultServerFromUrl: split("?")[0]) and
   on_client_connect gets no request, so a server cannot open /?design=... for that tab:
     server = viser.ViserServer()
     server.on_client_connect(lambda c: print(vars(c)))   # no path, query or headers
     # open http://localhost:8080/?design=abc : nothing on the server sees "design=abc"
   Fix: keep window.location.search on the websocket URL, and/or give ClientHandle the
   handshake's path and headers (e.g. ClientHandle.request).
3. No hook on HTTP requests. viser serves its page and the websocket from one websockets
   server whose process_request is viser's file server; an application cannot add a check
   (an access token) or a route without replacing websockets.asyncio.server.serve while
   ViserServer() starts. Fix: ViserServer(process_request=...) run before viser's own.
4. A server cannot select a tab. PanelHandle / GuiTabGroupHandle have no active-tab
   setter; the active tab is client-only dock state, so a guided lesson cannot open the
   tab a step talks about without scripting the page:
     panel = server.gui.add_panel(); a = panel.add_tab("A"); b = panel.add_tab("B")
     # no b.select() / panel.active_tab = b
5. No clipboard: nothing lets a button put text on the user's clipboard (navigator.clipboard
   needs script in the page), so "Copy design link" shows the link to select and copy.
6. Uploads have no size limit: the browser announces size_bytes, then the server buffers
   every 512 kB part until the file is complete, whatever its size:
     server.gui.add_upload_button("Upload")   # a 2 GB file is held in memory whole
   Fix: add_upload_button(max_bytes=...) refused at FileTransferStartUpload.
7. The server is not told which tab is shown. Tab selection (and a tab dragged out of its
   dock area) is client-only state with no message back, so a panel whose tab nobody looks at
   must still be derived and redrawn on every change — with the studio's 13 panels that is
   most of a redraw's server time (~6 ms of the ~7 ms a change takes there, issue 21):
     panel = server.gui.add_panel(); a = panel.add_tab("A"); b = panel.add_tab("B")
     # click B in the page: nothing reaches the server (no a.on_select / panel.active_tab)
   Fix: an on-change callback (and a visible flag) on the tab group or each tab.
8. A form's submit or dirty echo re-renders the 3D scene. messageQueue.ts drains GUI-only
   batches without waking the render loop, but its GUI-only set lacks GuiFormSubmitMessage
   and GuiFormDirtyMessage (both only toggle a form's dirty flag), so Enter in a form — and
   the first keystroke into it — renders a WebGL frame and 250 ms of settle frames
   (27 ms a frame in software WebGL at 1600 × 1000):
     with server.gui.add_form(None) as form: server.gui.add_text("x", "0")
     # type into x, press Enter: the canvas renders although no scene node changed
   Fix: add both types to typeSetGuiOnlyMessage. Meanwhile the studio's submit callbacks are
   coroutines, which viser awaits before its echo (studio.app.submits): the redraw comes
   first and no longer waits behind the echo's frame.
9. Every prop assignment subscripts numpy's generic alias four times.
   AssignablePropsBase._cast_value_recursive compares the prop's hint with
   npt.NDArray[np.float16], [np.float32], [np.float64] and [np.uint8], building each alias
   anew (~2 µs apiece), for every assignment and every element of a tuple-typed prop:
     h = server.gui.add_html("")
     timeit.timeit(lambda: setattr(h, "content", "x"), number=10_000)  # ~8 µs of it casts
   Fix: module-level constants for the four aliases (or a dict from hint to dtype). The
   studio installs such an equivalent (install_fast_prop_casts), checked against viser's.
"""
"""Limitations of viser the studio works around, with reproducers for upstream reports."""


class ViserChanged(RuntimeError):
    """The installed viser no longer has an internal this adapter relies on."""


def _changed(what: str, why: str) -> ViserChanged:
    return ViserChanged(
        f"viser {viser.__version__}: {what} is gone or changed ({why}); studio.app.viser_compat "
        f"was written for viser {', '.join(f'{a}.{b}' for a, b in TESTED_VISER)}.x — adapt it "
        "and the pin in pyproject.toml")


def _attr(obj: Any, name: str, what: str, why: str) -> Any:
    try:
        return getattr(obj, name)
    except AttributeError:
        raise _changed(what, why) from None


# -- HTTP requests and websocket handshakes --------------------------------------------------


class WrapInstalled:
    """How many ``websockets`` servers were created with the studio's request hook."""

    def __init__(self) -> None:
        self.count = 0
        """Servers created inside :func:`wrapping_http` (callers fail closed while it is 0)."""


_serve_lock = threading.Lock()


@contextlib.contextmanager
def wrapping_http(wrap: Wrap) -> Iterator[WrapInstalled]:
    """Context in which a new :class:`viser.ViserServer` answers every HTTP request and
    websocket handshake with ``wrap(viser's process_request)``. Creating servers is
    serialised while it lasts; the yielded object counts the servers that got the hook."""
    installed = WrapInstalled()
    base = websockets.asyncio.server.serve

    class WrappedServe(base):  # type: ignore[misc, valid-type]
        """``websockets`` server whose requests first go through the studio's hook."""

        def __init__(self, *args: Any, process_request: ProcessRequest | None = None,
                     **kwargs: Any) -> None:
            super().__init__(*args, process_request=wrap(process_request), **kwargs)
            installed.count += 1

    with _serve_lock:
        websockets.asyncio.server.serve = WrappedServe  # type: ignore[misc]
        try:
            yield installed
        finally:
            websockets.asyncio.server.serve = base  # type: ignore[misc]


def read_long_request_lines() -> None:
    """Let the ``websockets`` server under viser read request lines of up to
    :data:`MAX_REQUEST_LINE` bytes (process-wide; never lowers a larger setting)."""
    current = _attr(websockets.http11, "MAX_LINE_LENGTH", "websockets.http11.MAX_LINE_LENGTH",
                    "the longest request line read")
    websockets.http11.MAX_LINE_LENGTH = max(int(current), MAX_REQUEST_LINE)


def warm_icons(names: tuple[str, ...]) -> None:
    """Read the icons ``names`` into viser's icon cache (unknown names are skipped)."""
    reader = _attr(_icons, "svg_from_icon", "viser._icons.svg_from_icon", "the icon reader")
    for name in names:
        with contextlib.suppress(KeyError, AssertionError):
            reader(name)


@dataclass(frozen=True)
class Handshake:
    """The HTTP request a client's websocket connected with."""

    path: str
    """Request target: path and query (``/link/…`` or ``/?design=…``)."""
    headers: Any
    """Request headers (``websockets.datastructures.Headers``: ``get``, ``get_all``)."""


def handshake(server: viser.ViserServer, client: viser.ClientHandle) -> Handshake | None:
    """The websocket handshake of ``client`` (``None`` once it has disconnected). Call it in
    ``on_client_connect``: viser registers the connection before it runs the callbacks."""
    ws_server = _attr(server, "_websock_server", "ViserServer._websock_server",
                      "the websocket server of a viser server")
    live = _attr(ws_server, "_live_connections", "WebsockServer._live_connections",
                 "the raw connection of each client, by client id")
    connection = live.get(client.client_id)
    if connection is None:
        return None
    request = _attr(connection, "request", "ServerConnection.request",
                    "the websocket handshake request")
    if request is None:
        return None
    return Handshake(path=str(request.path), headers=request.headers)


# -- prop assignment -------------------------------------------------------------------------


_ARRAY_DTYPES: dict[Any, Any] = {npt.NDArray[np.float16]: np.float16,
                                 npt.NDArray[np.float32]: np.float32,
                                 npt.NDArray[np.float64]: np.float64}
"""The array hints viser casts a prop's value to, and their dtypes (built once)."""
_UINT8_ARRAY: Any = npt.NDArray[np.uint8]
"""The hint of colour arrays (cast with viser's ``colors_to_uint8``)."""


VISER_CAST: Callable[..., Any] | None = getattr(
    getattr(_assignable_props_api, "AssignablePropsBase", None), "_cast_value_recursive", None)
"""viser's own cast of an assigned prop value, as imported (``None`` if viser lost it); kept
for the equivalence test."""


def fast_cast(self: Any, hint: Any, value: Any, prop_name: str) -> Any:
    """viser's ``_cast_value_recursive(hint, value, prop_name)``, comparing ``hint`` with
    aliases built once (same results: ``tests/app/test_viser_compat.py``)."""
    try:
        dtype = _ARRAY_DTYPES.get(hint)
    except TypeError:  # an unhashable hint is none of the array hints
        dtype = None
    if dtype is not None:
        return np.asarray(value).astype(dtype)
    if "color" in prop_name and hint == _UINT8_ARRAY:
        return _assignable_props_api.colors_to_uint8(value)
    if isinstance(value, np.ndarray):
        return value
    args = getattr(hint, "__args__", None)
    if (isinstance(value, tuple) and getattr(hint, "__origin__", None) is tuple
            and args is not None and len(args) == 2 and args[1] is ...):
        return tuple(fast_cast(self, args[0], item, prop_name) for item in value)
    return value


def install_fast_prop_casts() -> None:
    """Make every viser handle cast assigned values with :func:`fast_cast` (process-wide,
    idempotent; see upstream note 9)."""
    base = _attr(_assignable_props_api, "AssignablePropsBase",
                 "viser._assignable_props_api.AssignablePropsBase", "the base of every handle")
    if VISER_CAST is None:
        raise _changed("AssignablePropsBase._cast_value_recursive",
                       "how a prop's assigned value is cast to its hint")
    base._cast_value_recursive = fast_cast


# -- uploads ---------------------------------------------------------------------------------


def component_uuid(handle: Any) -> str:
    """The uuid viser's messages use for GUI element ``handle``."""
    impl = _attr(handle, "_impl", "GuiHandle._impl", "a GUI handle's state")
    return str(_attr(impl, "uuid", "GuiHandle._impl.uuid", "the uuid upload messages name"))


def connection(client: viser.ClientHandle) -> Any:
    """``client``'s message connection: ``register_handler(cls, fn)``,
    ``unregister_handler(cls, fn)``, ``queue_message(message)``."""
    conn = _attr(client, "_websock_connection", "ClientHandle._websock_connection",
                 "a client's message connection")
    for name in ("register_handler", "unregister_handler", "queue_message"):
        _attr(conn, name, f"WebsockClientConnection.{name}", "watching upload messages")
    return conn


def upload_states(client: viser.ClientHandle) -> dict[str, Any]:
    """viser's buffers of unfinished uploads (transfer uuid → state with
    ``transferred_bytes`` and ``filename``)."""
    states = _attr(client.gui, "_current_file_upload_states",
                   "GuiApi._current_file_upload_states", "buffers of unfinished uploads")
    if not isinstance(states, dict):
        raise _changed("GuiApi._current_file_upload_states", "expected a dict")
    return states


def clear_upload(button: Any) -> None:
    """Drop the last uploaded file's bytes that ``button`` keeps as its value."""
    impl = _attr(button, "_impl", "GuiHandle._impl", "a GUI handle's state")
    _attr(impl, "value", "GuiHandle._impl.value", "an upload button's last file")
    impl.value = viser.UploadedFile("", b"")


# -- what a tab is sent (benchmarks) ---------------------------------------------------------


@contextlib.contextmanager
def recording(client: viser.ClientHandle) -> Iterator[list[Any]]:
    """Context in which every message queued for ``client`` is also appended to the yielded
    list (viser's message objects, in order; ``type(m).__name__`` names the kind)."""
    conn = connection(client)
    queue = conn.queue_message
    seen: list[Any] = []

    def record(message: Any) -> None:
        seen.append(message)
        queue(message)

    conn.queue_message = record
    try:
        yield seen
    finally:
        conn.queue_message = queue


def message_bytes(message: Any) -> int:
    """Bytes ``message`` takes in viser's wire format before compression: its msgpack
    encoding plus the raw binary buffers (numpy arrays) sent after it."""
    import msgspec

    to_dict = _attr(message, "as_serializable_dict", "Message.as_serializable_dict",
                    "a message's wire form")
    buffers: list[Any] = []
    encoded = msgspec.msgpack.encode(to_dict(buffers))
    return len(encoded) + sum(int(getattr(b, "nbytes", len(b))) for b in buffers)


def check() -> list[str]:
    """Every internal this module uses that the installed viser lacks (empty: all there),
    without a server: the message classes and the names on viser's classes."""
    from viser import _gui_api, _viser
    from viser.infra import _infra

    wanted = [
        (_messages, "FileTransferStartUpload"), (_messages, "FileTransferPart"),
        (_messages, "FileTransferPartAck"), (_messages, "RemoveNotificationMessage"),
        (_infra, "WebsockServer"), (_infra, "WebsockClientConnection"),
        (_infra.WebsockClientConnection, "register_handler"),
        (_infra.WebsockClientConnection, "unregister_handler"),
        (_infra.WebsockClientConnection, "queue_message"),
        (_viser, "ViserServer"), (_gui_api, "GuiApi"),
        (websockets.asyncio.server, "serve"), (websockets.http11, "MAX_LINE_LENGTH"),
        (_icons, "svg_from_icon"), (_messages.Message, "as_serializable_dict"),
        (_assignable_props_api, "colors_to_uint8"),
        (_assignable_props_api.AssignablePropsBase, "_cast_value_recursive"),
    ]
    missing = [f"{getattr(o, '__name__', o)}.{n}" for o, n in wanted if not hasattr(o, n)]
    if (viser.__version__.count(".") < 1
            or tuple(int(x) for x in viser.__version__.split(".")[:2]) not in TESTED_VISER):
        missing.append(f"viser {viser.__version__} (tested: "
                       f"{', '.join(f'{a}.{b}' for a, b in TESTED_VISER)})")
    return missing


if __name__ == "__main__":
    print(UPSTREAM_NOTES)
