"""One escaping function per output language: design text can never leave its context.

Every text that comes from a design (its name, description, anything read from a design
file) and reaches a generated file goes through exactly one of these functions, chosen by
the file's language. Each first reduces the text with :func:`clean` to **one line of
printable characters, at most ``limit`` long**:

* line breaks of every kind (``\\n``, ``\\r``, ``\\v``, ``\\f``, ``\\x1c``–``\\x1f``,
  U+0085, U+2028, U+2029) and tabs become a space; other whitespace becomes a space;
* NUL and every other control, format (bidi overrides, zero-width), surrogate,
  private-use or unassigned character becomes ``?``;
* for firmware-facing and C files (``ascii_only``) accented letters lose their accent
  (``ü`` → ``u``) and any other non-ASCII character becomes ``?`` (one character each);
* a longer text is cut to ``limit`` characters ending in ``...``.

Then each function neutralises what is special in its language (see each docstring):
Lua string literals and comments, ArduPilot ``.parm`` and PX4 ``.params`` comment lines,
CSV comment lines and cells, Markdown text and table cells, XML text (for
:mod:`xml.etree.ElementTree`, which escapes markup itself), C string literals and
comments, HTML text, and plain text lines (README files, messages). Benign text (letters,
digits, spaces, ``-_.,'()``) passes through unchanged, so normal exports keep their bytes.
"""

from __future__ import annotations

import html
import re
import unicodedata

NAME_LIMIT = 80
"""Characters of a design name quoted in a generated file or a message."""

LINE_LIMIT = 240
"""Characters of one escaped line of text (comment lines, headings)."""

_BREAKS = frozenset("\t\n\r\v\f\x1c\x1d\x1e\x1f\x85\u2028\u2029")
_BAD_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Co", "Cn"})
_ELLIPSIS = "..."


def _char(ch: str, ascii_only: bool) -> str:
    if " " <= ch <= "~":
        return ch
    if ch in _BREAKS:
        return " "
    category = unicodedata.category(ch)
    if category in _BAD_CATEGORIES:
        return "?"
    if category in ("Zs", "Zl", "Zp"):
        return " "
    if not ascii_only:
        return ch
    base = [c for c in unicodedata.normalize("NFD", ch) if not unicodedata.combining(c)]
    return base[0] if len(base) == 1 and " " <= base[0] <= "~" else "?"


def clean(text: object, *, limit: int = LINE_LIMIT, ascii_only: bool = False) -> str:
    """One line of printable text of at most ``limit`` characters (rules in the module doc)."""
    raw = text if isinstance(text, str) else str(text)
    head = "".join(_char(ch, ascii_only) for ch in raw[:limit + 1])
    if len(raw) > limit or len(head) > limit:
        head = head[:max(limit - len(_ELLIPSIS), 0)] + _ELLIPSIS
    return head


def display_name(name: object, *, limit: int = NAME_LIMIT) -> str:
    """A design name as it may be quoted anywhere: :func:`clean`, at most ``limit`` chars."""
    return clean(name, limit=limit)


def quoted(name: object, *, limit: int = NAME_LIMIT) -> str:
    """``'name'`` for messages (one line, at most ``limit`` characters of the name)."""
    return f"'{display_name(name, limit=limit)}'"


def plain_line(text: object, *, limit: int = LINE_LIMIT) -> str:
    """Plain-text files (README.txt) and messages: one clean line."""
    return clean(text, limit=limit)


# --- Lua --------------------------------------------------------------------------------------

