"""Benchmark: the wrench → rotor speeds demonstrator's redraw, server side.

Run: ``.venv/bin/python bench/bench_demonstrator.py [--repeats N]``

A studio server in this process with every registered panel and one headless viser
client (the raw-websocket client of the tests, no browser). For n = 6 (the prototype)
and n = 12 it moves the demonstrator's wrench ``--repeats`` times the way a slider
does (:meth:`DemonstratorPanel.set_wrench`: ω² = A⁺·w, the verdict, the speed bars,
n thrust arrows, the force and torque arrows, the other sliders, one flush) and
prints the median and 95th percentile wall time against the 15 ms budget; then 30
β changes, with the demonstrator's and the Learn tab's share of each page redraw.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BUDGET_MS = 15.0
"""Server-side budget of one demonstrator redraw (ms)."""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=300)
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    from studio.app.panels.demonstrator import DemonstratorPanel
    from studio.app.server import StudioServer
    from studio.design import load_preset, with_changes
    from tests.app.fake_client import FakeClient

    for n in (6, 12):
        design = with_changes(load_preset("prototype"), "airframe", rotor_count=n)
        server = StudioServer(design, host="127.0.0.1", port=0)
        client = FakeClient(server.url)
        try:
            (session,) = server.wait_for_sessions(1)
            session.state.wait_shown(timeout=60)
            demo = next(p for p in session.panels if isinstance(p, DemonstratorPanel))
            walls = []
            for i in range(args.repeats):
                w = np.array(demo.wrench)
                w[1], w[5] = (i % 40) * 0.2, (i % 17) * 0.05
                t0 = time.perf_counter()
                demo.set_wrench(w)
                walls.append(1e3 * (time.perf_counter() - t0))
            for beta in np.linspace(20.0, 40.0, 30):
                session.edit("airframe", tilt_deg=float(beta))
                session.state.wait_shown(timeout=30)
            last = list(session.timings)[-30:]
            share = {k: 1e3 * statistics.median(t.get(k, 0.0) for t in last)
                     for k in ("DemonstratorPanel", "LearnPanel", "SharePanel", "total")}
            p95 = float(np.percentile(walls, 95))
            print(f"n = {n:2d}: slider redraw median {statistics.median(walls):.2f} ms, "
                  f"p95 {p95:.2f} ms (budget {BUDGET_MS:g} ms); per β change: demonstrator "
                  f"{share['DemonstratorPanel']:.2f} ms, Learn {share['LearnPanel']:.3f} ms, "
                  f"Share {share['SharePanel']:.2f} ms of {share['total']:.1f} ms")
        finally:
            client.close()
            server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
