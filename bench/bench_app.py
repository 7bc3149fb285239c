"""Benchmark: responsiveness of the browser studio, driven from headless Chromium.

Run: ``.venv/bin/python bench/bench_app.py [--repeats N] [--panels all|core]``

Each studio runs in this process on a free loopback port; Debian's Chromium is
driven by Playwright. A change is made the way a user makes it: the page sets
the text of the β or L typed field (a text input inside a viser form, applied on
Enter), fires its ``input`` event, waits 60 ms (viser's client sends at most one
message per 50 ms, so the text reaches the server first) and submits the form
(Enter).

(a) Server-side redraw time per β or L change, for n = 6 (the prototype) and
    n = 12 (dodeca-x tilted to β = 30°): derivation (``analyse``) + every
    panel's update + flush, from the session's own timings, with a per-panel
    breakdown. Targets: median ≤ 30 ms (n = 6), ≤ 60 ms (n = 12).
Each measurement follows 8 uncounted warm-up changes.

(b) End to end inside the page for n = 6: ``performance.now()`` at the form's
    submit (Enter) → the status line (written last, in the same atomic batch as every
    panel) has changed → the next animation frame has been drawn. Target:
    median ≤ 120 ms.
(b′) Coalescing: a drag of the β slider in the page (40 steps of 0.5° asked for
    at 60 Hz as arrow keys on its thumb, each moving the slider like a drag does;
    typed fields no longer redraw per keystroke; software WebGL in headless
    Chromium slows the page's own event rate) and a burst of 40
    edits 4 ms apart straight into the session: the number of redraws (stale
    values are dropped), whether the last value is drawn and how long after the
    last input (server side).
(a′) The β changes of (a) again with the start design pinned as A (Compare two designs):
    the server redraw with A drawn behind B, as a ratio to (a) — A is derived once per pin,
    so the target is well under 2×.
(c) The floor, measured the same way in the same run: a bare viser server with
    one text input in a form whose submit callback writes an HTML element
    (viser's round trip with a trivial callback).

(d) What the page receives per redraw (issue 21): the messages queued for the tab during each
    measured change (``studio.app.viser_compat.recording``), their count and bytes in viser's
    wire format (before compression), by kind — unpinned and pinned.

Issue 21's summary, each beside the floor: end to end after a change (n = 6, median of the
β and L changes; target floor + 25 ms) and with the start design pinned (β changes; target
floor + 40 ms). ``--rotors 6`` measures the prototype only (the issue's targets are for it);
``--rounds N`` repeats (floor, prototype, floor) N times in the run and judges the median of
the rounds (one round's figure moves by several ms from run to run: in software WebGL the
redraw's frame takes about one display frame more than the floor's, so each change lands on
one side of a vsync or the other).

``--panels core`` leaves out panels registered by other packages (anything not
in ``studio.app.panels`` itself written by the app) to show the app's own share.
"""

from __future__ import annotations

import argparse
import contextlib
import os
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

SEND_MS = 60
"""Wait (ms) between a field's ``input`` event and its form's submit: viser's client
sends at most one message per 50 ms, so the text reaches the server before the submit."""

# The typed field labelled ``label``: viser does not link a text field's <label> to its
# input (no ``htmlFor``), so the input is the one in the label's row.
FIND_FIELD_JS = """
  const lab = [...document.querySelectorAll('label')].find(l => l.textContent === label);
  if (!lab) throw new Error('no field labelled ' + label);
  const input = lab.closest('.mantine-Flex-root')?.querySelector('input');
  if (!input || !input.form) throw new Error('no input in a form for ' + label);
"""

# Runs inside the page: for each value, set the text of the typed field ``label``, fire
# ``input``, wait ``send`` ms, submit its form (Enter) and time from the submit until
# element ``watch`` shows a new ``data-<attr>`` and a frame drew.
MEASURE_JS = """
async ({label, values, watch, attr, pause, send}) => {
""" + FIND_FIELD_JS + """
  const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set;
  const out = [];
  for (const v of values) {
    const old = document.getElementById(watch)?.dataset[attr];
    setter.call(input, String(v));
    input.dispatchEvent(new Event('input', {bubbles: true}));
    await new Promise(r => setTimeout(r, send));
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
    input.form.requestSubmit();
    const t1 = await Promise.race([done, new Promise(r => setTimeout(() => r(NaN), 10000))]);
    out.push(t1 - t0);
    await new Promise(r => setTimeout(r, pause));
  }
  return out;
}
"""


