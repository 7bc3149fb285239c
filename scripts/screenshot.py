"""Regenerate ``docs/screenshot.png``: the studio's default view of the prototype.

Run: ``.venv/bin/python scripts/screenshot.py [--out docs/screenshot.png] [--design prototype]``

``--compare`` makes ``docs/compare.png`` instead: the design pinned as A, then edited (β =
45°, α sign −1) as B, with the Constraints tab open (A's outlines behind B's shapes and the
ghost airframe); ``--tab`` opens another analysis tab (e.g. ``Readouts``).

Starts the studio on a free loopback port, opens it in Debian's headless Chromium
(Playwright) at 1600 × 1000, waits until the first design is drawn and saves a
screenshot of the page.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run"]
ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "screenshot.png")
    parser.add_argument("--design", default="prototype", help="preset name or TOML file")
    parser.add_argument("--compare", action="store_true",
                        help="pin the design as A, edit it (β = 45°, α sign −1) and show both")
    parser.add_argument("--tab", default=None, help="analysis tab to open (default: the first; "
                        "Constraints with --compare)")
    parser.add_argument("--settle", type=float, default=4.0,
                        help="seconds to wait for background panels after the first draw")
    args = parser.parse_args()
    from PIL import Image
    from playwright.sync_api import sync_playwright

    from studio.app.server import StudioServer
    from studio.design import load, with_changes

    design = load(args.design)
    if args.compare and args.out == ROOT / "docs" / "screenshot.png":
        args.out = ROOT / "docs" / "compare.png"
    tab = args.tab or ("Constraints" if args.compare else None)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with StudioServer(design, port=0) as server, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.url)
        page.wait_for_selector("#studio-status:not([data-seq='0'])", timeout=120_000)
        session = server.wait_for_sessions(1)[0]
        session.state.wait_shown(timeout=60)
        close = page.locator(".mantine-Notification-root button")
        with contextlib.suppress(Exception):
            if close.count():
                close.first.click(timeout=3000)
        if args.compare:
            session.pin()
            session.propose(with_changes(design, "airframe", tilt_deg=45.0, alpha_sign=-1),
                            key="screenshot")
            session.state.wait_shown(timeout=60)
        if tab is not None:
            page.get_by_role("tab", name=tab).click()
        time.sleep(args.settle)
        png = page.screenshot()
        tmp = args.out.with_suffix(".tmp.png")
        # A 256-colour palette keeps the committed image small.
        Image.open(io.BytesIO(png)).convert("RGB").quantize(256).save(tmp, optimize=True)
        tmp.replace(args.out)
        browser.close()
    print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
