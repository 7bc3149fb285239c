"""One escaping function per output language: hostile text cannot leave its context."""

from __future__ import annotations

import csv
import html
import io
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.exports import escape
from studio.exports.lua_harness import run_script

HOSTILE: tuple[str, ...] = (
    "x\nARMING_CHECK 0\n#",
    "x\npython.builtins.__import__('os').system('touch PWNED')\n--",
    "a]]b--[[c --[==[ ]=]",
    "q'\"\\x\\",
    "nul\x00char\x01\x07\x1b[31m\x7f",
    "<!-- --> <script>alert(1)</script> &amp; ]]>",
    "*/ int evil; /* ??/ ??= \\",
    "| col | # head\n- list\n1. item\n> quote\n===",
    "u\u2028v\u2029w\x85z\r\n\x0b\x0c\x1c\x1d\x1e\x1fend",
    "Drohne Müller ωβ 🚁 ﷺ",
    "\ud800 lone surrogate \udfff",
    "\u202e bidi \u200b zero-width \ufeff bom",
    "=cmd|' /C calc'!A0",
    "[link](javascript:alert(1)) ![img](http://x/y.png) `code` **b** _i_ ~s~ $m$ {x}",
    "x" * 100_000,
    "",
    "   ",
)
"""Hostile texts used by every test of the exporters too."""

BENIGN: tuple[str, ...] = ("prototype", "hexa-x", "fa-hex-alpha-neg-ccw", "Test design 2.1",
                           "my_design (v2), rev. 'b'")

_BREAKS = "\n\r\v\f\x1c\x1d\x1e\x1f\x85\u2028\u2029"
texts = st.text(max_size=300) | st.sampled_from(HOSTILE)


def _one_line(out: str) -> None:
    assert not any(ch in out for ch in _BREAKS)
    assert len(out.splitlines()) <= 1
    assert not re.search(r"[\x00-\x08\x0e-\x1f\x7f]", out)


@settings(max_examples=100, deadline=None)
@given(texts)
def test_clean_gives_one_printable_line_of_bounded_length(text: str) -> None:
    for ascii_only in (False, True):
        out = escape.clean(text, limit=120, ascii_only=ascii_only)
        _one_line(out)
        assert len(out) <= 120
        out.encode("utf-8")  # no lone surrogates
        if ascii_only:
            assert out.isascii()
        assert escape.clean(out, limit=120, ascii_only=ascii_only) == out  # idempotent


@pytest.mark.parametrize("text", BENIGN)
def test_benign_text_passes_unchanged(text: str) -> None:
    for fn in (escape.clean, escape.display_name, escape.plain_line, escape.xml_text,
               escape.csv_cell):
        assert fn(text) == text
    assert escape.lua_comment(text) == f"-- {text}"
    assert escape.parm_comment(text) == escape.px4_comment(text) == f"# {text}"
    assert escape.csv_comment(text) == f"# {text}"
    assert escape.lua_string(text) == "'" + text.replace("'", "\\'") + "'"
    assert escape.c_comment(text) == f"/* {text} */"
    assert escape.markdown_text(text) == text.replace("_", "\\_")


def test_long_text_is_capped_with_an_ellipsis() -> None:
    out = escape.display_name("y" * 10_000_000)
    assert len(out) == escape.NAME_LIMIT and out.endswith("...")
    assert escape.quoted("y" * 1000) == f"'{'y' * (escape.NAME_LIMIT - 3)}...'"


@settings(max_examples=40, deadline=None)
@given(st.lists(texts, min_size=1, max_size=4))
def test_lua_literals_and_comments_stay_inert(items: list[str]) -> None:
    lines = []
    for text in items:
        lines += [escape.lua_comment(text), f"gcs:send_text(6, {escape.lua_string(text)})"]
    run = run_script("\n".join(lines))
    assert [c.name for c in run.calls] == ["gcs:send_text"] * len(items)
    assert [c.args[1] for c in run.calls] == [escape.clean(t, ascii_only=True) for t in items]


