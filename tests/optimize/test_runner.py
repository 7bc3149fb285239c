"""Local processes and a Dask cluster give exactly the in-process results."""

from __future__ import annotations

import numpy as np
import pytest

from studio.design import load, with_changes
from studio.sweep.batch import symmetric
from studio.sweep.runner import chunks_of, run

BASE = with_changes(load("prototype"), manipulator=None, name="no-arm")


def _cands():
    grid = np.meshgrid([6, 8], np.arange(0.0, 60.0, 7.5), [0.6, 0.9], [-1, 1], [1],
                       indexing="ij")
    return symmetric(*(g.ravel() for g in grid))


def test_chunks_are_single_rotor_count_and_cover_everything() -> None:
    c = _cands()
    parts = chunks_of(c, 5)
    assert sum(len(p) for p in parts) == len(c)
    assert all(len(set(p.rotor_count.tolist())) == 1 for p in parts)


def test_processes_and_dask_match_in_process() -> None:
    distributed = pytest.importorskip("distributed")
    c = _cands()
    seen: list[tuple[int, int]] = []
    ref = run(BASE, c, workers=1, chunk=7, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (len(c), len(c))
    procs = run(BASE, c, workers=2, chunk=16)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        dask = run(BASE, c, dask_address=cluster.scheduler_address, chunk=9)
    for name, values in ref.items():
        np.testing.assert_array_equal(procs[name], values, err_msg=name)
        np.testing.assert_array_equal(dask[name], values, err_msg=name)


def test_bad_worker_count() -> None:
    with pytest.raises(ValueError, match="workers"):
        run(BASE, _cands(), workers=0)
