"""Benchmark: the full analysis of one design, and the force projection against pycapacity.

Run: ``.venv/bin/python bench/bench_analysis.py [--repeats N]``

(a) Median time of the full, uncached derivation of a design (geometry,
    allocation, bases, decomposition, efficiency, compensation, polytopes,
    wrench set) for n = 6 and n = 12, with a per-part breakdown. Every sample
    uses a fresh design (a distinct mass), so no ``lru_cache`` hits; the
    n-keyed basis cache is cleared too. Baseline measured in the same run: one
    ``np.linalg.pinv`` of a 6×n matrix, so the ratio is machine-independent.
    Targets: ≤ 5 ms (n = 6), ≤ 15 ms (n = 12).
(b) The force projection of the attainable wrench set of a 12-rotor tilted
    design (3×12 force rows of A, 0 ≤ s ≤ ω_max²): our exact zonotope
    enumeration (half-spaces, vertices and ordered facets) against
    pycapacity 2.1.9's ``hyper_plane_shift_method`` (half-spaces only), in one
    process; both facet sets must be identical. Target: ≥ 10× faster.
    pycapacity is installed with pip if missing (a benchmark-only dependency).
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from studio.allocation import allocation
from studio.analysis import bases, polytopes, wrench_set
from studio.analysis.zonotope import zonotope_halfspaces
from studio.design import Design, load, with_changes
from studio.geometry import rotor_geometry

PYCAPACITY = "pycapacity==2.1.9"


def _median_us(fn: Callable[[], Any], repeats: int, inner: int = 1) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return statistics.median(samples) * 1e6


def _parts() -> list[tuple[str, Callable[[Design], Any]]]:
    """The derivation, in dependency order (each part reuses what came before it)."""
    from studio.analysis import compensation, decomposition, efficiency

    parts: list[tuple[str, Callable[[Design], Any]]] = [
        ("geometry", rotor_geometry),
        ("allocation", allocation),
        ("bases", lambda d: bases.nrotor_basis(d.airframe.rotor_count)),
        ("decomposition", decomposition.decomposition),
        ("efficiency", efficiency.efficiency),
        ("compensation", compensation.cross_span_compensation),
        ("force polygon", polytopes.force_polygon),
        ("attitude polytope", polytopes.attitude_polytope),
        ("zero-yaw slice", lambda d: polytopes.attitude_slice(d, 0.0)),
        ("force projection", wrench_set.force_projection),
        ("wrench set (rest)", wrench_set.wrench_set),
    ]
    try:
        summary = importlib.import_module("studio.analysis.summary")
        parts.append(("summary.analyse (rest)", summary.analyse))
    except ImportError:
        pass
    return parts


def bench_derivation(n: int, repeats: int) -> dict[str, Any]:
    """Median times (µs) of the full uncached derivation and of each part."""
    base = with_changes(load("prototype"), "airframe", rotor_count=n)
    parts = _parts()
    for _, fn in parts:  # warm imports and index tables (not design results)
        fn(base)
    per_part: dict[str, list[float]] = {name: [] for name, _ in parts}
    totals, cpu_totals = [], []
    for i in range(repeats):
        design = with_changes(base, "body", mass_kg=3.0 + 1e-7 * (i + 1) + 1e-3 * n)
        bases.nrotor_basis.cache_clear()
        start, cpu_start = time.perf_counter(), time.thread_time()
        for name, fn in parts:
            t0 = time.perf_counter()
            fn(design)
            per_part[name].append(time.perf_counter() - t0)
        totals.append(time.perf_counter() - start)
        cpu_totals.append(time.thread_time() - cpu_start)
    a = np.random.default_rng(0).normal(size=(6, n))
    baseline = _median_us(lambda: np.linalg.pinv(a), repeats, inner=20)
    return {
        "n": n,
        "total_us": statistics.median(totals) * 1e6,
        "cpu_us": statistics.median(cpu_totals) * 1e6,
        "parts_us": {k: statistics.median(v) * 1e6 for k, v in per_part.items()},
        "pinv_us": baseline,
    }


def _ensure_pycapacity() -> Any:
    try:
        return importlib.import_module("pycapacity.algorithms")
    except ImportError:
        print(f"installing {PYCAPACITY} (benchmark only) ...", flush=True)
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", PYCAPACITY], check=True)
        importlib.invalidate_caches()
        return importlib.import_module("pycapacity.algorithms")


def _canonical(normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Rows [unit normal, offset] (offset per unit normal), duplicates removed."""
    norm = np.linalg.norm(normals, axis=1)
    rows = np.column_stack([normals / norm[:, None], offsets / norm])
    keep = []
    for i, r in enumerate(rows):
        if not any(np.allclose(r, rows[j], rtol=0, atol=1e-9 * (1 + abs(r[-1]))) for j in keep):
            keep.append(i)
    return rows[keep]