def test_lua_comment_never_opens_a_long_comment() -> None:
    for text in ("[[", "[==[", "]]", "[=[ x"):
        line = escape.lua_comment(text)
        run = run_script(f"{line}\ngcs:send_text(6, 'after')\n-- ]]")
        assert [c.args for c in run.calls] == [(6, "after")]


@settings(max_examples=100, deadline=None)
@given(texts)
def test_parameter_comment_lines(text: str) -> None:
    for fn in (escape.parm_comment, escape.px4_comment):
        out = fn(text)
        _one_line(out)
        assert out.startswith("#") and out.isascii() and "\t" not in out


@settings(max_examples=100, deadline=None)
@given(st.lists(texts, min_size=1, max_size=5))
def test_csv_comment_and_cells_round_trip(items: list[str]) -> None:
    buf = io.StringIO()
    for text in items:
        buf.write(escape.csv_comment(text) + "\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["a", "b"])
    writer.writerow([escape.csv_cell(t) for t in items])
    lines = buf.getvalue().splitlines()
    assert len(lines) == len(items) + 2
    body = [ln for ln in lines if not ln.startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(body) + "\n")))
    assert rows[0] == ["a", "b"] and rows[1] == [escape.csv_cell(t) for t in items]
    assert not any(cell[:1] in "=+-@#" for cell in rows[1] if cell)


_MD_SPECIALS = set("\\`*_[]<>|{}~$&#")


@settings(max_examples=100, deadline=None)
@given(texts)
def test_markdown_text_has_no_live_markup(text: str) -> None:
    out = escape.markdown_text(text)
    _one_line(out)
    live = re.sub(r"\\.", "", out)  # drop every backslash escape: nothing special may remain
    assert not (set(live) & _MD_SPECIALS)
    assert not re.match(r"\s*([#>+=-]|\d+[.)])", out)


@settings(max_examples=150, deadline=None)
@given(texts)
def test_xml_text_round_trips_through_elementtree(text: str) -> None:
    value = escape.xml_text(text)
    root = ET.Element("r", {"a": value})
    root.text = value
    back = ET.fromstring(ET.tostring(root, encoding="unicode"))
    assert back.get("a") == value and (back.text or "") == value


@settings(max_examples=150, deadline=None)
@given(texts)
def test_html_text_is_inert(text: str) -> None:
    out = escape.html_text(text)
    _one_line(out)
    assert not set(out) & set("<>\"'")
    assert html.unescape(out) == escape.clean(text)


@settings(max_examples=100, deadline=None)
@given(texts)
def test_c_literals_and_comments_have_no_live_sequences(text: str) -> None:
    lit = escape.c_string(text)
    assert lit.startswith('"') and lit.endswith('"') and lit.isascii()
    inner = re.sub(r"\\.", "", lit[1:-1])
    assert not set(inner) & set('"\\?')
    comment = escape.c_comment(text)
    assert comment.startswith("/* ") and comment.endswith(" */") and comment.isascii()
    assert "*/" not in comment[3:-3] and "/*" not in comment[3:-3] and "??" not in comment
    _one_line(comment)


def test_c_literals_and_comments_compile_and_keep_their_text(tmp_path: Path) -> None:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    rows = [f"    {escape.c_comment(t)}\n    {escape.c_string(t)}," for t in HOSTILE]
    src = tmp_path / "t.c"
    src.write_text("#include <stdio.h>\nstatic const char *const S[] = {\n" + "\n".join(rows)
                   + "\n};\nint main(void) {\n    for (unsigned i = 0; i < sizeof S / sizeof *S;"
                   " i++) printf(\"%s\\n\", S[i]);\n    return 0;\n}\n", encoding="ascii")
    exe = tmp_path / "t"
    subprocess.run([cc, "-std=c99", "-Wall", "-Werror", str(src), "-o", str(exe)], check=True,
                   capture_output=True, timeout=60)
    out = subprocess.run([str(exe)], check=True, capture_output=True, timeout=10).stdout.decode()
    assert out.split("\n")[:-1] == [escape.clean(t, ascii_only=True) for t in HOSTILE]
