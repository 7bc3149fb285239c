"""Benchmark: CoG workspace + hover feasibility, 100,000 joint samples (issue 6 asks < 1 s).

Baseline measured in the same run: the same computation one sample at a time
(forward kinematics with ``link_frames``, the Newton–Euler static wrench and
``hover_check``) on a few hundred samples, extrapolated per sample.

    .venv/bin/python bench/bench_workspace.py [--samples N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from studio.design import load
from studio.manipulator.arm import arm_model
from studio.manipulator.hover import hover_check
from studio.manipulator.newton_euler import static_base_wrench
from studio.manipulator.workspace import sample_joint_space, workspace


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--baseline-samples", type=int, default=300)
    args = parser.parse_args()
    design = load("prototype")
    arm = arm_model(design)
    workspace(design, samples=100)  # warm caches (allocation, arm model)

    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        ws = workspace(design, samples=args.samples, payload_kg=1.0, seed=1)
        best = min(best, time.perf_counter() - t0)
    print(f"vectorised workspace: {args.samples} samples in {best:.3f} s "
          f"= {args.samples / best:,.0f} samples/s (best of 3); "
          f"feasible {ws.feasible_fraction:.1%} at 1 kg payload")

    q = sample_joint_space(arm, args.baseline_samples, seed=1)
    t0 = time.perf_counter()
    margins = []
    for qi in q:
        wrench = static_base_wrench(arm, qi, payload_kg=1.0)
        margins.append(hover_check(design, wrench).margin)
    loop = (time.perf_counter() - t0) / args.baseline_samples
    same = np.allclose(margins, ws.margin[: args.baseline_samples], atol=1e-12)
    print(f"per-sample loop baseline: {1 / loop:,.0f} samples/s "
          f"({loop * args.samples:.1f} s for {args.samples}); "
          f"speed-up {loop * args.samples / best:.0f}x; margins identical: {same}")


if __name__ == "__main__":
    main()
