"""A minimal viser client over a raw websocket (no browser), for session and server tests.

Speaks viser's wire format: the server sends zstd-compressed msgpack windows, the
client sends one msgpack message per frame. Enough to open a session, read the
GUI it builds, press buttons and upload files.
"""

from __future__ import annotations

import contextlib
import threading
import time
import uuid as uuidlib
from collections.abc import Iterator
from typing import Any

import msgspec
import viser
import websockets.sync.client
import zstandard
from viser import _messages

SUBPROTOCOL = f"viser-v{viser.__version__}"
"""The subprotocol viser's server checks (its own version)."""


def decode_window(raw: bytes) -> list[dict[str, Any]]:
    """The messages of one server window (binary buffers are left as placeholders)."""
    inner_size = int.from_bytes(raw[:8], "little")
    compressed_size = int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16:16 + compressed_size],
                                                    max_output_size=inner_size)
    return list(msgspec.msgpack.decode(inner)["messages"])


class FakeClient:
    """One viser connection that records every message the server sends."""

    def __init__(self, url: str, *, headers: dict[str, str] | None = None) -> None:
        ws_url = url.replace("http://", "ws://", 1)
        self.ws = websockets.sync.client.connect(
            ws_url, subprotocols=[SUBPROTOCOL], max_size=None,  # type: ignore[list-item]
            additional_headers=headers, open_timeout=30)
        self.messages: list[dict[str, Any]] = []
        """Every message received so far, in order."""
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._receive, daemon=True,
                                        name="fake-viser-client")
        self._thread.start()
        # viser counts a client as connected (and the studio opens its session) after
        # the first camera message.
        self.send(_messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0), position=(-1.45, -0.86, 0.86), fov=1.0, near=0.01,
            far=100.0, image_height=950, image_width=1500, look_at=(0.15, 0.0, 0.2),
            up_direction=(0.0, 0.0, 1.0)))

    def _receive(self) -> None:
        try:
            for raw in self.ws:
                if isinstance(raw, bytes):
                    decoded = decode_window(raw)
                    with self._lock:
                        self.messages.extend(decoded)
        except Exception:  # the connection closed
            return

    def of_type(self, name: str) -> list[dict[str, Any]]:
        """Received messages of type ``name``."""
        with self._lock:
            return [m for m in self.messages if m.get("type") == name]

    def labelled(self, label: str, *, message_type: str | None = None,
                 timeout: float = 30.0) -> dict[str, Any]:
        """The first received message (of ``message_type``, if given) whose props carry
        ``label``, waiting up to ``timeout`` s for it: a session is shown once the server has
        queued its GUI, which this client may not have read yet."""
        deadline = time.monotonic() + timeout
        while True:
            with self._lock:
                for m in self.messages:
                    props = m.get("props")
                    if (isinstance(props, dict) and props.get("label") == label
                            and "uuid" in m
                            and message_type in (None, m.get("type"))):
                        return m
            if time.monotonic() >= deadline:
                raise KeyError(label)
            time.sleep(0.02)

    def gui_uuid(self, label: str) -> str:
        """The uuid of the GUI element labelled ``label`` (waits for it, see
        :meth:`labelled`)."""
        return str(self.labelled(label)["uuid"])

    def send(self, message: _messages.Message) -> None:
        """Send ``message`` as the browser would."""
        self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def upload(self, label: str, name: str, content: bytes, *,
               chunk_bytes: int = 512 * 1024, declared_size: int | None = None) -> str:
        """Upload ``content`` through the upload button ``label`` (viser's chunked protocol);
        returns the transfer uuid."""
        component = self.gui_uuid(label)
        transfer = str(uuidlib.uuid4())
        parts = [content[i:i + chunk_bytes] for i in range(0, len(content), chunk_bytes)]
        self.send(_messages.FileTransferStartUpload(
            source_component_uuid=component, transfer_uuid=transfer, filename=name,
            mime_type="text/plain", part_count=len(parts),
            size_bytes=len(content) if declared_size is None else declared_size))
        for index, part in enumerate(parts):
            self.send(_messages.FileTransferPart(
                source_component_uuid=component, transfer_uuid=transfer, part_index=index,
                content=part))
        return transfer

    def close(self) -> None:
        """Close the connection (the server drops the session)."""
        self.ws.close()
        self._thread.join(10)


@contextlib.contextmanager
def fake_session(studio: Any, *, timeout_s: float = 20.0) -> Iterator[tuple[FakeClient, Any]]:
    """Open one tab of ``studio`` (a :class:`studio.app.server.StudioServer` with no other
    tabs) through a :class:`FakeClient`; yield the client and its session once the first
    design is shown; on exit close the tab and wait until the server has dropped it."""
    client = FakeClient(studio.url)
    try:
        (sess,) = studio.wait_for_sessions(1)
        assert sess.state.wait_shown(timeout=60)
        yield client, sess
    finally:
        client.close()
        deadline = time.monotonic() + timeout_s
        while studio.sessions and time.monotonic() < deadline:
            time.sleep(0.02)


def wait_until(condition: Any, timeout: float = 30.0) -> bool:
    """Poll ``condition()`` every 20 ms until it is true or ``timeout`` (s) has passed; its
    last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return bool(condition())


def panel_of(sess: Any, cls: type) -> Any:
    """The panel of class ``cls`` in session ``sess``."""
    return next(p for p in sess.panels if isinstance(p, cls))
