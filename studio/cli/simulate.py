"""``studio simulate DESIGN --scenario NAME [--out DIR] [--duration S]``: fly a scenario.

Writes ``<name>.csv`` (time series), ``<name>.json`` (summary) and ``<name>.html``
(interactive plots) into DIR, each atomically. Exit codes: 0 passed, 1 the run
diverged or missed its criterion (files are still written), 2 bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from studio.design import load
from studio.files import write_atomic
from studio.scenarios import SCENARIOS, ScenarioError, run_scenario, scenario_names


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a number of seconds > 0")
    return value


def _step(text: str) -> float:
    value = _positive(text)
    if value > 0.02:
        raise argparse.ArgumentTypeError(f"{text!r}: the step must be at most 0.02 s")
    return value


def register(sub: Any) -> None:
    """Add the ``simulate`` sub-command."""
    listing = "\n".join(f"  {s.name:<20} {s.title} (default {s.default_duration_s:g} s)"
                        for s in SCENARIOS.values())
    parser = sub.add_parser(
        "simulate", help="fly a scenario (CSV, JSON summary, HTML plots)",
        description="Fly DESIGN through a named scenario with the studio's plant and "
                    "controllers.", epilog="scenarios:\n" + listing,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("design", metavar="DESIGN", help="preset name or path to a .toml design")
    parser.add_argument("--scenario", required=True, choices=scenario_names(), metavar="NAME",
                        help="one of: " + ", ".join(scenario_names()))
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder (default: sim-<design>-<scenario>)")
    parser.add_argument("--duration", metavar="S", type=_positive, default=None,
                        help="simulated time in seconds (default: the scenario's)")
    parser.add_argument("--dt", metavar="S", type=_step, default=1e-3,
                        help="integration step in seconds (default 0.001, i.e. 1 kHz)")
    parser.add_argument("--no-plots", action="store_true", help="skip the HTML plots")
    parser.set_defaults(func=run)


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "-" for c in text.strip())
    return keep.strip("-") or "design"


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from tqdm import tqdm

    from studio.scenarios.output import csv_text, plots_html, summary_json

    design = load(args.design)
    out = Path(args.out) if args.out else Path(f"sim-{_slug(design.name)}-{args.scenario}")
    if out.exists() and not out.is_dir():
        print(f"studio simulate: --out {out}: exists and is not a folder", file=sys.stderr)
        return 2
    bar = tqdm(total=1000, desc=f"{args.scenario} {design.name}", file=sys.stderr,
               unit="‰", leave=False, disable=None)

    def progress(fraction: float) -> None:
        bar.update(int(fraction * 1000) - bar.n)

    try:
        result = run_scenario(design, args.scenario, duration_s=args.duration, dt_s=args.dt,
                              progress=progress)
    except ScenarioError as exc:
        bar.close()
        print(f"studio simulate: {exc}", file=sys.stderr)
        print("valid scenarios: " + ", ".join(scenario_names()), file=sys.stderr)
        return 2
    finally:
        bar.close()
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{_slug(design.name)}-{args.scenario}"
    files = [(out / f"{stem}.csv", csv_text(result.sim)), (out / f"{stem}.json",
                                                          summary_json(result))]
    if not args.no_plots:
        files.append((out / f"{stem}.html", plots_html(result)))
    for path, text in files:
        write_atomic(path, text)
    s = result.summary
    sim = result.sim
    print(f"{args.scenario} on {design.name} ({sim.mode}): {sim.steps} steps of "
          f"{sim.dt_s * 1e3:g} ms in {sim.wall_time_s:.2f} s ({sim.steps_per_s:,.0f} steps/s)")
    print(f"  peak rotor speed {max(s['peak_rotor_speed_rad_s']):.1f} rad/s "
          f"(limit {s['max_speed_rad_s']:g}), mixer saturated {100 * s['saturation_fraction']:.1f}"
          f" % of steps")
    for path, _ in files:
        print(f"  wrote {path}")
    if sim.failure:
        print(f"studio simulate: FAILED: {sim.failure} (partial results written)", file=sys.stderr)
        return 1
    if not result.passed:
        print(f"studio simulate: criterion not met: {result.criterion}", file=sys.stderr)
        return 1
    print(f"  PASSED: {result.criterion}")
    return 0
