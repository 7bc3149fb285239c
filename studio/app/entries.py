"""Typed entries of the design panel: numbers that apply on commit, refusals in the user's terms.

No viser here (the widgets are duck-typed), so the logic is unit-tested without a browser.

viser sends a text or number field's content on *every keystroke*, and its number
box silently drops characters it does not like (``1e9`` arrives as ``19``). So each
typed field of the studio is a text field inside a viser form, and its text is only
*committed* (parsed, validated, applied as one change) when

- the user presses Enter (the form's submit),
- the user edits another design control (the browser's blur: the field was left), or
- :data:`IDLE_COMMIT_S` seconds pass without a keystroke in that field — unless the
  text is visibly unfinished (:func:`unfinished`: empty, or ending in ``.``, ``e``,
  ``-``, ``,`` …), so a pause in the middle of ``0.`` → ``0.8`` is not refused under
  the user's cursor.

Half-typed values (``9`` on the way to ``95``) are therefore never designs. Text is
parsed by :func:`parse_number`: anything Python's ``float`` reads as a finite number,
including scientific notation (``1e9``, ``2.5E-3``) and the typographic minus ``−``;
anything else is refused with a message naming the field. After a refusal the field
shows the accepted value again (:meth:`EntryEditor.commit`).

:func:`field_refusal` rewrites a design refusal for the person at the field: the
problem about the field's own key is stated with the field's label, the text as
typed and the allowed range in the field's units (µN·s²/rad², mm, …); problems about
keys the field only derives (``rotor.drag_coeff`` when ``b`` changes and ``d/b`` is
kept) are left out when the field's own key is already refused.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from studio.design import Design, DesignError, Problem
from studio.design.render import QUOTE_LIMIT, one_line, render_value

IDLE_COMMIT_S = 1.5
"""A typed field is committed this long (s) after its last keystroke (the blur stand-in)."""

NUMBER_ALLOWED = "a number such as 3.188, -0.5 or 1e-3 (scientific notation is understood)"
"""What a typed number field accepts, as quoted in refusals."""

_NON_FINITE_WORDS = ("nan", "inf")


@dataclass(frozen=True)
class FieldProblem(Problem):
    """A problem stated for a field of the page: ``label = typed text: allowed``."""

    design_key: str | None = None
    """The design-file key the field edits (shown after the explanation), if any."""

    def __str__(self) -> str:
        """``β exact (°) = 95: a number of degrees with 0 <= β < 90 (airframe.tilt_deg)``."""
        value = self.value
        if isinstance(value, str):
            shown = one_line(value, limit=QUOTE_LIMIT) if value.strip() else "(empty)"
            if _looks_numeric(value) or not value.strip():
                shown = shown.strip()
            else:
                shown = render_value(value)
        else:
            shown = render_value(value)
        where = f" ({self.design_key})" if self.design_key else ""
        return f"{one_line(self.key, limit=QUOTE_LIMIT)} = {shown}: {one_line(self.allowed)}{where}"


def _looks_numeric(text: str) -> bool:
    try:
        float(_normalise(text))
    except ValueError:
        return False
    return True


def _normalise(text: str) -> str:
    return text.strip().replace("\u2212", "-").replace("\u2009", "").replace("\u00a0", "")


def parse_number(text: str, *, label: str, key: str | None = None) -> float:
    """The finite number ``text`` spells, or :class:`DesignError` naming ``label``.

    Understands what ``float`` understands for a plain decimal or scientific number
    (``1e9`` is 10⁹, never 19) and the typographic minus; refuses empty text, words
    (``abc``), ``nan``/``inf``, digit-group underscores (``1_000``) and overflow.
    """
    clean = _normalise(text)
    problem = FieldProblem(label, text, NUMBER_ALLOWED, design_key=key)
    if not clean or "_" in clean or any(w in clean.lower() for w in _NON_FINITE_WORDS):
        raise DesignError([problem])
    try:
        value = float(clean)
    except ValueError:
        raise DesignError([problem]) from None
    if not math.isfinite(value):  # "1e999"
        raise DesignError([FieldProblem(label, text, "a finite number (this one overflows)",
                                        design_key=key)])
    return value


def unfinished(text: str) -> bool:
    """``True`` for text a person is visibly still typing: empty, or ending in a decimal
    point, an exponent mark, a sign or a list separator (``0.``, ``1e``, ``1e-``, ``90,``)."""
    clean = _normalise(text)
    return not clean or clean[-1] in ".eE+-,;"


def format_number(value: float) -> str:
    """``value`` as a field shows it: 12 significant digits, no trailing zeros (``3.188``)."""
    text = f"{float(value):.12g}"
    return "0" if text == "-0" else text


@dataclass(frozen=True)
class FieldUnits:
    """How a page field maps onto the design file (for messages in the field's units)."""

    label: str
    """The field's label in the page, e.g. ``b (µN·s²/rad²)``."""
    key: str | None
    """The design key the field edits (``rotor.thrust_coeff``); ``None`` for none."""
    derived: tuple[str, ...] = ()
    """Design keys the field changes only as a consequence (kept ratios)."""
    allowed: Callable[[Design], str] | None = None
    """What the field accepts in its own units, for the current design; ``None``: the
    design's own text for :attr:`key` (when the field's unit is the file's)."""


def field_refusal(exc: DesignError, units: FieldUnits, typed: str, design: Design) -> DesignError:
    """``exc`` restated for the field ``units`` where ``typed`` was entered.

    The problem about the field's key becomes one :class:`FieldProblem` in the field's
    label and units; problems about derived keys are dropped when the field's key is
    itself refused; every other problem (a cross-check, a redraw refusal) is kept.
    """
    own = [p for p in exc.problems if units.key is not None and p.key == units.key]
    if isinstance(exc.problems[0] if exc.problems else None, FieldProblem):
        return exc
    problems: list[Problem] = []
    if own:
        allowed = units.allowed(design) if units.allowed is not None else own[0].allowed
        problems.append(FieldProblem(units.label, typed, allowed, design_key=units.key))
    for p in exc.problems:
        if p in own or (own and p.key in units.derived):
            continue
        problems.append(p)
    return DesignError(problems or list(exc.problems))


@dataclass
class Entry:
    """One typed field: its widget, how its text becomes a design change, its units."""

    handle: Any
    """The text widget (``.value`` is its text)."""
    units: FieldUnits
    """Label and design key, for messages."""
    shown: Callable[[Design], str]
    """The text the field shows for a design (the accepted value)."""
    apply: Callable[[str], None]
    """Parse ``text`` and propose the change (raises :class:`DesignError` on bad text)."""
    pending: str | None = None
    """Text typed since the last commit (``None``: nothing to commit)."""
    timer: threading.Timer | None = field(default=None, repr=False)
    """The idle-commit timer of :attr:`pending`."""


class EntryEditor:
    """The typed entries of one session: pending text, commits and their timers.

    ``guard(fn)`` wraps callbacks run on the timer thread (the session's ``guarded``);
    ``idle_s`` is the idle-commit delay (tests shorten it).
    """

    def __init__(self, *, guard: Callable[[Callable[[], None]], Callable[[], None]],
                 idle_s: float = IDLE_COMMIT_S) -> None:
        self._guard = guard
        self.idle_s = idle_s
        """Seconds after the last keystroke at which a field commits by itself."""
        self.entries: list[Entry] = []
        """Every typed field, in build order."""
        self._lock = threading.RLock()
        self.active: Entry | None = None
        """The field being typed into (its text is never overwritten by a sync)."""
        self.closed = False
        """``True`` once :meth:`close` ran (no more timers)."""

    def add(self, entry: Entry) -> Entry:
        """Register ``entry``."""
        self.entries.append(entry)
        return entry

    def typed(self, entry: Entry, text: str) -> None:
        """A keystroke in ``entry``: remember ``text``; commit any *other* pending field
        (it was left); (re)start ``entry``'s idle timer."""
        self.active = entry
        self.commit_all(except_=entry)
        with self._lock:
            entry.pending = text
            if entry.timer is not None:
                entry.timer.cancel()
            if self.closed:
                return
            timer = threading.Timer(self.idle_s,
                                    self._guard(lambda: self.commit(entry, idle=True)))
            timer.daemon = True
            entry.timer = timer
            timer.start()

    def commit(self, entry: Entry, *, idle: bool = False) -> None:
        """Apply ``entry``'s pending text now (Enter or blur; ``idle``: the idle timer, which
        leaves :func:`unfinished` text pending); nothing if none."""
        with self._lock:
            text = entry.pending
            if idle and text is not None and unfinished(text):
                entry.timer = None
                return
            if self.active is entry:
                self.active = None
            entry.pending = None
            if entry.timer is not None:
                entry.timer.cancel()
                entry.timer = None
        if text is not None:
            entry.apply(text)

    def commit_all(self, *, except_: Entry | None = None) -> None:
        """Commit every pending field but ``except_`` (another control is being used)."""
        for entry in list(self.entries):
            if entry is not except_ and entry.pending is not None:
                self.commit(entry)

    def typing_in(self, handle: Any) -> bool:
        """``True`` if ``handle`` is the field being typed into (keys since its last commit)."""
        active = self.active
        return active is not None and active.handle is handle

    def discard(self, handle: Any) -> None:
        """Forget the pending text of the field ``handle`` (the design changed elsewhere and
        the field now shows the new value: the old text must not be applied later)."""
        with self._lock:
            for entry in self.entries:
                if entry.handle is handle:
                    entry.pending = None
                    if entry.timer is not None:
                        entry.timer.cancel()
                        entry.timer = None

    def has_pending(self) -> bool:
        """``True`` while some field holds uncommitted text."""
        return any(e.pending is not None for e in self.entries)

    def close(self) -> None:
        """Cancel every timer (the session has gone)."""
        with self._lock:
            self.closed = True
            for entry in self.entries:
                if entry.timer is not None:
                    entry.timer.cancel()
                    entry.timer = None
                entry.pending = None


def range_in_units(low: float, high: float, *, scale: float, unit: str) -> str:
    """``from {low/scale} to {high/scale} {unit}``: a file range shown in a field's units
    (``scale`` = file units per field unit, e.g. 1e-6 for µN·s²/rad² → N·s²/rad²)."""
    return f"from {format_number(_sig(low / scale))} to {format_number(_sig(high / scale))} {unit}"


def _sig(x: float) -> float:
    return float(f"{x:.6g}")


__all__ = ["IDLE_COMMIT_S", "NUMBER_ALLOWED", "Entry", "EntryEditor", "FieldProblem",
           "FieldUnits", "field_refusal", "format_number", "parse_number", "range_in_units",
           "unfinished"]
