"""Chart ranges through studio.app.plots.nice_ceil: never below the value, at most a
third above it, a mantissa of NICE_STEPS, and constant over a small change (so a
chart's scales — whose change rebuilds the chart in the page — rarely change)."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from studio.app.plots import NICE_STEPS, nice_ceil


@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=1e-6, max_value=1e6, allow_nan=False))
def test_nice_ceil_bounds_and_mantissa(value: float) -> None:
    nice = nice_ceil(value)
    assert value * (1 - 1e-9) <= nice <= 4 / 3 * value * (1 + 1e-9)
    mantissa = nice / 10.0 ** math.floor(math.log10(nice) + 1e-12)
    assert any(math.isclose(mantissa, m, rel_tol=1e-9) for m in NICE_STEPS)


def test_nice_ceil_examples() -> None:
    assert [nice_ceil(x) for x in (1.0, 1.05, 1.876, 17.9, 18.3, 0.034, 208.0)] == \
        [1.0, 1.2, 2.0, 20.0, 20.0, 0.04, 250.0]
    assert nice_ceil(0.0) == 0.0 and nice_ceil(-3.0) == 0.0 and nice_ceil(math.nan) == 0.0
