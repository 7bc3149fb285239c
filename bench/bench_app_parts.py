"""Benchmark: where the end-to-end time of one typed change goes (β exact, n = 6).

Run: ``.venv/bin/python bench/bench_app_parts.py [--repeats N] [--ablate] [--profile]``

Drives the page like ``bench/bench_app.py`` (same Chromium flags, same submit of the
β typed field) and splits each change into parts, measured in the same run:

- server (perf_counter, in this process, by wrapping viser and the session — no file
  under ``studio/`` is changed): submit message received → ``Session.propose`` on the
  thread pool (derive + widget sync) → render worker (analysis + panels + flush) →
  each message window handed to the websocket (messages per window, by type);
- page (``performance.now()``): submit → first websocket frame → last frame before the
  status line changed → status line changed (React commit seen by a MutationObserver)
  → next animation frame drawn; frames and bytes received per change (a WebSocket hook
  installed with ``page.add_init_script``); Chrome's own counters (CDP
  ``Performance.getMetrics``: script, layout, style time) per change;
- ``--ablate``: the same e2e with all panels, with each panel left out in turn, and with
  no panel at all, to attribute the page's cost to panels;
- ``--profile``: a CDP CPU profile of the page during the changes (self time by
  function/URL, top entries).

The machine is shared: compare ratios within one run; medians are printed.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from app_server_probes import PROBE, install_probes, split_server
from bench_app import (
    CHROMIUM,
    FIND_FIELD_JS,
    FLAGS,
    PAUSE_MS,
    SEND_MS,
    WARMUP,
    _values,
)

LABEL = "β exact (°)"

# Records every websocket frame the page receives (time, bytes) in window.__wsFrames.
WS_HOOK_JS = """
(() => {
  window.__wsFrames = [];
  const Orig = window.WebSocket;
  window.WebSocket = function (...args) {
    const ws = new Orig(...args);
    ws.addEventListener('message', (e) => {
      const n = e.data && (e.data.byteLength ?? e.data.size ?? e.data.length) || 0;
      window.__wsFrames.push([performance.now(), n]);
    });
    return ws;
  };
  window.WebSocket.prototype = Orig.prototype;
  Object.assign(window.WebSocket, {CONNECTING: 0, OPEN: 1, CLOSING: 2, CLOSED: 3});
  // viser may receive in a Worker that posts decoded batches to the page: count those.
  window.__workerMsgs = [];
  const OrigWorker = window.Worker;
  if (OrigWorker) {
    window.Worker = function (...args) {
      const w = new OrigWorker(...args);
      w.addEventListener('message', (e) => {
        let n = 0;
        try { n = JSON.stringify(e.data, (k, v) => ArrayBuffer.isView(v) ? v.byteLength : v)
                  .length; } catch (err) {}
        window.__workerMsgs.push([performance.now(), n]);
      });
      return w;
    };
    window.Worker.prototype = OrigWorker.prototype;
  }
  window.__longTasks = [];
  try {
    new PerformanceObserver((l) => { for (const e of l.getEntries())
      window.__longTasks.push([e.startTime, e.duration]); })
      .observe({type: 'longtask', buffered: true});
  } catch (e) {}
})();
"""

# Like bench_app.MEASURE_JS, but returns for each change: t0 (submit), tm (status line
# changed, seen by the MutationObserver), t1 (next animation frame).
MEASURE_PARTS_JS = """
async ({label, values, watch, attr, pause, send}) => {
""" + FIND_FIELD_JS + """
  const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set;
  const out = [];
  for (const v of values) {
    const old = document.getElementById(watch)?.dataset[attr];
    setter.call(input, String(v));
    input.dispatchEvent(new Event('input', {bubbles: true}));
    await new Promise(r => setTimeout(r, send));
    let tm = NaN;
    const done = new Promise(resolve => {
      const obs = new MutationObserver(() => {
        const e = document.getElementById(watch);
        if (e && e.dataset[attr] !== old) {
          obs.disconnect();
          tm = performance.now();
          requestAnimationFrame(() => resolve(performance.now()));
        }
      });
      obs.observe(document.body, {childList: true, subtree: true, attributes: true});
    });
    const t0 = performance.now();
    input.form.requestSubmit();
    const t1 = await Promise.race([done, new Promise(r => setTimeout(() => r(NaN), 10000))]);
    out.push([t0, tm, t1]);
    await new Promise(r => setTimeout(r, pause));
  }
  return out;
}
"""


# -- page side ------------------------------------------------------------------------


def _median(xs: list[float]) -> float:
    xs = [x for x in xs if x == x]
    return statistics.median(xs) if xs else float("nan")


IDLE_FRAMES_JS = """
async () => {
  const ts = [];
  await new Promise(done => { const f = t => { ts.push(t); ts.length < 61 ?
    requestAnimationFrame(f) : done(); }; requestAnimationFrame(f); });
  const d = ts.slice(1).map((t, i) => t - ts[i]).sort((a, b) => a - b);
  return d[Math.floor(d.length / 2)];
}
"""
"""Median interval (ms) between animation frames with nothing changing (60 frames)."""

HIDE_CANVAS_CSS = "canvas{display:none!important}"
"""Injected for the ``no canvas`` variants: the three.js canvas is not drawn."""


def _metrics(cdp: Any) -> dict[str, float]:
    return {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}


def measure(page: Any, cdp: Any, values: list[float], *, profile: bool = False
            ) -> dict[str, Any]:
    """Changes of β in the page; per-change parts (ms) and per-change Chrome counters."""
    page.evaluate("() => { window.__wsFrames.length = 0; window.__longTasks.length = 0;"
                  " window.__workerMsgs.length = 0; }")
    PROBE.clear()
    PROBE.on = True
    before = _metrics(cdp)
    if profile:
        cdp.send("Profiler.enable")
        cdp.send("Profiler.setSamplingInterval", {"interval": 200})
        cdp.send("Profiler.start")
    rows = page.evaluate(MEASURE_PARTS_JS, {"label": LABEL, "values": values,
                                            "watch": "studio-status", "attr": "hash",
                                            "pause": PAUSE_MS, "send": SEND_MS})
    prof = cdp.send("Profiler.stop")["profile"] if profile else None
    after = _metrics(cdp)
    PROBE.on = False
    frames = page.evaluate("() => window.__wsFrames.length ? window.__wsFrames"
                           " : window.__workerMsgs")
    long_tasks = page.evaluate("() => window.__longTasks")
    n = len(values)
    per: list[dict[str, float]] = []
    for t0, tm, t1 in rows:
        mine = [f for f in frames if t0 <= f[0] <= tm]
        later = [f for f in frames if tm < f[0] <= t0 + PAUSE_MS + 50]
        lt = [d for s, d in long_tasks if t0 <= s <= t1]
        per.append({
            "e2e": t1 - t0, "to_commit": tm - t0, "commit_to_frame": t1 - tm,
            "first_frame": (mine[0][0] - t0) if mine else float("nan"),
            "last_frame": (mine[-1][0] - t0) if mine else float("nan"),
            "last_frame_to_commit": (tm - mine[-1][0]) if mine else float("nan"),
            "frames": len(mine), "kbytes": sum(f[1] for f in mine) / 1024,
            "frames_after": len(later), "longtask_ms": sum(lt),
        })
    keys = ("ScriptDuration", "LayoutDuration", "RecalcStyleDuration", "TaskDuration",
            "LayoutCount", "RecalcStyleCount")
    chrome = {k: (after.get(k, 0) - before.get(k, 0)) / n * (1000 if "Duration" in k else 1)
              for k in keys}
    idle = page.evaluate(IDLE_FRAMES_JS)
    return {"page": per, "server": split_server(PROBE.events), "chrome": chrome,
            "profile": prof, "idle_frame": idle,
            "queued": [e for e in PROBE.events if e[1] == "queue"]}


TRACE_CATEGORIES = "devtools.timeline,disabled-by-default-devtools.timeline,v8,blink,gpu"


def traced(browser: Any, run: Any) -> dict[str, float]:
    """Run ``run(page_hook)`` under a Chrome trace; main-thread ms by event name."""
    import json

    browser.start_tracing(categories=TRACE_CATEGORIES.split(","))
    changes = run()
    raw = json.loads(browser.stop_tracing())
    events = raw["traceEvents"] if isinstance(raw, dict) else raw
    main = {(e["pid"], e["tid"]) for e in events
            if e.get("name") == "thread_name" and e.get("args", {}).get("name") ==
            "CrRendererMain"}
    totals: dict[str, float] = collections.defaultdict(float)
    for e in events:
        if e.get("ph") == "X" and (e.get("pid"), e.get("tid")) in main:
            totals[e["name"]] += e.get("dur", 0) / 1000 / changes
    return totals


def top_self_time(profile: dict[str, Any], limit: int = 15) -> list[tuple[float, str]]:
    """(self ms, function @ url:line) of the profile's heaviest functions."""
    nodes = {n["id"]: n for n in profile["nodes"]}
    deltas = profile.get("timeDeltas", [])
    self_us: dict[int, float] = collections.defaultdict(float)
    for sid, dt in zip(profile.get("samples", []), deltas, strict=False):
        self_us[sid] += dt
    by_fn: dict[str, float] = collections.defaultdict(float)
    for nid, us in self_us.items():
        cf = nodes[nid]["callFrame"]
        url = cf.get("url", "").rsplit("/", 1)[-1][:30]
        name = f"{cf.get('functionName') or '(anon)'} @ {url}:{cf.get('lineNumber', 0)}:" \
               f"{cf.get('columnNumber', 0)}"
        by_fn[name] += us / 1000
    return sorted(((v, k) for k, v in by_fn.items()), reverse=True)[:limit]