def lua_comment(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A whole Lua comment line ``-- text``: ASCII, one line, no ``[[``/``]]`` brackets.

    The space after ``--`` means it can never open a long comment ``--[[``; long brackets
    in the text are split anyway so the line stays inert if someone wraps it later.
    """
    body = clean(text, limit=limit, ascii_only=True)
    for pair, split in (("[[", "[ ["), ("]]", "] ]"), ("[=", "[ ="), ("]=", "] =")):
        while pair in body:
            body = body.replace(pair, split)
    return f"-- {body}".rstrip()


def lua_string(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A Lua short string literal ``'...'`` (quotes included): ASCII, quotes and ``\\`` escaped."""
    body = clean(text, limit=limit, ascii_only=True)
    body = body.replace("\\", "\\\\").replace("'", "\\'").replace('"', '\\"')
    return f"'{body}'"


# --- parameter files --------------------------------------------------------------------------

def parm_comment(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A whole ArduPilot ``.parm`` comment line ``# text`` (ASCII, one line)."""
    return f"# {clean(text, limit=limit, ascii_only=True)}".rstrip()


def px4_comment(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A whole QGroundControl ``.params`` comment line ``# text`` (ASCII, no tab, one line)."""
    return f"# {clean(text, limit=limit, ascii_only=True)}".rstrip()


# --- CSV --------------------------------------------------------------------------------------

def csv_comment(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A whole ``#`` header line of a CSV file (one line: no row can be injected)."""
    return f"# {clean(text, limit=limit)}".rstrip()


def csv_cell(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A CSV cell value for :mod:`csv` writers (which quote ``,`` and ``\"``).

    One line; a value starting with ``= + - @`` (a spreadsheet formula) or ``#`` (a comment
    line to readers that skip them) gets a leading ``'``.
    """
    body = clean(text, limit=limit)
    return f"'{body}" if body[:1] in ("=", "+", "-", "@", "#") else body


# --- Markdown ---------------------------------------------------------------------------------

_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|{}~$&#])")
_MD_LINE_START = re.compile(r"^(\s*)([#>+=-]|\d+(?=[.)]))")


def markdown_text(text: object, *, limit: int = LINE_LIMIT) -> str:
    """Markdown inline text, also valid inside a table cell.

    One line; backslash-escapes every character that can start markup inside a line
    (links, images, HTML, code, emphasis, table pipes, entities, math), and a line-start
    marker (heading, list, quote, setext underline) in case the text starts a line.
    """
    body = _MD_SPECIAL.sub(r"\\\1", clean(text, limit=limit).strip())
    match = _MD_LINE_START.match(body)
    if match:
        lead, mark = match.group(1), match.group(2)
        if mark.isdigit():
            end = match.end()
            body = f"{body[:end]}\\{body[end:]}"
        else:
            body = f"{lead}\\{body[len(lead):]}"
    return body


# --- XML, HTML --------------------------------------------------------------------------------

def xml_text(text: object, *, limit: int = LINE_LIMIT) -> str:
    """Text for an :mod:`xml.etree.ElementTree` attribute or element (never a comment).

    ElementTree escapes ``< & > "``; this removes what XML 1.0 cannot carry at all (NUL,
    controls, surrogates, U+FFFE/U+FFFF) and line breaks.
    """
    return clean(text, limit=limit)


def html_text(text: object, *, limit: int = LINE_LIMIT) -> str:
    """HTML text or attribute value: one clean line, ``< > & " '`` as entities."""
    return html.escape(clean(text, limit=limit), quote=True)


# --- C ----------------------------------------------------------------------------------------

def c_string(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A C string literal ``"..."`` (quotes included): ASCII, ``\\ " ?`` escaped (no trigraphs)."""
    body = clean(text, limit=limit, ascii_only=True)
    body = body.replace("\\", "\\\\").replace('"', '\\"').replace("?", "\\?")
    return f'"{body}"'


def c_comment(text: object, *, limit: int = LINE_LIMIT) -> str:
    """A whole C block comment ``/* text */``: ASCII, one line, no ``*/``, ``/*`` or ``??``."""
    body = clean(text, limit=limit, ascii_only=True)
    body = body.replace("*/", "* /").replace("/*", "/ *")
    while "??" in body:  # no trigraphs (-std=c99 translates ??/ and friends)
        body = body.replace("??", "? ?")
    return f"/* {body} */"
