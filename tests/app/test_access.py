"""The access token of a studio served beyond loopback: HTTP and websocket both refused
without it (connecting only through 127.0.0.1), accepted with it; the CLI's choices."""

from __future__ import annotations

import http.client
import os
import re
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator

import pytest
import websockets.exceptions
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.app.access import (
    TOKEN_ENV,
    cookie_name,
    generate_token,
    guard,
    token_problem,
    tokens_match,
)
from studio.app.server import StudioServer
from studio.cli.serve import resolve_token
from studio.design import load_preset

from .fake_client import FakeClient

TOKEN = "test-token-0123456789abcdef"


@pytest.fixture(scope="module")
def exposed() -> Iterator[StudioServer]:
    """A studio bound to every address, with a token; the tests connect via 127.0.0.1."""
    server = StudioServer(load_preset("prototype"), host="0.0.0.0", port=0, token=TOKEN)
    yield server
    server.stop()


def get(port: int, path: str, headers: dict[str, str] | None = None) -> tuple[int, dict[str,
                                                                                       str], bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        conn.request("GET", path, headers=headers or {})
        response = conn.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        conn.close()


def test_http_needs_the_token(exposed: StudioServer) -> None:
    port = exposed.port
    for path, headers in (("/", {}), ("/?token=wrong-token-0123456789", {}),
                          ("/index.html", {"Cookie": f"{cookie_name(TOKEN)}=nope"}),
                          ("/?token=" + TOKEN[:-1], {}),
                          ("/", {"Authorization": "Bearer " + TOKEN + "x"})):
        status, _, body = get(port, path, headers)
        assert status == 403, path
        assert b"access token" in body and TOKEN.encode() not in body
    status, headers, body = get(port, f"/?token={TOKEN}")
    assert status == 200 and b"<html" in body.lower()
    cookie = headers["Set-Cookie"]
    assert cookie.startswith(f"{cookie_name(TOKEN)}={TOKEN};")
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    # The page's assets and later visits carry the cookie (or a bearer header).
    assert get(port, "/", {"Cookie": f"other=1; {cookie_name(TOKEN)}={TOKEN}"})[0] == 200
    assert get(port, "/", {"Authorization": f"Bearer {TOKEN}"})[0] == 200


def test_websocket_needs_the_token(exposed: StudioServer) -> None:
    url = f"http://127.0.0.1:{exposed.port}"
    for headers in ({}, {"Cookie": f"{cookie_name(TOKEN)}=wrong"}):
        with pytest.raises(websockets.exceptions.InvalidStatus) as err:
            FakeClient(url, headers=headers)
        assert err.value.response.status_code == 403
    assert not exposed.sessions
    client = FakeClient(url, headers={"Cookie": f"{cookie_name(TOKEN)}={TOKEN}"})
    try:
        (session,) = exposed.wait_for_sessions(1)
        assert session.state.wait_shown(timeout=60)
    finally:
        client.close()
    client = FakeClient(url + f"/?token={TOKEN}")
    try:
        exposed.wait_for_sessions(1)
    finally:
        client.close()


def test_hostile_requests_do_not_hurt_the_server(exposed: StudioServer) -> None:
    port = exposed.port
    for path, headers in (("/?token=" + "%ff" * 2000, {}), ("/?" + "&".join(["token=a"] * 500),
                                                           {}),
                          ("/", {"Cookie": '"' * 3000}), ("/", {"Cookie": "=;=;;==\x7f"}),
                          ("/", {"Authorization": "Bearer"}), ("/../../etc/passwd", {})):
        try:
            status = get(port, path, headers)[0]
        except http.client.RemoteDisconnected:  # websockets drops unparsable requests
            status = 400
        assert status in (400, 403, 404), path
    with socket.create_connection(("127.0.0.1", port), timeout=10) as raw:
        raw.sendall(b"GARBAGE \x00\xff\r\n\r\n")
        raw.recv(100)
    assert get(port, f"/?token={TOKEN}")[0] == 200  # still serving


def test_loopback_stays_open_by_default() -> None:
    server = StudioServer(load_preset("prototype"), host="127.0.0.1", port=0)
    try:
        assert server.url_for() == server.url
        assert get(server.port, "/")[0] == 200
    finally:
        server.stop()


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=40))
def test_token_comparison_accepts_only_the_token(given_text: str) -> None:
    assert tokens_match(TOKEN, given_text) == (given_text == TOKEN)
    assert tokens_match(TOKEN, TOKEN) and not tokens_match(TOKEN, None)


def test_guard_answers_malformed_requests() -> None:
    class Conn:
        def respond(self, status: int, text: str) -> tuple[int, str]:
            return int(status), text

    class Req:
        path = "/"
        headers = None  # .get fails: a request the guard cannot read

    assert guard(None, TOKEN)(Conn(), Req())[0] == 400


def test_token_choice_of_the_cli() -> None:
    assert resolve_token("127.0.0.1", None, {}) == (None, None)
    assert resolve_token("localhost", None, {}) == (None, None)
    token, problem = resolve_token("0.0.0.0", None, {})
    assert problem is None and token is not None and token_problem(token) is None
    assert resolve_token("0.0.0.0", None, {})[0] != token  # random each start
    assert resolve_token("0.0.0.0", None, {TOKEN_ENV: TOKEN}) == (TOKEN, None)
    assert resolve_token("0.0.0.0", TOKEN + "-cli", {TOKEN_ENV: TOKEN}) == (TOKEN + "-cli", None)
    assert resolve_token("127.0.0.1", TOKEN, {}) == (TOKEN, None)  # asked for on loopback
    _, problem = resolve_token("0.0.0.0", "short", {})
    assert problem is not None and "--token = 'short'" in problem and "16 to 256" in problem
    _, problem = resolve_token("0.0.0.0", None, {TOKEN_ENV: "x y" * 100})
    assert problem is not None and TOKEN_ENV in problem and len(problem) < 300
    assert len(generate_token()) == 32


def test_cli_serve_on_all_addresses_prints_and_requires_a_token() -> None:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    env = {k: v for k, v in os.environ.items() if k != TOKEN_ENV}
    proc = subprocess.Popen(
        [sys.executable, "-m", "studio", "serve", "prototype", "--host", "0.0.0.0",
         "--port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]+)", line)
        assert match, line
        assert f"http://0.0.0.0:{port}/?token=" in line
        assert int(match.group(1)) == port
        token = match.group(2)
        assert get(port, "/")[0] == 403
        assert get(port, f"/?token={token}")[0] == 200
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    bad = subprocess.run([sys.executable, "-m", "studio", "serve", "--host", "0.0.0.0",
                          "--token", "short"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--token = 'short'" in bad.stderr
    assert "Traceback" not in bad.stderr
