"""The Simulate tab's charts: empty until a run, a minimum span in their unit, and a time
cursor that follows playback.

- Before any run every chart is empty (every series NaN over t ∈ [0, default duration],
  nothing drawn) and its title carries :data:`HINT`; there is no placeholder line.
- A chart whose data varies less than :data:`studio.scenarios.output.MIN_SPAN` of its unit
  (1 cm, 1°, 1 rad/s, 0.1 N) is drawn over that span, centred on the data, so float noise
  (1e-15 rad in the gust attitude) is a flat line, not an oscillation. Both axis ranges are
  always sent (:func:`chart_y_range`).
- The time cursor is one more series (:data:`CURSOR_LABEL`): a vertical line at the playback
  time, drawn as two samples at the same t (the cursor time is inserted into the x array
  twice and every other series is interpolated there, so its line is unchanged). viser's
  uPlot takes only JSON options (no plugins or draw hooks), so the cursor travels as data;
  during playback it is re-sent at most every :data:`CURSOR_PERIOD_S` of wall time (and
  always at the end), a scrub moves it at once.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from studio.app import plots
from studio.scenarios.output import MIN_SPAN, y_range

Mat = NDArray[np.float64]

HINT = " — no run yet: pick a scenario and press Run"
"""Appended to a chart's title until it shows a run."""
CURSOR_LABEL = "playback time"
"""Legend label of the time cursor series (the last series of every chart)."""
CURSOR_COLOUR = "#444444"
"""Colour of the time cursor."""
CURSOR_PERIOD_S = 0.2
"""Least wall time between two cursor updates during playback (s)."""
CHART_UNITS: dict[str, str] = {"position": "m", "attitude": "rad", "rotors": "rad/s",
                               "wrench": "N"}
"""The unit of each chart's minimum span (:data:`MIN_SPAN`)."""


def cursor_series() -> dict[str, Any]:
    """The uPlot series configuration of the time cursor."""
    return plots.series(CURSOR_LABEL, CURSOR_COLOUR, width=1.5, dash=[3, 3])


def hinted(title: str) -> str:
    """``title`` with :data:`HINT` (once)."""
    return title if title.endswith(HINT) else title + HINT


def without_hint(title: str) -> str:
    """``title`` without :data:`HINT`."""
    return title[: -len(HINT)] if title.endswith(HINT) else title


def placeholder(n_series: int, duration_s: float) -> tuple[Mat, ...]:
    """Data of an empty chart: x = [0, ``duration_s``] and ``n_series`` all-NaN series."""
    x = np.array([0.0, max(float(duration_s), 1e-3)])
    return (x, *(np.full(2, np.nan) for _ in range(n_series)))


def placeholder_scales(duration_s: float) -> dict[str, Any]:
    """Scales of an empty chart: fixed ranges (uPlot cannot auto-range all-NaN data)."""
    return plots.scales(x=(0.0, max(float(duration_s), 1e-3)), y=(-1.0, 1.0))


Y_PAD = 0.05
"""Share of the data's span added above and below it on a chart's y axis."""


def chart_y_range(data: Sequence[Mat], unit: str) -> tuple[float, float] | None:
    """The y range of a chart of ``data`` (x first, NaN ignored): the data's low and high
    padded by :data:`Y_PAD` of its span, or — when the data spans less than the unit's
    minimum span — that span centred on the data; rounded outwards to the 4 decimals
    :func:`studio.app.plots.scales` keeps (``None`` without finite data).

    The range is always sent (never left to uPlot): uPlot's own auto-range takes the first
    sample of a series as its start, so the NaN of the cursor series would make it NaN."""
    values = np.concatenate([np.asarray(s, dtype=float).ravel() for s in data[1:]])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    span = y_range([values], min_span=MIN_SPAN[unit])
    if span is None:
        lo, hi = float(values.min()), float(values.max())
        pad = Y_PAD * (hi - lo)
        span = (lo - pad, hi + pad)
    return math.floor(span[0] * 1e4) / 1e4, math.ceil(span[1] * 1e4) / 1e4


def with_cursor(data: Sequence[Mat], time_s: float | None, *,
                y_extent: tuple[float, float] | None) -> tuple[Mat, ...]:
    """``data`` (x, series…) plus the cursor series: with ``time_s`` inside the x range and a
    ``y_extent`` (low, high), the x array gets ``time_s`` twice, every series its linearly
    interpolated value there, and the cursor is ``low`` then ``high`` at those two samples
    (NaN elsewhere); otherwise the cursor is all NaN and nothing is inserted."""
    x = np.asarray(data[0], dtype=float)
    series = [np.asarray(s, dtype=float) for s in data[1:]]
    if (time_s is None or y_extent is None or x.size == 0 or not np.isfinite(time_s)
            or not x[0] <= time_s <= x[-1]):
        return (x, *series, np.full(x.shape, np.nan))
    k = int(np.searchsorted(x, time_s, side="left"))
    new_x = np.insert(x, k, [time_s, time_s])
    out = [np.insert(s, k, np.repeat(np.interp(time_s, x, s), 2)) for s in series]
    cursor = np.full(new_x.shape, np.nan)
    cursor[k], cursor[k + 1] = y_extent
    return (new_x, *out, cursor)


class ChartSet:
    """The charts of one shown run: their data, fixed ranges and the playback cursor.

    :meth:`show` draws a run's data (minimum spans applied, titles without the hint, the
    cursor at ``time_s``); :meth:`cursor` moves the cursor (throttled during playback).
    """

    def __init__(self) -> None:
        self._charts: list[tuple[Any, tuple[Mat, ...], tuple[float, float] | None]] = []
        self._last = -np.inf
        self._time: float | None = None
        self._lock = threading.Lock()

    def show(self, charts: Sequence[tuple[Any, Sequence[Mat], str]], *,
             time_s: float | None = 0.0) -> None:
        """Draw ``(handle, data, unit)`` for each chart and put the cursor at ``time_s``."""
        with self._lock:
            self._charts = []
            for handle, data, unit in charts:
                base = tuple(np.asarray(a, dtype=float) for a in data)
                y = chart_y_range(base, unit)
                self._charts.append((handle, base, y))
                handle.title = without_hint(handle.title)
                x = (float(base[0][0]), float(base[0][-1])) if base[0].size else None
                plots.set_scales(handle, plots.scales(x=x, y=y))
            self._draw(time_s)

    def cursor(self, time_s: float, *, throttle: bool = False) -> bool:
        """Move the cursor to ``time_s`` (s); with ``throttle`` only when at least
        :data:`CURSOR_PERIOD_S` has passed since the last move. True when drawn."""
        with self._lock:
            if not self._charts:
                return False
            if throttle and time.perf_counter() - self._last < CURSOR_PERIOD_S:
                return False
            self._draw(time_s)
            return True

    @property
    def time_s(self) -> float | None:
        """Where the cursor was last drawn (None before a run)."""
        return self._time

    def _draw(self, time_s: float | None) -> None:
        for handle, base, y in self._charts:
            handle.data = with_cursor(base, time_s, y_extent=y)
        self._time = time_s
        self._last = time.perf_counter()