def _open(context: Any, url: str, ready: str) -> Any:
    page = context.new_page()
    page.goto(url)
    page.wait_for_selector(ready, timeout=120_000)
    close = page.locator(".mantine-Notification-root button")
    if close.count():
        with contextlib.suppress(Exception):
            close.first.click(timeout=3000)
    time.sleep(1.0)
    return page


def run_config(browser: Any, design: Any, panels: list[Any], repeats: int, *,
               profile: bool = False, hide_canvas: bool = False) -> dict[str, Any]:
    from studio.app.server import StudioServer

    with StudioServer(design, port=0, panels=panels) as server:
        context = browser.new_context(viewport={"width": 1600, "height": 1000})
        context.add_init_script(WS_HOOK_JS)
        page = _open(context, server.url, "#studio-status:not([data-seq='0'])")
        if hide_canvas:
            page.add_style_tag(content=HIDE_CANVAS_CSS)
        cdp = context.new_cdp_session(page)
        cdp.send("Performance.enable")
        session = server.wait_for_sessions(1)[0]
        measure(page, cdp, _values(design.airframe.tilt_deg, -0.21, WARMUP))
        session.state.wait_shown(timeout=20)
        res = measure(page, cdp, _values(design.airframe.tilt_deg, 0.37, repeats),
                      profile=profile)
        session.state.wait_shown(timeout=20)
        res["timings"] = list(session.timings)[-repeats:]
        page.close()
        context.close()
    return res


