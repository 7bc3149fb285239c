"""The viser adapter (:mod:`studio.app.viser_compat`): every internal it holds still exists
and still does what the studio relies on, with the installed viser; a change fails loudly,
naming the viser version and the attribute; no other module of ``studio/app`` reaches into
viser; the pin in ``pyproject.toml`` is the minor versions tested.

Each test exercises one internal against a real viser server (bare, or the studio's), so a
viser release that renames or re-plumbs it fails here first, with a message saying which.
"""

from __future__ import annotations

import contextlib
import http.client
import re
import sys
import time
import tomllib
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser

from studio.app import viser_compat
from studio.app.viser_compat import ViserChanged

from .fake_client import FakeClient, wait_until

ROOT = Path(__file__).resolve().parents[2]
PRIVATE = re.compile(r"\._impl\b|\._websock|_messages\b|RunJavascript|_current_file_upload|"
                     r"_live_connections|viser\._(?!_)|from viser import _|websockets\.asyncio")
"""What only the adapter may name: viser's private attributes and modules, its page-script
message, and the websockets server viser starts."""


@contextlib.contextmanager
def bare_server(*, hook: list[str] | None = None) -> Iterator[viser.ViserServer]:
    """A bare viser server on a free port (its HTTP requests recorded in ``hook``)."""
    def wrap(inner: Any) -> Any:
        def process_request(connection: Any, request: Any) -> Any:
            if hook is not None:
                hook.append(request.path)
            return None if inner is None else inner(connection, request)
        return process_request

    with contextlib.redirect_stdout(sys.stderr), viser_compat.wrapping_http(wrap) as installed:
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        assert installed.count == 1, (
            f"viser {viser.__version__}: ViserServer() no longer starts its server through "
            "websockets.asyncio.server.serve (the request hook did not reach it)")
        yield server
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            server.stop()


def _get(port: int, path: str) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        conn.request("GET", path)
        response = conn.getresponse()
        return response.status, response.read()
    finally:
        conn.close()


def test_every_internal_is_there() -> None:
    assert viser_compat.check() == [], (
        f"viser {viser.__version__} lacks what studio.app.viser_compat uses: "
        f"{viser_compat.check()}")


def test_the_request_hook_sees_every_request_and_handshake() -> None:
    seen: list[str] = []
    with bare_server(hook=seen) as server:
        status, body = _get(server.get_port(), "/?design=abc")
        assert status == 200 and b"<html" in body.lower()  # viser's page, through the hook
        client = FakeClient(f"http://127.0.0.1:{server.get_port()}/link/0123")
        try:
            assert wait_until(lambda: "/link/0123" in seen), seen
        finally:
            client.close()
    assert seen[0] == "/?design=abc"


def test_the_handshake_of_a_connected_client() -> None:
    got: list[Any] = []
    with bare_server() as server:
        server.on_client_connect(lambda c: got.append(viser_compat.handshake(server, c)))
        client = FakeClient(f"http://127.0.0.1:{server.get_port()}/link/k?x=1",
                            headers={"Origin": "http://example.test:1"})
        try:
            assert wait_until(lambda: bool(got))
        finally:
            client.close()
    shake = got[0]
    assert shake is not None, (f"viser {viser.__version__}: the client's connection is not "
                               "registered when on_client_connect runs")
    assert shake.path == "/link/k?x=1"
    assert shake.headers.get("Origin") == "http://example.test:1"


def test_the_upload_internals(tab: tuple[FakeClient, Any]) -> None:
    client, session = tab
    button = session.controls.upload
    # the uuid the upload messages name is the button's
    assert viser_compat.component_uuid(button) == client.gui_uuid("Upload design (.toml)")
    # the connection takes handlers for the upload messages and delivers them
    starts: list[Any] = []
    conn = viser_compat.connection(session.client)
    handler = lambda _cid, message: starts.append(message)  # noqa: E731
    conn.register_handler(viser_compat.START_UPLOAD, handler)
    try:
        transfer = str(uuid.uuid4())
        client.send(viser_compat.START_UPLOAD(
            source_component_uuid=viser_compat.component_uuid(button), transfer_uuid=transfer,
            filename="x.toml", mime_type="text/plain", part_count=2, size_bytes=10))
        assert wait_until(lambda: any(m.transfer_uuid == transfer for m in starts))
        # viser buffers the unfinished transfer where upload_states finds it
        assert wait_until(lambda: transfer in viser_compat.upload_states(session.client))
        assert "transferred_bytes" in viser_compat.upload_states(session.client)[transfer]
        viser_compat.upload_states(session.client).pop(transfer)
    finally:
        conn.unregister_handler(viser_compat.START_UPLOAD, handler)
    # the button's last file is released
    client.upload("Upload design (.toml)", "tiny.toml", b"# nothing\n")
    assert wait_until(lambda: button.value.content == b"# nothing\n" or
                      session.message("refusal") is not None)
    viser_compat.clear_upload(button)
    assert button.value.content == b""
    # the progress-bar ack and the notification removal are still messages viser sends
    viser_compat.PART_ACK(source_component_uuid="a", transfer_uuid="b", transferred_bytes=1,
                          total_bytes=1)
    viser_compat.REMOVE_NOTIFICATION(uuid="upload-b")


