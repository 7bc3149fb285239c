"""Progress on stderr for the long commands (``studio export``, ``studio simulate``).

On a terminal a tqdm bar; otherwise (a log file, a pipe, CI) plain lines with no control
characters, one each time the work passes another :data:`PLAIN_STEP_PCT` per cent and a
last one at the end: ``studio: <what>: 40 % (<step>)``.
"""

from __future__ import annotations

import sys
from typing import IO, Any

PLAIN_STEP_PCT = 10
"""Per-cent interval of the plain progress lines."""


class Progress:
    """A progress report of ``total`` units (use as a context manager; see the module doc)."""

    def __init__(self, total: float, *, desc: str, unit: str = "it",
                 stream: IO[str] | None = None, enabled: bool = True) -> None:
        self.total = float(total)
        """Units of work in all."""
        self.desc = desc
        """What is being done (first words of every line)."""
        self.stream: IO[str] = stream if stream is not None else sys.stderr
        """Where the report goes (stderr by default)."""
        self._bar: Any = None
        self._last_pct = -PLAIN_STEP_PCT
        self._done = 0.0
        self._enabled = enabled and self.total > 0
        isatty = getattr(self.stream, "isatty", None)
        self.plain = not (callable(isatty) and isatty())
        """True when the stream is not a terminal (plain lines, no tqdm)."""
        if self._enabled and not self.plain:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=desc, file=self.stream, unit=unit,
                             leave=False)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close(finished=exc[0] is None)

    def update_to(self, done: float, step: str | None = None) -> None:
        """Report that ``done`` of :attr:`total` units are finished (``step``: what is next)."""
        if not self._enabled:
            return
        self._done = min(max(float(done), 0.0), self.total)
        if self._bar is not None:
            if step:
                self._bar.set_description(f"{self.desc} {step}", refresh=False)
            self._bar.n = self._done
            self._bar.refresh()
            return
        pct = int(100 * self._done / self.total)
        if pct >= self._last_pct + PLAIN_STEP_PCT:
            self._last_pct = pct - pct % PLAIN_STEP_PCT
            self._line(pct, step)

    def close(self, *, finished: bool = True) -> None:
        """End the report (a plain ``100 %`` line when the work finished)."""
        if not self._enabled:
            return
        self._enabled = False
        if self._bar is not None:
            self._bar.close()
        elif finished and self._last_pct < 100:
            self._line(100, "done")

    def _line(self, pct: int, step: str | None) -> None:
        self.stream.write(f"studio: {self.desc}: {pct} %" + (f" ({step})" if step else "")
                          + "\n")
        self.stream.flush()