def floor_config(browser: Any, repeats: int, *, hide_canvas: bool = False) -> dict[str, Any]:
    """bench_app's floor (one text field in a form, submit writes an HTML element) with
    the same page-side split."""
    import viser

    with contextlib.redirect_stdout(sys.stderr):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        with client.gui.add_form(None) as form:
            text = client.gui.add_text(LABEL, "0")
        echo = client.gui.add_html("<span id='studio-status' data-hash='0'>0</span>")

        @form.on_submit
        def _(event: Any) -> None:
            echo.content = f"<span id='studio-status' data-hash='{text.value}'>x</span>"
            client.flush()

    try:
        context = browser.new_context(viewport={"width": 1600, "height": 1000})
        context.add_init_script(WS_HOOK_JS)
        page = _open(context, f"http://127.0.0.1:{server.get_port()}", "#studio-status")
        if hide_canvas:
            page.add_style_tag(content=HIDE_CANVAS_CSS)
        cdp = context.new_cdp_session(page)
        cdp.send("Performance.enable")
        measure(page, cdp, _values(-100.0, 1.0, WARMUP))
        res = measure(page, cdp, _values(0.0, 1.0, repeats))
        page.close()
        context.close()
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            server.stop()
    return res


def summarise(res: dict[str, Any]) -> dict[str, float]:
    page, server = res["page"], res["server"]
    out = {k: _median([p[k] for p in page]) for k in page[0]}
    for k in ("propose", "derive", "sync", "render", "render_start_ms", "render_end_ms",
              "first_window_ms", "last_window_ms", "windows", "messages", "refresh_count",
              "propose_start_ms"):
        out["srv_" + k] = _median([float(s.get(k, float("nan"))) for s in server])
    out.update({"chr_" + k: v for k, v in res["chrome"].items()})
    out["idle_frame"] = res["idle_frame"]
    return out