def _same_facets(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape:
        return False
    scale = np.r_[np.ones(a.shape[1] - 1), 1.0 / max(1.0, float(np.abs(a[:, -1]).max()))]
    d = np.abs((a * scale)[:, None, :] - (b * scale)[None, :, :]).max(axis=2)
    return bool(np.all(d.min(axis=1) < 1e-9) and np.all(d.min(axis=0) < 1e-9))


def bench_force_projection(repeats: int) -> dict[str, Any]:
    """Our force projection against pycapacity's hyper-plane shifting, same matrix and bounds."""
    algorithms = _ensure_pycapacity()
    design = with_changes(load("prototype"), "airframe", rotor_count=12)
    a = np.array(allocation(design).matrix[:3])
    n = a.shape[1]
    w = design.rotor.max_speed_rad_s ** 2
    lo, hi = np.zeros(n), np.full(n, w)
    ours_fn = wrench_set.force_projection.__wrapped__  # bypass lru_cache: full computation
    h_ref, d_ref = algorithms.hyper_plane_shift_method(a, lo, hi)
    ours = ours_fn(design)
    same = _same_facets(_canonical(np.asarray(h_ref), np.asarray(d_ref).ravel()),
                        _canonical(ours.normals, ours.offsets))
    t_ref = _median_us(lambda: algorithms.hyper_plane_shift_method(a, lo, hi), repeats)
    t_ours = _median_us(lambda: ours_fn(design), repeats * 5)
    t_hs = _median_us(lambda: zonotope_halfspaces(a * w, 0.5 * w * a.sum(axis=1)),
                      repeats * 5)
    return {"pycapacity_us": t_ref, "ours_us": t_ours, "ours_halfspaces_only_us": t_hs,
            "ratio": t_ref / t_ours, "same_facets": same,
            "facets": int(ours.halfspaces.shape[0]), "vertices": int(ours.vertices.shape[0]),
            "pycapacity_rows": int(np.asarray(h_ref).shape[0])}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=60, help="samples per median")
    args = parser.parse_args(argv)

    print("(a) full uncached derivation of one design (median of "
          f"{args.repeats} fresh designs)\n")
    results = [bench_derivation(n, args.repeats) for n in (6, 12)]
    names = list(results[0]["parts_us"])
    width = max(len(s) for s in names) + 10

    def row(label: str, values: list[float], fmt: str = ">14.0f") -> None:
        print(f"{label:<{width}}" + "".join(format(v, fmt) for v in values))

    print(f"{'part':<{width}}{'n = 6 (µs)':>14}{'n = 12 (µs)':>14}")
    for name in names:
        row(name, [r["parts_us"][name] for r in results])
    print("-" * (width + 28))
    row("total (wall clock)", [r["total_us"] for r in results])
    row("total (thread CPU time)", [r["cpu_us"] for r in results])
    row("baseline: pinv(6×n)", [r["pinv_us"] for r in results], ">14.1f")
    row("total / baseline", [r["total_us"] / r["pinv_us"] for r in results], ">14.1f")
    ok = True
    for r, limit in zip(results, (5.0, 15.0), strict=True):
        ms, cpu = r["total_us"] / 1e3, r["cpu_us"] / 1e3
        verdict = "ok" if ms <= limit else "OVER"
        ok &= ms <= limit
        print(f"n = {r['n']:>2}: {ms:.2f} ms wall, {cpu:.2f} ms CPU (target ≤ {limit:g} ms) "
              f"{verdict}")
    if os.getloadavg()[0] > (os.cpu_count() or 1):
        print(f"note: load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores while "
              "measuring: wall-clock figures include waiting for the CPU")

    print("\n(b) force projection, 12-rotor tilted design, 3×12 force rows, 0 ≤ s ≤ ω_max²\n")
    fp = bench_force_projection(max(10, args.repeats // 3))
    print(f"{'pycapacity 2.1.9 hyper_plane_shift_method':<46}{fp['pycapacity_us']:>10.0f} µs"
          f"   ({fp['pycapacity_rows']} rows)")
    print(f"{'studio force_projection (H + V + facets)':<46}{fp['ours_us']:>10.0f} µs"
          f"   ({fp['facets']} facets, {fp['vertices']} vertices)")
    print(f"{'studio zonotope half-spaces only':<46}{fp['ours_halfspaces_only_us']:>10.0f} µs")
    print(f"{'speed-up (pycapacity / studio, H + V)':<46}{fp['ratio']:>10.1f} ×"
          f"   (target ≥ 10 ×) {'ok' if fp['ratio'] >= 10 else 'UNDER'}")
    print(f"{'same facet set':<46}{fp['same_facets']!s:>10}")
    ok &= fp["ratio"] >= 10 and fp["same_facets"]
    assert fp["same_facets"], "force projection facets differ from pycapacity's"
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
