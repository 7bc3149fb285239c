"""hull.combinations: itertools' order from numpy, and a cache bounded in bytes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.analysis import hull


@settings(max_examples=200, deadline=None)
@given(n=st.integers(0, 14), k=st.integers(1, 15))
def test_the_table_is_itertools_combinations_in_order(n: int, k: int) -> None:
    want = np.array(list(itertools.combinations(range(n), k)), dtype=np.intp).reshape(-1, k)
    got = hull.combinations(n, k)
    assert got.shape == want.shape and got.dtype == np.intp
    assert np.array_equal(got, want)
    assert not got.flags.writeable


def test_zero_and_negative_sizes() -> None:
    assert hull.combinations(5, 0).shape == (1, 0)  # one empty subset
    with pytest.raises(ValueError, match="k = -1"):
        hull.combinations(5, -1)


def test_the_cache_keeps_at_most_its_byte_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(hull, "COMBINATION_CACHE_BYTES", 100_000)
    monkeypatch.setattr(hull, "_combination_cache", type(hull._combination_cache)())
    big = hull.combinations(30, 4)  # 27,405 rows × 4 × 8 B = 877 kB: over the budget
    assert big.nbytes > hull.COMBINATION_CACHE_BYTES
    assert (30, 4) not in hull._combination_cache  # built, returned, not kept
    again = hull.combinations(30, 4)
    assert again is not big and np.array_equal(again, big)
    small = [hull.combinations(n, 3) for n in range(12, 20)]  # 5–23 kB each, 104 kB together
    kept = hull._combination_cache
    assert sum(t.nbytes for t in kept.values()) <= hull.COMBINATION_CACHE_BYTES
    assert (19, 3) in kept  # the most recent stays
    assert hull.combinations(19, 3) is small[-1]  # and is served from the cache
    assert (12, 3) not in kept  # the least recently used went first
