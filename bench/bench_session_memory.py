"""Server memory over browser tabs and uploads: RSS of the studio process before and
after 20 headless-Chromium tabs (opened in rounds of 5, each waiting for its first
redraw, then closed) and after two near-limit uploads; plus whether any closed
session object survives (weak references after garbage collection).

Run: ``.venv/bin/python bench/bench_session_memory.py`` (needs /usr/bin/chromium).
The browser runs in its own processes, so the RSS printed is the server's alone.
"""

from __future__ import annotations

import sys
import time
import weakref
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from studio.app.server import StudioServer, release_memory
from studio.app.uploads import MAX_UPLOAD_BYTES
from studio.design import dumps, load_preset
from tests.app.conftest import CHROMIUM, CHROMIUM_FLAGS, open_studio

TABS = 20
ROUND = 5
HUGE_BYTES = 20_000_000


def rss_mb() -> float:
    """Resident set size of this process (MB)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def settle(server: StudioServer) -> None:
    deadline = time.monotonic() + 30
    while server.sessions and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    release_memory()


def near_limit_design() -> bytes:
    """A valid design file just under the size limit (the prototype plus a long comment)."""
    text = dumps(load_preset("prototype"))
    pad = MAX_UPLOAD_BYTES - len(text.encode()) - 2_000
    lines = "".join("# " + "x" * 97 + "\n" for _ in range(pad // 100))
    return (text + lines).encode()


def main() -> None:
    from playwright.sync_api import sync_playwright

    server = StudioServer(load_preset("prototype"), host="127.0.0.1", port=0)
    refs: list[weakref.ref[Any]] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        warm = open_studio(browser, server.url)
        warm.page.close()
        settle(server)
        before = rss_mb()
        peak = before
        for _ in range(TABS // ROUND):
            pages = [open_studio(browser, server.url) for _ in range(ROUND)]
            sessions = server.wait_for_sessions(ROUND)
            for s in sessions:
                s.state.wait_shown(timeout=60)
            refs += [weakref.ref(s) for s in sessions]
            del sessions, s
            peak = max(peak, rss_mb())
            for page in pages:
                page.page.close()
            del pages
            settle(server)
        after_tabs = rss_mb()
        alive = sum(r() is not None for r in refs)
        page = open_studio(browser, server.url)
        session = server.wait_for_sessions(1)[0]
        content = near_limit_design()
        for i in range(2):
            before_hash = page.status()["hash"]
            page.page.locator("input[type=file]").first.set_input_files(
                files=[{"name": f"big-{i}.toml", "mimeType": "text/plain", "buffer": content}])
            page.page.locator(".studio-message", has_text=f"big-{i}.toml").wait_for(
                timeout=60_000)
            del before_hash
        assert session.design == load_preset("prototype")
        release_memory()
        after_uploads = rss_mb()
        huge = b"#" * HUGE_BYTES
        for i in range(2):
            page.page.locator("input[type=file]").first.set_input_files(
                files=[{"name": f"huge-{i}.toml", "mimeType": "text/plain", "buffer": huge}],
                timeout=120_000)
            page.page.locator(".studio-message", has_text=f"huge-{i}.toml").wait_for(
                timeout=120_000)
            time.sleep(3.0)  # the browser keeps sending the parts the server drops
        assert session.design == load_preset("prototype")
        del session, huge  # this script's own copy of the upload
        page.page.close()
        settle(server)
        after_huge = rss_mb()
        browser.close()
    server.stop()
    print(f"server RSS after warm-up (one tab opened and closed): {before:.1f} MB")
    print(f"peak with {ROUND} tabs open: {peak:.1f} MB")
    print(f"after {TABS} tabs opened and closed: {after_tabs:.1f} MB "
          f"({after_tabs - before:+.1f} MB); closed sessions still alive: {alive}/{len(refs)}")
    print(f"after two uploads of {len(content):,} bytes: {after_uploads:.1f} MB "
          f"({after_uploads - after_tabs:+.1f} MB)")
    print(f"after two refused uploads of {HUGE_BYTES:,} bytes and closing the tab: "
          f"{after_huge:.1f} MB ({after_huge - after_uploads:+.1f} MB)")


if __name__ == "__main__":
    main()
