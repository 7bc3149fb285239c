"""Benchmark: responsiveness of the browser studio, driven from headless Chromium.

Run: ``.venv/bin/python bench/bench_app.py [--repeats N] [--panels all|core]``

Each studio runs in this process on a free loopback port; Debian's Chromium is
driven by Playwright. A change is made the way a user makes it: the page sets
the value of the β or L number entry and fires its ``input`` event.

(a) Server-side redraw time per β or L change, for n = 6 (the prototype) and
    n = 12 (dodeca-x tilted to β = 30°): derivation (``analyse``) + every
    panel's update + flush, from the session's own timings, with a per-panel
    breakdown. Targets: median ≤ 30 ms (n = 6), ≤ 60 ms (n = 12).
Each measurement follows 8 uncounted warm-up changes.

(b) End to end inside the page for n = 6: ``performance.now()`` at the input
    event → the status line (written last, in the same atomic batch as every
    panel) has changed → the next animation frame has been drawn. Target:
    median ≤ 120 ms.
(b′) Coalescing: a drag in the page (40 β values asked for at 60 Hz; software
    WebGL in headless Chromium slows the page's own event rate) and a burst of 40
    edits 4 ms apart straight into the session: the number of redraws (stale
    values are dropped), whether the last value is drawn and how long after the
    last input (server side).
(c) The floor, measured the same way in the same run: a bare viser server with
    one number input whose callback writes an HTML element (viser's round trip
    with a trivial callback).

``--panels core`` leaves out panels registered by other packages (anything not
in ``studio.app.panels`` itself written by the app) to show the app's own share.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
import time
from pathlib import Path
from typing import Any

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run"]
CORE_PANELS = ("readouts", "constraints", "efficiency", "airframe", "arm")
WARMUP = 8
"""Changes made before measuring (shader compilation, first-use caches)."""
PAUSE_MS = 300
"""Pause between changes (ms): the page settles, as after a typed entry."""

# Runs inside the page: for each value, set the number entry labelled ``label``, fire
# ``input`` and time until element ``watch`` shows a new ``data-<attr>`` and a frame drew.
MEASURE_JS = """
async ({label, values, watch, attr, pause}) => {
  const lab = [...document.querySelectorAll('label')].find(l => l.textContent === label);
  if (!lab) throw new Error('no input labelled ' + label);
  const input = document.getElementById(lab.htmlFor);
  const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set;
  const out = [];
  for (const v of values) {
    const old = document.getElementById(watch)?.dataset[attr];
    const done = new Promise(resolve => {
      const obs = new MutationObserver(() => {
        const e = document.getElementById(watch);
        if (e && e.dataset[attr] !== old) {
          obs.disconnect();
          requestAnimationFrame(() => resolve(performance.now()));
        }
      });
      obs.observe(document.body, {childList: true, subtree: true, attributes: true});
    });
    const t0 = performance.now();
    setter.call(input, String(v));
    input.dispatchEvent(new Event('input', {bubbles: true}));
    const t1 = await Promise.race([done, new Promise(r => setTimeout(() => r(NaN), 10000))]);
    out.push(t1 - t0);
    await new Promise(r => setTimeout(r, pause));
  }
  return out;
}
"""


# Runs inside the page: a fast drag — ``values`` written to the entry every ``every`` ms
# without waiting; returns Date.now() of the last input event.
DRAG_JS = """
async ({label, values, every}) => {
  const lab = [...document.querySelectorAll('label')].find(l => l.textContent === label);
  const input = document.getElementById(lab.htmlFor);
  const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set;
  let last = 0;
  for (const v of values) {
    setter.call(input, String(v));
    input.dispatchEvent(new Event('input', {bubbles: true}));
    last = Date.now();
    await new Promise(r => setTimeout(r, every));
  }
  return last;
}
"""


def _median(xs: list[float]) -> float:
    xs = [x for x in xs if x == x]
    return statistics.median(xs) if xs else float("nan")


def _open(browser: Any, url: str, ready: str) -> Any:
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.goto(url)
    page.wait_for_selector(ready, timeout=120_000)
    close = page.locator(".mantine-Notification-root button")
    if close.count():
        with contextlib.suppress(Exception):
            close.first.click(timeout=3000)
    time.sleep(1.0)
    return page


def _values(start: float, step: float, count: int) -> list[float]:
    return [round(start + step * (i + 1), 4) for i in range(count)]


def _drag_result(session: Any, values: list[float], renders_before: int, last_input_s: float,
                 started_s: float) -> dict[str, Any]:
    shown = session.state.shown
    record = session.state.records[-1]
    return {"inputs": len(values), "renders": session.state.renders - renders_before,
            "rate_hz": (len(values) - 1) / max(last_input_s - started_s, 1e-9),
            "last_applied": shown is not None and shown.airframe.tilt_deg == values[-1],
            "lag_ms": 1000 * (record.finished - last_input_s)}


def studio_run(browser: Any, design: Any, repeats: int, panels: Any) -> dict[str, Any]:
    from studio.app.server import StudioServer

    out: dict[str, Any] = {}
    with StudioServer(design, port=0, panels=panels) as server:
        page = _open(browser, server.url, "#studio-status:not([data-seq='0'])")
        session = server.wait_for_sessions(1)[0]
        # Warm-up (not counted): the first redraws compile shaders and fill caches.
        page.evaluate(MEASURE_JS, {"label": "β exact (°)", "values": _values(
            design.airframe.tilt_deg, -0.21, WARMUP), "watch": "studio-status", "attr": "hash",
            "pause": PAUSE_MS})
        session.state.wait_shown(timeout=20)
        for label, key, start, step in (("β exact (°)", "beta", design.airframe.tilt_deg, 0.37),
                                        ("Cross-span L (m)", "L", design.airframe.cross_span_m,
                                         0.0031)):
            first = len(session.timings)
            e2e = page.evaluate(MEASURE_JS, {"label": label, "values": _values(start, step,
                                                                               repeats),
                                             "watch": "studio-status", "attr": "hash",
                                             "pause": PAUSE_MS})
            session.state.wait_shown(timeout=20)
            timings = list(session.timings)[first:]
            out[key] = {"server_ms": _median([1000 * t["total"] for t in timings]),
                        "parts_ms": {k: _median([1000 * t.get(k, 0.0) for t in timings])
                                     for k in timings[0]} if timings else {},
                        "e2e_ms": _median(e2e), "count": len(timings)}
        # A fast drag in the page: 40 values asked for at 60 Hz.
        values = _values(design.airframe.tilt_deg, 0.25, 40)
        renders = session.state.renders
        t0 = time.time()
        last_input_ms = page.evaluate(DRAG_JS, {"label": "β exact (°)", "values": values,
                                                "every": 16})
        session.state.wait_shown(timeout=20)
        out["drag"] = _drag_result(session, values, renders, last_input_ms / 1000, t0)
        # A burst straight into the session (faster than any redraw): 40 edits, 4 ms apart.
        values = _values(design.airframe.tilt_deg + 10, 0.25, 40)
        renders = session.state.renders
        t0 = time.time()
        for v in values:
            session.edit("airframe", tilt_deg=v, key="bench.burst")
            time.sleep(0.004)
        last = time.time()
        session.state.wait_shown(timeout=20)
        out["burst"] = _drag_result(session, values, renders, last, t0)
        page.close()
    return out


def floor_run(browser: Any, repeats: int) -> float:
    import viser

    with contextlib.redirect_stdout(sys.stderr):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        number = client.gui.add_number("ping", 0.0, step=0.001)
        echo = client.gui.add_html("<span id='echo' data-v='0'>0</span>")

        @number.on_update
        def _(event: Any) -> None:
            echo.content = f"<span id='echo' data-v='{number.value}'>{number.value}</span>"
            client.flush()

    try:
        page = _open(browser, f"http://127.0.0.1:{server.get_port()}", "#echo")
        page.evaluate(MEASURE_JS, {"label": "ping", "values": _values(-100.0, 1.0, WARMUP),
                                   "watch": "echo", "attr": "v", "pause": PAUSE_MS})
        e2e = page.evaluate(MEASURE_JS, {"label": "ping", "values": _values(0.0, 1.0, repeats),
                                         "watch": "echo", "attr": "v", "pause": PAUSE_MS})
        page.close()
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            server.stop()
    return _median(e2e)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30, help="changes per measurement")
    parser.add_argument("--panels", choices=("all", "core"), default="all",
                        help="all registered panels (default) or only the app's own")
    args = parser.parse_args()
    if not Path(CHROMIUM).exists():
        print(f"bench_app: {CHROMIUM} not found", file=sys.stderr)
        return 1
    from playwright.sync_api import sync_playwright

    from studio.app.panels import PANELS, load_panels
    from studio.design import load, with_changes

    names = PANELS if args.panels == "all" else [
        p for p in PANELS if p.split(":")[0].rsplit(".", 1)[-1] in CORE_PANELS]
    panels = load_panels(names)
    hexa = load("prototype")
    dodeca = with_changes(load("dodeca-x"), "airframe", tilt_deg=30.0)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        floor_before = floor_run(browser, args.repeats)
        r6 = studio_run(browser, hexa, args.repeats, panels)
        r12 = studio_run(browser, dodeca, args.repeats, panels)
        floor_after = floor_run(browser, args.repeats)
        browser.close()
    floor = _median([floor_before, floor_after])
    print(f"studio app benchmark ({args.repeats} changes each; panels: "
          f"{', '.join(n.split(':')[1] for n in names)})")
    print(f"{'':24s}{'server ms':>11s}{'target':>8s}{'end-to-end ms':>15s}")
    for n, res, target in ((6, r6, 30), (12, r12, 60)):
        for key in ("beta", "L"):
            r = res[key]
            e2e = f"{r['e2e_ms']:15.1f}"
            print(f"n = {n:2d}, change of {key:5s}  {r['server_ms']:9.1f}{target:8d}{e2e}")
    for n, res in ((6, r6), (12, r12)):
        for kind, what in (("drag", "page drag"), ("burst", "server burst")):
            d = res[kind]
            print(f"{what:12s} n = {n:2d}: {d['inputs']} β values at {d['rate_hz']:.0f} Hz -> "
                  f"{d['renders']} redraws; last value "
                  f"{'drawn' if d['last_applied'] else 'NOT drawn'} {d['lag_ms']:.0f} ms "
                  "after the last input")
    print(f"floor: viser round trip, trivial callback: {floor:.1f} ms "
          f"(before {floor_before:.1f}, after {floor_after:.1f})")
    e2e6 = _median([r6["beta"]["e2e_ms"], r6["L"]["e2e_ms"]])
    print(f"end-to-end n = 6: {e2e6:.1f} ms (target ≤ 120) = floor + {e2e6 - floor:.1f} ms "
          f"({e2e6 / floor:.2f}× the floor)")
    print("per-part server medians (ms):")
    for n, res in ((6, r6), (12, r12)):
        for key in ("beta", "L"):
            parts = ", ".join(f"{k} {v:.1f}" for k, v in res[key]["parts_ms"].items()
                              if k != "total")
            print(f"  n = {n:2d} {key:4s}: {parts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
