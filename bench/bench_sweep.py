"""Benchmark of the sweep engine (not part of the test suite).

1. Designs per second of :func:`studio.sweep.batch.evaluate` (every metric but the two
   per-design ones, :data:`studio.analysis.metrics.SLOW_METRICS`) against a loop over
   ``analyse()`` and a loop over ``design_metrics()`` on the same random designs, per
   rotor count, in the same run.
2. The full symmetric sweep n ∈ {4, 6, 8, 10, 12} × β 0–89.5° step 0.5° × L 0.4–1.2 m
   step 0.01 m × both s_α × both q1 (291,600 designs) on ``--workers`` processes (default
   2) and, for the single-core rate, a 1/8 slice of it in this process.

    .venv/bin/python bench/bench_sweep.py [--workers 2] [--dask ADDRESS] [--loop 60]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from studio.analysis.metrics import design_metrics
from studio.analysis.summary import analyse
from studio.design import load, with_changes
from studio.sweep.batch import design_of, evaluate, symmetric
from studio.sweep.runner import run

BASE = with_changes(load("prototype"), manipulator=None, name="prototype-no-arm")


def _clear_caches() -> None:
    from studio.allocation import allocation
    from studio.analysis import efficiency, wrench_set
    from studio.geometry import rotor_geometry

    for f in (analyse, design_metrics, allocation, rotor_geometry, wrench_set.wrench_set,
              wrench_set.force_projection, efficiency.efficiency):
        f.cache_clear()


def rates(loop_count: int) -> None:
    print("designs/s by rotor count (random β, L, s_α, q1; no arm)")
    print(f"{'n':>3} {'batch':>10} {'analyse() loop':>15} {'ratio':>7} "
          f"{'design_metrics loop':>20} {'ratio':>7}")
    rng = np.random.default_rng(0)
    tot_batch = tot_loop_a = tot_loop_m = 0.0
    for n in (4, 6, 8, 10, 12):
        size = 20_000
        c = symmetric(n, rng.uniform(0, 89.5, size), rng.uniform(0.4, 1.2, size),
                      rng.choice([-1, 1], size), rng.choice([-1, 1], size))
        evaluate(BASE, c.take(slice(0, 8)), slow=set())  # compile/warm
        t = time.perf_counter()
        evaluate(BASE, c, slow=set())
        batch = size / (time.perf_counter() - t)
        designs = [design_of(BASE, c, i) for i in range(loop_count)]
        _clear_caches()
        t = time.perf_counter()
        for d in designs:
            analyse(d)
        loop_a = loop_count / (time.perf_counter() - t)
        _clear_caches()
        t = time.perf_counter()
        for d in designs:
            design_metrics(d)
        loop_m = loop_count / (time.perf_counter() - t)
        tot_batch += 1 / batch
        tot_loop_a += 1 / loop_a
        tot_loop_m += 1 / loop_m
        print(f"{n:>3} {batch:>10,.0f} {loop_a:>15,.0f} {batch / loop_a:>6.0f}× "
              f"{loop_m:>20,.0f} {batch / loop_m:>6.0f}×")
    print(f"mix {5 / tot_batch:>10,.0f} {5 / tot_loop_a:>15,.0f} "
          f"{tot_loop_a / tot_batch:>6.0f}× {5 / tot_loop_m:>20,.0f} "
          f"{tot_loop_m / tot_batch:>6.0f}×  (equal numbers of each n)")


def full_sweep(workers: int, dask: str | None) -> None:
    grids = np.meshgrid([4, 6, 8, 10, 12], np.round(np.arange(0, 90, 0.5), 6),
                        np.round(np.arange(0.40, 1.2 + 1e-9, 0.01), 6), [-1, 1], [-1, 1],
                        indexing="ij")
    c = symmetric(*(g.ravel() for g in grids))
    print(f"\nfull sweep: {len(c):,} designs")
    from tqdm import tqdm

    sl = np.concatenate([np.flatnonzero(c.rotor_count == n)[::8] for n in (4, 6, 8, 10, 12)])
    part = c.take(sl)
    evaluate(BASE, part.take(slice(0, 8)), slow=set())
    t = time.perf_counter()
    run(BASE, part, workers=1)
    one = time.perf_counter() - t
    print(f"single core (this process, 1/8 slice of {len(part):,}): {len(part) / one:,.0f} "
          f"designs/s → full sweep ≈ {len(c) / (len(part) / one):.1f} s on one core")
    with tqdm(total=len(c), unit="design", file=sys.stderr) as bar:
        def progress(done: int, total: int) -> None:
            bar.n = done
            bar.refresh()

        t = time.perf_counter()
        out = run(BASE, c, workers=workers, dask_address=dask, progress=progress)
        dt = time.perf_counter() - t
    where = f"Dask cluster {dask}" if dask else f"{workers} local processes"
    print(f"full sweep on {where}: {dt:.1f} s ({len(c) / dt:,.0f} designs/s, process start "
          f"included); {np.isfinite(out['hover_power_w']).sum():,} can hover, "
          f"{int(out['full_actuation'].sum()):,} fully actuated")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--dask", default=None, help="scheduler address of a Dask cluster")
    parser.add_argument("--loop", type=int, default=60, help="designs per loop baseline")
    parser.add_argument("--skip-rates", action="store_true")
    args = parser.parse_args()
    print(f"cores available: {len(os.sched_getaffinity(0))}; load average "
          f"{os.getloadavg()[0]:.2f}")
    if not args.skip_rates:
        rates(args.loop)
    full_sweep(args.workers, args.dask)


if __name__ == "__main__":
    main()
