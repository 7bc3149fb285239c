"""Values and keys rendered for refusal messages, in the design file's own language.

A refusal quotes what the user wrote the way they wrote it (TOML-like): ``true``,
``"text"``, ``[1, 2]``, ``{thrust_coeff = 3e-05}``, ``(missing)`` — never a Python
repr such as ``None``, ``True`` or ``{'thrust_coeff': 3e-05}``. Every rendering is

- one line: control characters, line/paragraph separators and bidirectional
  controls inside strings are escaped (``\\n``, ``\\u202e``);
- short: at most :data:`QUOTE_LIMIT` characters of the value, then ``…`` and the
  original size (characters of a text, items of a list, keys of a table);
- cheap: rendering stops as soon as the limit is reached, so a 1 MB list or a
  deeply nested table costs no more than a short one (no recursion beyond
  :data:`_MAX_DEPTH` levels, no conversion of huge integers to text).
"""

from __future__ import annotations

import math
import re
import unicodedata
from typing import Any

QUOTE_LIMIT = 80
"""Most characters of a value (or of a user-written key) quoted in a message."""

TEXT_LIMIT = 600
"""Most characters of the explanation part of a message."""

_MAX_DEPTH = 6
"""Nesting levels rendered before a container is shown as ``[…]`` / ``{…}``."""

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_DOTTED_KEY = re.compile(r"[A-Za-z0-9_()\[\]-]+(\.[A-Za-z0-9_()\[\]-]+)*")
_SHORT_ESCAPES = {"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r",
                  '"': '\\"', "\\": "\\\\"}
_BIG_INT_BITS = 256
"""Integers longer than this many bits are described, not printed (≈ 77 digits)."""


class _Full(Exception):
    """Raised internally when the rendering reached its budget."""


class _Out:
    """A text buffer that refuses to grow past a budget."""

    def __init__(self, budget: int) -> None:
        self.parts: list[str] = []
        self.size = 0
        self.budget = budget

    def add(self, text: str) -> None:
        room = self.budget - self.size
        if len(text) > room:
            self.parts.append(text[:room])
            self.size = self.budget
            raise _Full
        self.parts.append(text)
        self.size += len(text)

    def text(self) -> str:
        return "".join(self.parts)


def unsafe_char(ch: str) -> bool:
    """``True`` for characters that could break a one-line message or reorder its text.

    Control characters (Unicode category Cc), format characters such as the
    bidirectional overrides (Cf), line and paragraph separators (Zl, Zp) and
    unpaired surrogates (Cs).
    """
    return unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp", "Cs")


def escape_char(ch: str) -> str:
    """The TOML basic-string escape of one character (``\\n``, ``\\u202e``, ``\\"``)."""
    if ch in _SHORT_ESCAPES:
        return _SHORT_ESCAPES[ch]
    code = ord(ch)
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"


def one_line(text: str, *, limit: int = TEXT_LIMIT) -> str:
    """Prose ``text`` with unsafe characters escaped, cut to ``limit`` characters (``…``)."""
    out: list[str] = []
    size = 0
    for ch in text:
        piece = escape_char(ch) if unsafe_char(ch) else ch
        if size + len(piece) > limit:
            return "".join(out) + f"… ({len(text)} characters)"
        out.append(piece)
        size += len(piece)
    return "".join(out)


def render_key(key: str) -> str:
    """A dotted key as written, or (user-made keys with odd characters) quoted and cut."""
    if len(key) <= QUOTE_LIMIT and _DOTTED_KEY.fullmatch(key):
        return key
    return render_value(key)


def _string(s: str, out: _Out) -> None:
    out.add('"')
    for ch in s:
        out.add(escape_char(ch) if ch in _SHORT_ESCAPES or unsafe_char(ch) else ch)
    out.add('"')


def _float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return float.__repr__(float(x))


def _int(n: int) -> str:
    if n.bit_length() > _BIG_INT_BITS:
        digits = int(n.bit_length() * math.log10(2)) + 1
        return f"(an integer of about {digits} digits)"
    return str(int(n))


def _table_key(k: Any) -> str:
    text = str(k)
    return text if _BARE_KEY.fullmatch(text) else _quoted(text)


def _quoted(text: str) -> str:
    out = _Out(QUOTE_LIMIT + 2)
    try:
        _string(text, out)
    except _Full:
        return out.text() + "…"
    return out.text()


def _render(value: Any, out: _Out, depth: int) -> None:
    if value is None:
        out.add("(missing)")
    elif isinstance(value, bool):
        out.add("true" if value else "false")
    elif isinstance(value, int):
        out.add(_int(value))
    elif isinstance(value, float):
        out.add(_float(value))
    elif isinstance(value, str):
        _string(value, out)
    elif isinstance(value, dict):
        if depth >= _MAX_DEPTH:
            out.add("{…}")
            return
        out.add("{")
        for i, (k, v) in enumerate(value.items()):
            out.add(", " if i else "")
            out.add(_table_key(k) + " = ")
            _render(v, out, depth + 1)
        out.add("}")
    elif isinstance(value, list | tuple):
        if depth >= _MAX_DEPTH:
            out.add("[…]")
            return
        out.add("[")
        for i, v in enumerate(value):
            out.add(", " if i else "")
            _render(v, out, depth + 1)
        out.add("]")
    elif hasattr(value, "tolist") and callable(value.tolist):  # NumPy scalars and arrays
        _render(value.tolist(), out, depth)
    elif isinstance(value, int | float) or hasattr(value, "__float__"):
        try:
            out.add(_float(float(value)))
        except (TypeError, ValueError, OverflowError):
            out.add(one_line(type(value).__name__, limit=QUOTE_LIMIT))
    else:
        out.add(one_line(str(value), limit=QUOTE_LIMIT))


def _size_note(value: Any) -> str:
    if isinstance(value, str):
        return f" ({len(value)} characters)"
    if isinstance(value, list | tuple):
        return f" ({len(value)} items)"
    if isinstance(value, dict):
        return f" ({len(value)} keys)"
    return ""


def render_value(value: Any, *, limit: int = QUOTE_LIMIT) -> str:
    """``value`` in TOML-like notation on one line, at most ``limit`` characters + size note.

    ``None`` (a missing key) renders as ``(missing)``.
    """
    out = _Out(limit)
    try:
        _render(value, out, 0)
    except _Full:
        return out.text() + "…" + _size_note(value)
    except RecursionError:  # an object nested beyond Python's own limit
        return out.text() + "…"
    return out.text()


__all__ = ["QUOTE_LIMIT", "TEXT_LIMIT", "escape_char", "one_line", "render_key", "render_value",
           "unsafe_char"]