def test_what_a_tab_is_sent_is_recorded_and_sized(tab: tuple[FakeClient, Any]) -> None:
    _client, session = tab
    with viser_compat.recording(session.client) as seen:
        session.edit("airframe", tilt_deg=session.design.airframe.tilt_deg + 1.0, key="t")
        assert session.state.wait_shown(timeout=30)
    kinds = {type(m).__name__ for m in seen}
    assert "GuiUpdateMessage" in kinds, (f"viser {viser.__version__}: GUI updates no longer "
                                         f"go through the client's queue_message ({kinds})")
    sizes = [viser_compat.message_bytes(m) for m in seen]
    assert all(size > 0 for size in sizes)
    assert sum(sizes) > 1000  # a redraw sends kilobytes (tables, chart data)
    after = len(seen)
    session.edit("airframe", tilt_deg=session.design.airframe.tilt_deg + 1.0, key="t")
    assert session.state.wait_shown(timeout=30)
    assert len(seen) == after  # the recording stops with its context


def test_long_request_lines_are_read() -> None:
    viser_compat.read_long_request_lines()
    with bare_server() as server:
        status, _ = _get(server.get_port(), "/?design=" + "A" * 25_000)
    assert status == 200, (f"websockets.http11.MAX_LINE_LENGTH no longer lets viser's server "
                           f"read a {25_000}-character link")


def test_icons_are_read_once() -> None:
    from viser import _icons

    viser_compat.warm_icons(("pin", "no-such-icon-at-all"))
    before = _icons.svg_from_icon.cache_info()
    t0 = time.perf_counter()
    _icons.svg_from_icon("pin")
    assert _icons.svg_from_icon.cache_info().hits == before.hits + 1
    assert time.perf_counter() - t0 < 0.05


def test_a_changed_viser_fails_naming_version_and_attribute() -> None:
    class Gone:
        client_id = 0
        gui = object()

    for call, attribute in ((lambda: viser_compat.handshake(Gone(), Gone()),  # type: ignore
                             "ViserServer._websock_server"),
                            (lambda: viser_compat.component_uuid(Gone()), "GuiHandle._impl"),
                            (lambda: viser_compat.connection(Gone()),  # type: ignore[arg-type]
                             "ClientHandle._websock_connection"),
                            (lambda: viser_compat.upload_states(Gone()),  # type: ignore
                             "GuiApi._current_file_upload_states")):
        with pytest.raises(ViserChanged) as err:
            call()
        assert f"viser {viser.__version__}" in str(err.value)
        assert attribute in str(err.value)


def test_viser_is_pinned_to_the_tested_minor_versions() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (pin,) = [d for d in project["project"]["dependencies"] if d.startswith("viser")]
    low, high = re.fullmatch(r"viser>=(\d+\.\d+),<(\d+\.\d+)", pin).groups()  # type: ignore
    allowed = {tuple(int(x) for x in low.split("."))}
    assert allowed == set(viser_compat.TESTED_VISER), (pin, viser_compat.TESTED_VISER)
    installed = tuple(int(x) for x in viser.__version__.split(".")[:2])
    assert installed in viser_compat.TESTED_VISER, (
        f"viser {viser.__version__} installed; studio.app.viser_compat is tested with "
        f"{viser_compat.TESTED_VISER}")
    assert tuple(int(x) for x in high.split(".")) == (installed[0], installed[1] + 1)


def test_only_the_adapter_reaches_into_viser() -> None:
    offenders = []
    for path in sorted((ROOT / "studio" / "app").rglob("*.py")):
        if path.name == "viser_compat.py":
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            if PRIVATE.search(code) and not code.lstrip().startswith(('"', "'")):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "viser internals outside studio/app/viser_compat.py:\n" + \
        "\n".join(offenders)


def test_the_upstream_notes_have_reproducers() -> None:
    notes = viser_compat.UPSTREAM_NOTES
    for needle in ("htmlFor", "get_by_label", "query", "process_request", "tab", "clipboard",
                   "size", "on_select", "GuiFormSubmitMessage"):
        assert needle in notes, needle
    assert notes.count("viser.ViserServer()") >= 2


