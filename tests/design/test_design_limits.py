"""Loading limits and refusal messages (issue 10 §1 name rule, §2; issue 13 messages, presets).

Names are restricted to a safe set; descriptions are bounded free text; files over
1 MB are refused unread; deep nesting is refused before (and after) the TOML parser;
every refusal is one line quoting at most ~80 characters of a value, in TOML terms.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.design import DesignError, Problem, dumps, load, load_preset, loads, with_changes
from studio.design.limits import MAX_DESIGN_BYTES, MAX_NESTING, MAX_PROBLEMS, NAME_MAX_CHARS
from studio.design.render import render_value

PROTO = load_preset("prototype")
PROTO_TOML = dumps(PROTO)


def _with_top(**top: object) -> str:
    data = tomllib.loads(PROTO_TOML)
    data.update(top)
    return tomli_w.dumps(data)


def _refusal(text: str) -> list[Problem]:
    with pytest.raises(DesignError) as info:
        loads(text)
    for problem in info.value.problems:
        line = str(problem)
        assert "\n" not in line and "\r" not in line and len(line) < 1000, line
    return info.value.problems


# --- the name ---------------------------------------------------------------------------------

GOOD_NAMES = ["prototype", "fa-hex-alpha-pos-cw", "My Hex 1", "v1.2_final", "X", "a" * 64,
              "0day", "hexa x.v2"]
BAD_NAMES = [
    "", " ", " lead", "trail ", "x\nARMING_CHECK 0\n#", "my\rname", "tab\tname", "nul\0",
    "a" * 65, "-rf", ".hidden", "_x", "quote\"", "it's", "semi;colon", "back\\slash",
    "a/b", "<!--", "]]", "Hexa Süd", "naïve", "\u202eevil", "emoji 🚁", "#1", "per%cent",
]


@pytest.mark.parametrize("name", GOOD_NAMES)
def test_good_names_are_accepted(name: str) -> None:
    assert loads(_with_top(name=name)).name == name
    assert with_changes(PROTO, None, name=name).name == name


@pytest.mark.parametrize("name", BAD_NAMES)
def test_bad_names_are_refused_at_load_and_in_validate(name: str) -> None:
    (problem,) = _refusal(_with_top(name=name))
    assert problem.key == "name" and problem.value == name
    text = str(problem)
    assert text.startswith(f"name = {render_value(name)}: ")
    assert "ASCII letters" in text and f"1 to {NAME_MAX_CHARS} characters" in text
    with pytest.raises(DesignError) as info:
        with_changes(PROTO, None, name=name)
    assert [p.key for p in info.value.problems] == ["name"]


def test_missing_or_non_text_name() -> None:
    data = tomllib.loads(PROTO_TOML)
    del data["name"]
    (problem,) = _refusal(tomli_w.dumps(data))
    assert str(problem).startswith("name = (missing): required; 1 to 64 characters")
    (problem,) = _refusal(_with_top(name=12))
    assert str(problem).startswith("name = 12: ")


def test_the_injection_name_of_issue_10_is_refused_on_one_line() -> None:
    (problem,) = _refusal(_with_top(name="x\nARMING_CHECK 0\n#"))
    assert str(problem).startswith('name = "x\\nARMING_CHECK 0\\n#": ')


def test_every_preset_name_follows_the_rule() -> None:
    from studio.design import preset_names
    from studio.design.limits import name_ok

    assert all(name_ok(load(p).name) for p in preset_names())


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=80))
def test_any_name_is_either_safe_or_refused(name: str) -> None:
    try:
        design = with_changes(PROTO, None, name=name)
    except DesignError as exc:
        assert [p.key for p in exc.problems] == ["name"]
        assert "\n" not in str(exc.problems[0])
        return
    assert design.name.isascii() and design.name.isprintable()
    assert 1 <= len(design.name) <= 64 and design.name[0].isalnum()
    assert set(design.name) <= set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                   "0123456789-_. ")


# --- the description --------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["", "Hexa Süd — β = 30°, 日本語", "two\nlines\tand tab",
                                  "x" * 2000])
def test_free_text_descriptions_are_accepted(text: str) -> None:
    assert loads(_with_top(description=text)).description == text


@pytest.mark.parametrize("text", ["x" * 2001, "nul\0", "esc\x1b[31m", "cr\r", "del\x7f",
                                  "\u2028", "bidi \u202e", "bell\x07", 5])
def test_bad_descriptions_are_refused(text: object) -> None:
    (problem,) = _refusal(_with_top(description=text))
    assert problem.key == "description" and "at most 2000 characters" in str(problem)
    with pytest.raises(DesignError, match="description"):
        with_changes(PROTO, None, description=text)


# --- size -------------------------------------------------------------------------------------

def test_text_over_the_limit_is_refused_before_parsing() -> None:
    huge = 'name = "' + "a" * MAX_DESIGN_BYTES + '"\n'  # would parse fine, but too big
    (problem,) = _refusal(huge)
    assert problem.key == "(file)" and "1,000,000 bytes" in str(problem)
    # multi-byte characters count as bytes: 400,000 × 3 bytes > 1 MB
    (problem,) = _refusal("# " + "€" * 400_000)
    assert "at most 1,000,000 bytes" in str(problem)


def test_file_over_the_limit_is_refused_unread(tmp_path: Path) -> None:
    path = tmp_path / "big.toml"
    with path.open("wb") as handle:  # 8 GB sparse file: reading it would exhaust memory
        handle.truncate(8 * 1024**3)
    with pytest.raises(DesignError) as info:
        load(path)
    (problem,) = info.value.problems
    assert "8,589,934,592 bytes" in str(problem) and "at most 1,000,000 bytes" in str(problem)
    path.write_bytes(b"#" * (MAX_DESIGN_BYTES + 1))
    with pytest.raises(DesignError, match="at most 1,000,000 bytes"):
        load(path)


def test_file_at_the_limit_is_read(tmp_path: Path) -> None:
    path = tmp_path / "padded.toml"
    body = PROTO_TOML.encode()
    path.write_bytes(body + b"#" * (MAX_DESIGN_BYTES - len(body)))
    assert os.path.getsize(path) == MAX_DESIGN_BYTES
    assert load(path) == PROTO


def test_file_that_is_not_utf8_or_not_a_file(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "Süd"'.encode("latin-1"))
    with pytest.raises(DesignError, match="not UTF-8"):
        load(path)
    for source in (tmp_path, tmp_path / "missing.toml", "x" * 5000, "a\0b.toml"):
        with pytest.raises(DesignError):
            load(source)


# --- nesting ----------------------------------------------------------------------------------

NESTED = {
    "500 nested arrays": "x = " + "[" * 500 + "]" * 500 + "\n",
    "500 nested inline tables": "x = " + "{a = " * 500 + "1" + "}" * 500 + "\n",
    "3000 nested arrays": "x = " + "[" * 3000 + "]" * 3000 + "\n",
    "unclosed arrays": "x = " + "[" * 10_000 + "\n",
    "1000-level dotted key": ".".join(["a"] * 1000) + " = 1\n",
    "1000-level table header": "[" + ".".join(["a"] * 1000) + "]\nb = 1\n",
    "deep inside a section": PROTO_TOML + "\n[rotor.a.b.c.d.e.f.g.h]\nx = 1\n",
}


@pytest.mark.parametrize("text", NESTED.values(), ids=NESTED.keys())
def test_deep_nesting_is_refused_with_a_message(text: str) -> None:
    (problem,) = _refusal(text)
    assert problem.key == "(file)" and f"nested more than {MAX_NESTING} levels" in str(problem)


def test_brackets_in_strings_and_comments_do_not_count() -> None:
    data = tomllib.loads(PROTO_TOML)
    data["description"] = "[[[[[[[[[[{{{{{{{{{{ ''' \"\"\" "
    text = tomli_w.dumps(data) + "# [[[[[[[[[[[[[[[[[[[[\n"
    text = text.replace('name = "prototype"', "name = 'prototype' # {{{{{{{{{{{{{{\n"
                        "# '''[[[[[[[[[[[[[[[[[[[[''' \"\"\"")
    assert loads(text).description == data["description"]
    data.pop("description")
    multi = ('description = """a ""[[[[[[[[[[[[[[""""\n'
             + "# a comment: ''' and [[[[[[[[[[[[\n" + tomli_w.dumps(data))
    assert loads(multi).description == 'a ""[[[[[[[[[[[[[["'


def test_huge_integers_are_refused() -> None:
    (problem,) = _refusal(PROTO_TOML.replace("mass_kg = 3.188", "mass_kg = " + "9" * 5000))
    assert "not a valid TOML value" in str(problem)
    (problem,) = _refusal(PROTO_TOML.replace("mass_kg = 3.188", "mass_kg = " + "9" * 400))
    assert str(problem).startswith("body.mass_kg = (an integer of about 40")
    assert "digits): a mass in kg from 0.01 to 1000" in str(problem)


# --- messages ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("value", "shown"), [
    (None, "(missing)"),
    (True, "true"),
    (False, "false"),
    ({"thrust_coeff": 3e-05}, "{thrust_coeff = 3e-05}"),
    ({"odd key": [1, "a"]}, '{"odd key" = [1, "a"]}'),
    ("30", '"30"'),
    ('say "hi"\\', '"say \\"hi\\"\\\\"'),
    ([1.0, -2, True], "[1.0, -2, true]"),
    (float("inf"), "inf"),
    (float("nan"), "nan"),
    (1e100, "1e+100"),
    ("tab\tnul\0bidi\u202e", '"tab\\tnul\\u0000bidi\\u202e"'),
])
def test_values_are_shown_in_the_files_language(value: object, shown: str) -> None:
    assert str(Problem("rotor.x", value, "allowed")) == f"rotor.x = {shown}: allowed"


def test_a_section_given_as_a_value_is_shown_as_a_table() -> None:
    problems = _refusal("rotr = 1\n" + PROTO_TOML)
    assert any(str(p).startswith("rotr = 1: unknown key") for p in problems)
    data = tomllib.loads(PROTO_TOML)
    data["rotr"] = {"thrust_coeff": 3e-05}
    (problem,) = _refusal(tomli_w.dumps(data))
    assert str(problem).startswith("rotr = {thrust_coeff = 3e-05}: unknown key")
    assert "None" not in str(problem) and "'" not in str(problem).split(":")[0]


def test_long_values_are_cut_with_their_size() -> None:
    (problem,) = _refusal(_with_top(name="n" * 900_000))
    text = str(problem)
    assert text.startswith('name = "' + "n" * 79 + "… (900000 characters): ")
    assert len(text) < 400
    line = str(Problem("body.x", list(range(100_000)), "a list"))
    assert "… (100000 items)" in line and len(line) < 200


def test_user_keys_are_escaped_and_cut() -> None:
    data = tomllib.loads(PROTO_TOML)
    data["airframe"]["evil\nkey" + "k" * 500] = 1
    (problem,) = _refusal(tomli_w.dumps(data))
    text = str(problem)
    assert "\n" not in text and "\\n" in text and len(text) < 600


def test_a_flood_of_problems_is_capped() -> None:
    data = tomllib.loads(PROTO_TOML)
    data["airframe"].update({f"k{i}": i for i in range(10_000)})
    problems = _refusal(tomli_w.dumps(data))
    assert len(problems) == MAX_PROBLEMS
    assert "9951 more problems" in str(problems[-1])


def test_misspelled_preset_gets_a_suggestion() -> None:
    with pytest.raises(DesignError) as info:
        load("protoype")
    text = str(info.value)
    assert "did you mean 'prototype'?" in text and "quad-x" in text
    with pytest.raises(DesignError) as info:
        load("zzzzzz")
    assert "did you mean" not in str(info.value) and "unknown preset" in str(info.value)


def test_preset_names_cannot_reach_other_files() -> None:
    for name in ("../presets/prototype", "..", "prototype.toml/..", "x" * 10_000):
        with pytest.raises(DesignError, match="unknown preset"):
            load_preset(name)


def test_misspelled_keys_get_a_suggestion() -> None:
    text = PROTO_TOML.replace("tilt_deg = 30.0", "tilt = 30.0")
    problems = [str(p) for p in _refusal("nmae = 'x'\n" + text)]
    assert any(p.startswith("nmae = \"x\": unknown key; did you mean 'name'?") for p in problems)
    assert any(p.startswith("airframe.tilt = 30.0: unknown key; did you mean 'tilt_deg'?")
               for p in problems)