# Runs inside the page: a fast drag of the slider labelled ``label`` — ``steps`` arrow
# keys (one slider step each, as a drag moves it) sent to its thumb every ``every`` ms
# without waiting; returns Date.now() of the last key, the slider's first and last value.
DRAG_JS = """
async ({label, steps, every}) => {
  const lab = [...document.querySelectorAll('label')].find(l => l.textContent === label);
  if (!lab) throw new Error('no slider labelled ' + label);
  const thumb = document.getElementById(lab.htmlFor)?.querySelector('[role=slider]');
  if (!thumb) throw new Error('no slider thumb for ' + label);
  thumb.focus();
  const first = parseFloat(thumb.getAttribute('aria-valuenow'));
  let last = 0;
  for (let i = 0; i < steps; i++) {
    thumb.dispatchEvent(new KeyboardEvent('keydown', {key: 'ArrowRight', code: 'ArrowRight',
                                                      bubbles: true, cancelable: true}));
    last = Date.now();
    await new Promise(r => setTimeout(r, every));
  }
  thumb.blur();
  return {last, first, value: parseFloat(thumb.getAttribute('aria-valuenow'))};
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


def _drag_result(session: Any, inputs: int, last_value: float, renders_before: int,
                 last_input_s: float, started_s: float) -> dict[str, Any]:
    shown = session.state.shown
    record = session.state.records[-1]
    return {"inputs": inputs, "renders": session.state.renders - renders_before,
            "rate_hz": (inputs - 1) / max(last_input_s - started_s, 1e-9),
            "last_applied": shown is not None and shown.airframe.tilt_deg == last_value,
            "lag_ms": 1000 * (record.finished - last_input_s)}


def _measure(page: Any, label: str, values: list[float], watch: str, attr: str) -> list[float]:
    return page.evaluate(MEASURE_JS, {"label": label, "values": values, "watch": watch,
                                      "attr": attr, "pause": PAUSE_MS, "send": SEND_MS})


E2E_TARGET_MS = 25.0
"""Issue 21: end to end within the floor + this (ms)."""
PINNED_TARGET_MS = 40.0
"""Issue 21: end to end with a design pinned within the floor + this (ms)."""


def _sent(messages: list[Any], redraws: int) -> dict[str, Any]:
    """Messages and wire bytes per redraw, by kind."""
    from studio.app.viser_compat import message_bytes

    kinds: dict[str, list[int]] = {}
    for m in messages:
        name = type(m).__name__
        if name == "GuiUpdateMessage":
            name += "." + "/".join(sorted(getattr(m, "updates", {})))
        kinds.setdefault(name, []).append(message_bytes(m))
    per = max(redraws, 1)
    return {"messages": len(messages) / per,
            "kB": sum(sum(v) for v in kinds.values()) / per / 1000,
            "kinds": {k: (len(v) / per, sum(v) / per / 1000) for k, v in
                      sorted(kinds.items(), key=lambda kv: -sum(kv[1]))}}


def _timed_changes(page: Any, session: Any, label: str, values: list[float]) -> dict[str, Any]:
    from studio.app.viser_compat import recording

    first = len(session.timings)
    renders = session.state.renders
    with recording(session.client) as seen:
        e2e = _measure(page, label, values, "studio-status", "hash")
        session.state.wait_shown(timeout=20)
    timings = list(session.timings)[first:]
    return {"server_ms": _median([1000 * t["total"] for t in timings]),
            "parts_ms": {k: _median([1000 * t.get(k, 0.0) for t in timings])
                         for k in timings[0]} if timings else {},
            "e2e_ms": _median(e2e), "count": len(timings),
            "sent": _sent(list(seen), session.state.renders - renders)}


def studio_run(browser: Any, design: Any, repeats: int, panels: Any) -> dict[str, Any]:
    from studio.app.server import StudioServer

    out: dict[str, Any] = {}
    with StudioServer(design, port=0, panels=panels) as server:
        page = _open(browser, server.url, "#studio-status:not([data-seq='0'])")
        session = server.wait_for_sessions(1)[0]
        # Warm-up (not counted): the first redraws compile shaders and fill caches.
        _measure(page, "β exact (°)", _values(design.airframe.tilt_deg, -0.21, WARMUP),
                 "studio-status", "hash")
        session.state.wait_shown(timeout=20)
        for label, key, start, step in (("β exact (°)", "beta", design.airframe.tilt_deg, 0.37),
                                        ("Cross-span L (m)", "L", design.airframe.cross_span_m,
                                         0.0031)):
            out[key] = _timed_changes(page, session, label, _values(start, step, repeats))
        # The same β changes with the start design pinned as A (Compare): A is drawn behind
        # every redraw but derived once, so the redraw should cost about the same.
        session.pin()
        session.state.wait_shown(timeout=20)
        out["beta_pinned"] = _timed_changes(page, session, "β exact (°)",
                                            _values(design.airframe.tilt_deg, 0.37, repeats))
        session.unpin()
        session.state.wait_shown(timeout=20)
        # A fast drag of the β slider in the page: 40 steps asked for at 60 Hz.
        steps = 40
        renders = session.state.renders
        t0 = time.time()
        drag = page.evaluate(DRAG_JS, {"label": "Tilt β (°)", "steps": steps, "every": 16})
        session.state.wait_shown(timeout=20)
        time.sleep(0.5)  # a value still in viser's 50 ms send window
        session.state.wait_shown(timeout=20)
        out["drag"] = _drag_result(session, steps, drag["value"], renders, drag["last"] / 1000,
                                   t0)
        out["drag"]["span_deg"] = (drag["first"], drag["value"])
        # A burst straight into the session (faster than any redraw): 40 edits, 4 ms apart.
        values = _values(design.airframe.tilt_deg + 10, 0.25, 40)
        renders = session.state.renders
        t0 = time.time()
        for v in values:
            session.edit("airframe", tilt_deg=v, key="bench.burst")
            time.sleep(0.004)
        last = time.time()
        session.state.wait_shown(timeout=20)
        out["burst"] = _drag_result(session, len(values), values[-1], renders, last, t0)
        page.close()
    return out


def floor_run(browser: Any, repeats: int) -> float:
    import viser

    with contextlib.redirect_stdout(sys.stderr):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        with client.gui.add_form(None) as form:
            text = client.gui.add_text("ping", "0")
        echo = client.gui.add_html("<span id='echo' data-v='0'>0</span>")

        @form.on_submit
        def _(event: Any) -> None:
            echo.content = f"<span id='echo' data-v='{text.value}'>{text.value}</span>"
            client.flush()

    try:
        page = _open(browser, f"http://127.0.0.1:{server.get_port()}", "#echo")
        _measure(page, "ping", _values(-100.0, 1.0, WARMUP), "echo", "v")
        e2e = _measure(page, "ping", _values(0.0, 1.0, repeats), "echo", "v")
        page.close()
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            server.stop()
    return _median(e2e)


def _issue21_round(floor_before: float, res: dict[str, Any],
                   floor_after: float) -> tuple[float, float, float]:
    """(floor, end to end − floor, pinned − floor) of one round (ms), n = 6."""
    floor = _median([floor_before, floor_after])
    e2e = _median([res["beta"]["e2e_ms"], res["L"]["e2e_ms"]])
    return floor, e2e - floor, res["beta_pinned"]["e2e_ms"] - floor


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30, help="changes per measurement")
    parser.add_argument("--panels", choices=("all", "core"), default="all",
                        help="all registered panels (default) or only the app's own")
    parser.add_argument("--rotors", choices=("6", "6,12"), default="6,12",
                        help="designs measured: the prototype (6) or also dodeca-x (12)")
    parser.add_argument("--rounds", type=int, default=1, metavar="N",
                        help="issue 21's figures from N rounds (floor, prototype, floor) in "
                             "one run: each round and their median (one round's median of "
                             "changes moves by several ms from run to run)")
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
    load_before = os.getloadavg()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        floor_before = floor_run(browser, args.repeats)
        r6 = studio_run(browser, hexa, args.repeats, panels)
        r12 = studio_run(browser, dodeca, args.repeats, panels) if "12" in args.rotors else None
        floor_after = floor_run(browser, args.repeats)
        rounds = [_issue21_round(floor_before, r6, floor_after)]
        for _ in range(args.rounds - 1):
            before = floor_run(browser, args.repeats)
            again = studio_run(browser, hexa, args.repeats, panels)
            rounds.append(_issue21_round(before, again, floor_run(browser, args.repeats)))
        browser.close()
    floor = _median([floor_before, floor_after])
    load_after = os.getloadavg()
    print(f"studio app benchmark ({args.repeats} changes each; panels: "
          f"{', '.join(n.split(':')[1] for n in names)})")
    print(f"load average (1/5/15 min) {' / '.join(f'{x:.2f}' for x in load_before)} before, "
          f"{' / '.join(f'{x:.2f}' for x in load_after)} after ({os.cpu_count()} cores)")
    print(f"{'':24s}{'server ms':>11s}{'target':>8s}{'end-to-end ms':>15s}")
    runs = [(6, r6)] + ([(12, r12)] if r12 is not None else [])
    for n, res, target in [(n, r, t) for (n, r), t in zip(runs, (30, 60), strict=False)]:
        for key in ("beta", "L"):
            r = res[key]
            e2e = f"{r['e2e_ms']:15.1f}"
            print(f"n = {n:2d}, change of {key:5s}  {r['server_ms']:9.1f}{target:8d}{e2e}")
    for n, res in runs:
        pinned, plain = res["beta_pinned"], res["beta"]
        print(f"n = {n:2d}, β with A pinned {pinned['server_ms']:9.1f} ms server "
              f"({pinned['server_ms'] / plain['server_ms']:.2f}× unpinned, target < 2×), "
              f"end to end {pinned['e2e_ms']:.1f} ms")
    for n, res in runs:
        for kind, what in (("drag", "slider drag"), ("burst", "server burst")):
            d = res[kind]
            span = (f" (β {d['span_deg'][0]:g}° → {d['span_deg'][1]:g}°)"
                    if "span_deg" in d else "")
            unit = "β slider steps" if kind == "drag" else "β values"
            print(f"{what:12s} n = {n:2d}: {d['inputs']} {unit} at {d['rate_hz']:.0f} Hz{span} -> "
                  f"{d['renders']} redraws; last value "
                  f"{'drawn' if d['last_applied'] else 'NOT drawn'} {d['lag_ms']:.0f} ms "
                  "after the last input")
    print(f"floor: viser round trip, trivial callback: {floor:.1f} ms "
          f"(before {floor_before:.1f}, after {floor_after:.1f})")
    e2e6 = _median([r6["beta"]["e2e_ms"], r6["L"]["e2e_ms"]])
    pin6 = r6["beta_pinned"]["e2e_ms"]
    print(f"end-to-end n = 6: {e2e6:.1f} ms (target ≤ 120) = floor + {e2e6 - floor:.1f} ms "
          f"({e2e6 / floor:.2f}× the floor)")
    print("issue 21 (n = 6, in the browser, beside the floor):")
    for what, value, target in (("end to end", e2e6, E2E_TARGET_MS),
                                ("pinned", pin6, PINNED_TARGET_MS)):
        over = value - floor - target
        verdict = "met" if over <= 0 else f"MISSED by {over:.1f} ms"
        print(f"  floor {floor:6.1f} ms | {what:10s} {value:6.1f} ms = floor + "
              f"{value - floor:5.1f} ms (target floor + {target:.0f}: {verdict})")
    if len(rounds) > 1:
        print(f"issue 21 over {len(rounds)} rounds (floor | end to end − floor | pinned − floor, "
              "ms):")
        for k, (f, e, pin) in enumerate(rounds, 1):
            print(f"  round {k}: {f:6.1f} | {e:+6.1f} | {pin:+6.1f}")
        med_e = _median([r[1] for r in rounds])
        med_p = _median([r[2] for r in rounds])
        for what, value, target in (("end to end", med_e, E2E_TARGET_MS),
                                    ("pinned", med_p, PINNED_TARGET_MS)):
            verdict = "met" if value <= target else f"MISSED by {value - target:.1f} ms"
            spread = [r[1 if what == "end to end" else 2] for r in rounds]
            print(f"  median {what:10s}: floor + {value:5.1f} ms (rounds {min(spread):+.1f} … "
                  f"{max(spread):+.1f}; target floor + {target:.0f}: {verdict})")
    print("what the page receives per redraw (n = 6; bytes in viser's wire format, before "
          "compression):")
    for key, what in (("beta", "β change"), ("L", "L change"), ("beta_pinned", "β, pinned")):
        sent = r6[key]["sent"]
        top = ", ".join(f"{k} {c:.1f}×/{kb:.1f} kB" for k, (c, kb) in
                        list(sent["kinds"].items())[:6])
        print(f"  {what:10s}: {sent['messages']:5.1f} messages, {sent['kB']:6.1f} kB ({top})")
    print("per-part server medians (ms):")
    for n, res in runs:
        for key in ("beta", "L", "beta_pinned"):
            parts = ", ".join(f"{k} {v:.1f}" for k, v in res[key]["parts_ms"].items()
                              if k != "total")
            print(f"  n = {n:2d} {key:4s}: {parts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