def test_note_8_still_describes_the_installed_client() -> None:
    """The form echoes are still missing from the client's GUI-only set (when a viser release
    adds them, this fails: drop note 8)."""
    import viser

    queue = Path(viser.__file__).parent / "client" / "src" / "messageQueue.ts"
    if not queue.is_file():
        pytest.skip("this viser install ships no client sources")
    text = queue.read_text(encoding="utf-8")
    gui_only = text[text.index("typeSetGuiOnlyMessage"):text.index("]);")]
    assert '"GuiUpdateMessage"' in gui_only, "messageQueue.ts changed shape: re-read note 8"
    assert '"GuiFormSubmitMessage"' not in gui_only and '"GuiFormDirtyMessage"' not in gui_only


VISER_CAST_SHA256 = "d6c2f32c36664ee7"
"""First 16 hex digits of the SHA-256 of viser's ``_cast_value_recursive`` source that
:func:`studio.app.viser_compat.fast_cast` reproduces."""

CAST_SAMPLES: tuple[Any, ...] = (
    1.0, 3, True, "x", None, b"ab", [1, 2, 3], (1.0, 2.0, 3.0), (255, 0, 0), ("a", None),
    ((1.0, 2.0), (3.0, 4.0)), np.arange(6, dtype=np.float64).reshape(2, 3),
    np.arange(3, dtype=np.float32), np.array([[0.1, 0.5, 1.0]]), np.arange(4, dtype=np.uint8),
    (np.zeros(2), np.ones(2, dtype=np.float32)), ({"label": "x"},),
)
"""Values assigned to every prop in the equivalence test (each hint gets all of them, as a
careless caller might: the casts must agree on wrong types too)."""


def _cast_outcome(cast: Any, hint: Any, value: Any, name: str) -> Any:
    """What ``cast`` returns for one assignment, in a comparable form (or the error type)."""
    def form(x: Any) -> Any:
        if isinstance(x, np.ndarray):
            return ("array", x.dtype.str, x.shape, x.tobytes())
        if isinstance(x, tuple):
            return ("tuple", *map(form, x))
        return (type(x).__name__, repr(x))

    probe = type("Probe", (), {"_cast_value_recursive": cast})()  # recursion goes through it
    try:
        return form(probe._cast_value_recursive(hint, value, name))
    except Exception as exc:  # both must fail alike
        return ("raises", type(exc).__name__)


def test_the_fast_prop_cast_is_viser_s_own() -> None:
    """:func:`~studio.app.viser_compat.fast_cast` gives what viser's cast gives, for every prop
    of every viser handle and a spread of values (arrays of each dtype, tuples, scalars,
    strings, None); and viser's cast is still the source it was written against."""
    import dataclasses
    import hashlib
    import inspect
    import typing

    from viser import _messages

    original = viser_compat.VISER_CAST
    assert original is not None, f"viser {viser.__version__}: no _cast_value_recursive"
    digest = hashlib.sha256(inspect.getsource(original).encode()).hexdigest()[:16]
    assert digest == VISER_CAST_SHA256, (
        f"viser {viser.__version__} changed AssignablePropsBase._cast_value_recursive: "
        "re-check studio.app.viser_compat.fast_cast against it, then update the digest")
    checked = 0
    for cls_name, cls in sorted(vars(_messages).items()):
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)
                and cls_name.endswith("Props")):
            continue
        for name, hint in typing.get_type_hints(cls).items():
            for value in CAST_SAMPLES:
                want = _cast_outcome(original, hint, value, name)
                got = _cast_outcome(viser_compat.fast_cast, hint, value, name)
                assert got == want, (cls_name, name, hint, value)
                checked += 1
    assert checked > 1000


def test_a_studio_server_casts_props_the_fast_way(tab: tuple[FakeClient, Any]) -> None:
    from viser import _assignable_props_api

    _client, session = tab
    assert _assignable_props_api.AssignablePropsBase._cast_value_recursive is \
        viser_compat.fast_cast
    node = session.scene.add_mesh_simple("/cast_probe", np.zeros((3, 3)),
                                         np.array([[0, 1, 2]]), color=(10, 20, 30))
    try:
        node.vertices = np.ones((3, 3), dtype=np.float64)
        assert node.vertices.dtype == np.float32 and node.color == (10, 20, 30)
        node.position = (1, 2, 3)
        assert tuple(node.position) == (1.0, 2.0, 3.0)
    finally:
        node.remove()