def _types(res: dict[str, Any]) -> str:
    total: collections.Counter[str] = collections.Counter()
    for s in res["server"]:
        total.update(s["types"])
    n = max(len(res["server"]), 1)
    return ", ".join(f"{k} {v / n:.1f}" for k, v in total.most_common(12))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="changes per configuration")
    parser.add_argument("--ablate", action="store_true",
                        help="also leave out each panel in turn (slow)")
    parser.add_argument("--only", default="",
                        help="comma-separated panel class names to leave out (with --ablate)")
    parser.add_argument("--groups", type=int, default=0, metavar="ROUNDS",
                        help="leave out groups of panels (plots, HTML, scene), interleaved "
                             "over ROUNDS rounds")
    parser.add_argument("--group", action="append", default=[], metavar="NAME=Cls+Cls",
                        help="with --groups: a group of panel classes to leave out "
                             "(repeatable; default: uPlot, HTML and scene groups)")
    parser.add_argument("--trace", action="store_true",
                        help="Chrome trace of floor vs all panels: main-thread time by event")
    parser.add_argument("--profile", action="store_true", help="CDP CPU profile of the page")
    args = parser.parse_args()
    if not Path(CHROMIUM).exists():
        print(f"bench_app_parts: {CHROMIUM} not found", file=sys.stderr)
        return 1
    from playwright.sync_api import sync_playwright

    from studio.app.panels import load_panels
    from studio.design import load

    install_probes()
    panels = load_panels()
    hexa = load("prototype")
    load_before = os.getloadavg()
    results: dict[str, dict[str, Any]] = {}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        results["floor"] = floor_config(browser, args.repeats)
        results["all panels"] = run_config(browser, hexa, panels, args.repeats,
                                           profile=args.profile)
        results["floor, no canvas"] = floor_config(browser, args.repeats, hide_canvas=True)
        results["all panels, no canvas"] = run_config(browser, hexa, panels, args.repeats,
                                                      hide_canvas=True)
        if args.ablate:
            results["no panels"] = run_config(browser, hexa, [], args.repeats)
            only = {s for s in args.only.split(",") if s}
            for cls in panels:
                if only and cls.__name__ not in only:
                    continue
                rest = [c for c in panels if c is not cls]
                results[f"- {cls.__name__}"] = run_config(browser, hexa, rest, args.repeats)
            results["all panels (again)"] = run_config(browser, hexa, panels, args.repeats)
        if args.groups:
            by_name = {c.__name__: c for c in panels}
            groups = {"- uPlot (Efficiency)": {"EfficiencyPanel"},
                      "- HTML (Readouts,Demo,Share,Manip)": {
                          "ReadoutsPanel", "DemonstratorPanel", "SharePanel",
                          "ManipulatorPanel"},
                      "- scene (Airframe,Constraints)": {"AirframePanel", "ConstraintsPanel"}}
            if args.group:
                groups = {"- " + g.split("=")[0]: set(g.split("=")[1].split("+"))
                          for g in args.group}
            rounds: dict[str, list[dict[str, Any]]] = collections.defaultdict(list)
            for _ in range(args.groups):
                rounds["g: floor"].append(floor_config(browser, args.repeats))
                rounds["g: all panels"].append(run_config(browser, hexa, panels, args.repeats))
                for gname, left_out in groups.items():
                    rest = [c for n, c in by_name.items() if n not in left_out]
                    rounds["g: " + gname].append(run_config(browser, hexa, rest, args.repeats))
                rounds["g: no panels"].append(run_config(browser, hexa, [], args.repeats))
            for gname, runs in rounds.items():
                merged = {"page": [p for r in runs for p in r["page"]],
                          "server": [s for r in runs for s in r["server"]],
                          "chrome": {k: _median([r["chrome"][k] for r in runs])
                                     for k in runs[0]["chrome"]},
                          "idle_frame": _median([r["idle_frame"] for r in runs]),
                          "e2e_by_round": [summarise(r)["e2e"] for r in runs]}
                results[gname] = merged
        if args.trace:
            t_floor = traced(browser, lambda: (floor_config(browser, args.repeats),
                                               args.repeats)[1])
            t_all = traced(browser, lambda: (run_config(browser, hexa, panels, args.repeats),
                                             args.repeats)[1])
            t_noair = traced(browser, lambda: (run_config(
                browser, hexa, [c for c in panels if c.__name__ != "AirframePanel"],
                args.repeats), args.repeats)[1])
            names = sorted(set(t_floor) | set(t_all), key=lambda k: -(t_all.get(k, 0)))
            print("main-thread ms per change (whole run incl. warm-up and pauses), by trace "
                  "event: floor / all panels / all but Airframe")
            for k in names[:30]:
                print(f"  {k:40s} {t_floor.get(k, 0):8.1f} {t_all.get(k, 0):8.1f} "
                      f"{t_noair.get(k, 0):8.1f}")
        browser.close()
    load_after = os.getloadavg()
    print(f"bench_app_parts: β exact changes, n = 6, {args.repeats} per configuration; medians")
    print(f"load average {' / '.join(f'{x:.2f}' for x in load_before)} before, "
          f"{' / '.join(f'{x:.2f}' for x in load_after)} after ({os.cpu_count()} cores)")
    cols = [("e2e", "e2e"), ("first_frame", "1st frame"), ("last_frame", "last frame"),
            ("last_frame_to_commit", "frame→commit"), ("commit_to_frame", "commit→rAF"),
            ("frames", "frames"), ("kbytes", "kB"), ("srv_propose", "propose"),
            ("srv_derive", "derive"), ("srv_sync", "sync"), ("srv_render_start_ms", "rend@"),
            ("srv_render", "render"), ("srv_last_window_ms", "lastwin@"),
            ("srv_windows", "windows"), ("srv_messages", "msgs"),
            ("chr_ScriptDuration", "script"), ("chr_LayoutDuration", "layout"),
            ("chr_RecalcStyleDuration", "style"), ("chr_TaskDuration", "task"),
            ("longtask_ms", "longtasks"), ("idle_frame", "idle frame")]
    print(f"{'configuration':26s}" + "".join(f"{h:>11s}" for _, h in cols))
    for name, res in results.items():
        s = summarise(res)
        print(f"{name:26s}" + "".join(f"{s.get(k, float('nan')):11.1f}" for k, _ in cols))
    print("times in ms; page: from submit (1st/last frame = websocket frames received before "
          "the status line changed); server: from the submit's arrival (rend@ = render start, "
          "lastwin@ = last window handed to the socket); script/layout/style/task: Chrome "
          "CDP counters per change")
    for name, res in results.items():
        if "e2e_by_round" in res:
            print(f"{name}: e2e median per round " +
                  ", ".join(f"{x:.1f}" for x in res["e2e_by_round"]))
    for name in ("floor", "all panels"):
        print(f"messages per change ({name}): {_types(results[name])}")
    queued: collections.Counter[tuple[str, str]] = collections.Counter()
    qbytes: collections.Counter[tuple[str, str]] = collections.Counter()
    res = results["all panels"]
    n = max(len(res["page"]), 1)
    for _t, _kind, data in res["queued"]:
        queued[data[:2]] += 1
        qbytes[data[:2]] += data[2]
    print("messages queued per change in 'all panels', by step (count, encoded bytes):")
    for (owner, name), c in sorted(queued.items(), key=lambda kv: -qbytes[kv[0]]):
        print(f"  {owner:20s} {name:60s} {c / n:5.1f} {qbytes[owner, name] / n:8.0f} B")
    timings = results["all panels"]["timings"]
    if timings:
        parts = {k: _median([1000 * t.get(k, 0.0) for t in timings]) for k in timings[0]}
        print("server redraw parts (ms): " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))
    prof = results["all panels"].get("profile")
    if prof:
        print("page CPU profile, self time over all measured changes (ms):")
        for ms, name in top_self_time(prof, 25):
            print(f"  {ms:8.1f}  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
