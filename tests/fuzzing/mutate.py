"""Hostile design files made from the shipped presets.

Two kinds of mutation, both driven by a :class:`random.Random`:

- structured (:func:`mutate_data`): parse a preset, change values (type swaps, huge, tiny,
  negative, non-finite and "NaN-as-string" numbers, −0.0, empty / huge / hostile strings,
  arrays of the wrong length, per-rotor lists with the wrong rotor count, every orientation
  class, unknown keys, missing keys and sections), write TOML again;
- textual (:func:`mutate_text`): byte flips, truncation, deep nesting, duplicated keys and
  sections, inserted junk lines, deleted or repeated lines — files the TOML parser sees raw.

:func:`design_bytes` picks one of them (or several in a row) and returns the file's bytes.
"""

from __future__ import annotations

import copy
import math
import random
import tomllib
from functools import cache
from pathlib import Path
from typing import Any

import tomli_w

PRESETS_DIR = Path(__file__).resolve().parents[2] / "assets" / "presets"
"""The shipped presets every mutation starts from."""

CLASSES = ("J", "K1", "K2", "Q1", "Q2", "Q3", "Q4", "S1", "S2")
"""Orientation classes of seed Table 2.1 (plus junk added by the mutators)."""

HOSTILE_TEXT: tuple[str, ...] = (
    "", " ", "x\nARMING_CHECK 0\n#", "my--design", "a]]b", "]]", "--[[", "<!--", "-->",
    "a\x00b", "\x00", 'quote"inside', "it's", "back\\slash", "tab\there", "cr\rlf",
    "Hexa Süd", "日本語", "\u202etxet", "\u2028line", "\ufeffbom", "emoji 🚁", "-x", ".hidden",
    "trailing ", "a" * 64, "a" * 65, "$(touch pwned)", "`id`", "%s%n", "{0}", "../../etc",
    "CON", "x" * 2_000, "x" * 2_001, "é" * 300, "<script>alert(1)</script>", "&amp;",
    "]]=]]--\n\x00<!--",
)
"""Strings that break comments, quotes, lines, XML, shells, format strings or file names."""

NUMBERS: tuple[Any, ...] = (
    0, -0.0, 0.0, 1, -1, 2, 3, 5, 7, 13, 100, -100, 1e308, -1e308, 1.7976931348623157e308,
    1e-308, 5e-324, -5e-324, 1e-200, 1e200, 1e100, 1e-100, math.inf, -math.inf, math.nan,
    10**30, -(10**30), 2**63, -(2**63) - 1, 2**64, 0.5, 89.999999, 90.0, 180.0, 360.000001,
    -360.0, 1e-10, 10.000001, 0.049999, 1000.0001, 0.01, 12, 14, 4, 6,
)
"""Numbers at, beyond and far beyond every documented bound."""

STRINGY_NUMBERS = ("nan", "NaN", "inf", "-inf", "1e308", "3e-05", "0x10", "1_000", "", "six")
"""Numbers written as text (a type error the loader must name)."""

BOUNDS: dict[str, tuple[float, float]] = {
    "tilt_deg": (0.0, 89.999), "cross_span_m": (0.05, 10.0), "comparator_span_m": (0.05, 10.0),
    "thrust_coeff": (1e-10, 10.0), "drag_coeff": (1e-13, 1.0), "max_speed_rad_s": (1.0, 1e4),
    "time_constant_s": (1e-4, 10.0), "mass_kg": (0.01, 1000.0), "payload_kg": (0.0, 100.0),
    "position_d1": (0.01, 1000.0), "attitude_d3": (0.01, 1000.0), "adaptive_gain": (1e-9, 100.0),
    "cascade_max_tilt_deg": (1e-6, 89.999), "cascade_rate_ki": (0.0, 1e4),
}
"""Documented ranges (``assets/DESIGN-FILE.md``) of some keys: :func:`mutate_data` also puts
values exactly on, and just inside, these bounds — valid files at the corners."""

MAX_TEXT_BYTES = 300_000
"""Mutated files stay below this (the 1 MB limit is exercised by a dedicated mutation)."""


@cache
def preset_texts() -> dict[str, str]:
    """``{preset name: TOML text}`` of every shipped preset."""
    return {p.stem: p.read_text(encoding="utf-8") for p in sorted(PRESETS_DIR.glob("*.toml"))}


def _leaves(data: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths (keys and list indices) of every value inside ``data``, tables and lists too."""
    out: list[tuple[Any, ...]] = [path] if path else []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _leaves(v, (*path, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _leaves(v, (*path, i))
    return out


def _get(data: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        data = data[p]
    return data


def _set(data: Any, path: tuple[Any, ...], value: Any) -> None:
    _get(data, path[:-1])[path[-1]] = value


def _delete(data: Any, path: tuple[Any, ...]) -> None:
    del _get(data, path[:-1])[path[-1]]


def hostile_text(rng: random.Random) -> str:
    """A hostile string, sometimes glued from two or repeated."""
    s = rng.choice(HOSTILE_TEXT)
    roll = rng.random()
    if roll < 0.2:
        s += rng.choice(HOSTILE_TEXT)
    elif roll < 0.25:
        s = (s or "x") * rng.choice((10, 1000, 30_000))
    return s[:200_000]


def _number(rng: random.Random) -> Any:
    if rng.random() < 0.7:
        return rng.choice(NUMBERS)
    return rng.choice((-1, 1)) * 10.0 ** rng.uniform(-320, 308.2)


def _any_value(rng: random.Random, old: Any) -> Any:
    """A replacement for ``old``: a type swap, a hostile number or string, a list or table."""
    roll = rng.random()
    if roll < 0.45:
        return _number(rng)
    if roll < 0.6:
        return rng.choice(STRINGY_NUMBERS)
    if roll < 0.7:
        return hostile_text(rng)
    if roll < 0.77:
        return rng.choice((True, False))
    if roll < 0.85:
        return [_number(rng) for _ in range(rng.choice((0, 1, 2, 3, 4, 5, 7, 13)))]
    if roll < 0.9:
        return {"value": old} if not isinstance(old, dict) else [old]
    if roll < 0.95 and isinstance(old, list) and old:  # wrong length
        if rng.random() < 0.5:
            return old[: rng.randrange(len(old))]
        return [*old, *old[: rng.randrange(1, 4)]]
    return [[_number(rng)] * 3] * rng.choice((2, 3, 4))


def _per_rotor(rng: random.Random, data: dict[str, Any], *, valid: bool = False) -> None:
    """Orientation class and per-rotor lists, of the right or (unless ``valid``) a wrong
    length or with values out of range."""
    af = data.setdefault("airframe", {})
    if not isinstance(af, dict):
        return
    af["orientation_class"] = rng.choice(CLASSES if valid else (*CLASSES, "s1", "X", "", "K3"))
    n = af.get("rotor_count", 6)
    n = n if isinstance(n, int) and 0 <= n <= 64 else 6
    if valid:
        n = af["rotor_count"] = rng.choice((4, 6, 6, 8, 10, 12))
    elif rng.random() < 0.4:
        af["rotor_count"] = rng.choice((2, 3, 4, 5, 6, 8, 10, 12, 14, 0, -6))
    if valid and af["orientation_class"] == "S1":
        for key in ("alpha_deg", "beta_deg", "spin"):
            af.pop(key, None)
        return
    bad = 0.0 if valid else 1.0
    for key, draw in (
            ("alpha_deg", lambda: rng.choice((90.0, -90.0, rng.uniform(-360 - 40 * bad,
                                                                       360 + 40 * bad)))),
            ("beta_deg", lambda: rng.choice((0.0, 30.0, rng.uniform(-10 * bad, 179.9 + bad)))),
            ("spin", lambda: rng.choice((1, -1, 1, -1, *((0, 2) if bad else ()))))):
        if valid or rng.random() < 0.75:
            length = n if valid or rng.random() < 0.6 else rng.choice((0, 1, n - 1, n + 1, 2 * n))
            af[key] = [draw() for _ in range(max(length, 0))]


def _corner(rng: random.Random, data: dict[str, Any]) -> None:
    """Put one documented key on (or just inside) its bound: a valid, extreme file."""
    for table in rng.sample(("airframe", "rotor", "body", "control", "manipulator"), 5):
        section = data.get(table)
        if isinstance(section, dict):
            keys = [k for k in section if k in BOUNDS]
            if keys:
                key = rng.choice(keys)
                lo, hi = BOUNDS[key]
                section[key] = rng.choice((lo, hi, lo + (hi - lo) * 1e-9, hi * (1 - 1e-12)))
                if table == "rotor" and key in ("thrust_coeff", "drag_coeff"):  # keep d/b
                    ratio = rng.choice((1e-4, 1.0, 0.0155))
                    b = section.get("thrust_coeff")
                    b = b if isinstance(b, float | int) and not isinstance(b, bool) else 3e-5
                    section["drag_coeff"] = float(b) * ratio
                return


def mutate_data(rng: random.Random, data: dict[str, Any], *, steps: int = 1) -> dict[str, Any]:
    """A mutated deep copy of the parsed design ``data`` (``steps`` mutations in a row)."""
    data = copy.deepcopy(data)
    for _ in range(steps):
        paths = _leaves(data)
        kind = rng.random()
        if kind < 0.2:
            _corner(rng, data)
        elif kind < 0.5 and paths:
            path = rng.choice(paths)
            _set(data, path, _any_value(rng, _get(data, path)))
        elif kind < 0.6 and paths:
            _delete(data, rng.choice(paths))
        elif kind < 0.7:
            data.pop(rng.choice(("airframe", "rotor", "body", "control", "manipulator",
                                 "name", "schema_version", "description")), None)
        elif kind < 0.77:
            tables = [p for p in paths if isinstance(_get(data, p), dict)] or [()]
            table = _get(data, rng.choice(tables)) if tables != [()] else data
            table[rng.choice(("bogus", "Thrust_Coeff", "tilt_deg ", "python", "__class__",
                              "\u00e9", "rotor_count"))] = _any_value(rng, 1)
        elif kind < 0.9:
            _per_rotor(rng, data)
        else:
            data["name"] = hostile_text(rng)
            if rng.random() < 0.5:
                data["description"] = hostile_text(rng)
    return data


def _deep(rng: random.Random, depth: int) -> str:
    kind = rng.randrange(3)
    if kind == 0:
        return "deep = " + "[" * depth + "1" + "]" * depth + "\n"
    if kind == 1:
        return "deep = " + "{a = " * depth + "1" + "}" * depth + "\n"
    return ".".join(["a"] * depth) + " = 1\n"


def mutate_text(rng: random.Random, text: str) -> bytes:
    """The bytes of ``text`` after one raw mutation."""
    raw = text.encode("utf-8")
    kind = rng.randrange(10)
    lines = text.splitlines(keepends=True) or [""]
    if kind == 0 and raw:  # byte flips
        buf = bytearray(raw)
        for _ in range(rng.choice((1, 1, 2, 5, 20))):
            buf[rng.randrange(len(buf))] = rng.randrange(256)
        return bytes(buf)
    if kind == 1:  # truncation
        return raw[: rng.randrange(len(raw) + 1)]
    if kind == 2:  # deep nesting, at a random line
        depth = rng.choice((5, 8, 9, 10, 50, 500, 1000, 5000))
        lines.insert(rng.randrange(len(lines) + 1), _deep(rng, depth))
    elif kind == 3:  # a duplicated key or section line
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(lines))
    elif kind == 4:  # delete some lines
        for _ in range(rng.choice((1, 2, 5))):
            if lines:
                del lines[rng.randrange(len(lines))]
    elif kind == 5:  # junk lines
        junk = rng.choice(("[airframe]\n", "[[airframe]]\n", "[rotor.extra]\n", "x = \n",
                           "= 1\n", 'name = "a"\n', "\x00\n", "[]\n", "a = [1,\n", '"""\n',
                           "tilt_deg = 1e309\n", "mass_kg = nan\n", "rotor_count = 1e1\n",
                           "inertia_kg_m2 = [[1,0,0],[0,1,0]]\n", "\ufeff", "\r\n",
                           "[manipulator.a.b.c]\n"))
        lines.insert(rng.randrange(len(lines) + 1), junk)
    elif kind == 6:  # swap two lines
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == 7:  # a hostile name written raw (TOML escapes it when quoted)
        name = hostile_text(rng).replace("\\", "\\\\").replace('"', '\\"')
        lines = [f'name = "{name}"\n' if ln.startswith("name") else ln for ln in lines]
    elif kind == 8:  # non-UTF-8 or a BOM
        return rng.choice((b"\xff\xfe", b"\xef\xbb\xbf", b"\xc3")) + raw
    else:  # a number replaced in the text
        out = []
        for ln in lines:
            if "=" in ln and rng.random() < 0.15:
                key = ln.split("=", 1)[0]
                value = rng.choice(("1e309", "-0.0", "nan", "+inf", "1e-400", "0x7f",
                                    "9" * 5000, "1_0", ".5", "1e", "true", "[]"))
                ln = f"{key}= {value}\n"
            out.append(ln)
        lines = out
    return "".join(lines).encode("utf-8", "surrogatepass")


def _dump(data: dict[str, Any]) -> bytes:
    try:
        return tomli_w.dumps(data).encode("utf-8", "surrogatepass")
    except (TypeError, ValueError, RecursionError):  # something tomli-w cannot write
        return b""


def design_bytes(rng: random.Random, *, preset: str | None = None) -> bytes:
    """One hostile design file made from ``preset`` (default: a random preset)."""
    texts = preset_texts()
    text = texts[preset or rng.choice(sorted(texts))]
    roll = rng.random()
    if roll < 0.02:  # over the size limit
        return text.encode() + b"#" + b"x" * rng.choice((1_000_000, 2_000_000)) + b"\n"
    if roll < 0.06:  # exactly as shipped
        return text.encode()
    if roll < 0.25:  # extreme but mostly valid: range corners, every class, per-rotor lists
        data = tomllib.loads(text)
        for _ in range(rng.choice((1, 2, 3))):
            if rng.random() < 0.6:
                _corner(rng, data)
            else:
                _per_rotor(rng, data, valid=True)
        return _dump(data)
    if roll < 0.66:
        out = _dump(mutate_data(rng, tomllib.loads(text), steps=rng.choice((1, 1, 1, 2, 3))))
        if out and rng.random() < 0.15:
            out = mutate_text(rng, out.decode("utf-8", "replace"))
    else:
        out = mutate_text(rng, text)
        if rng.random() < 0.2:
            out = mutate_text(rng, out.decode("utf-8", "replace"))
    return out[:MAX_TEXT_BYTES] if len(out) > MAX_TEXT_BYTES and rng.random() < 0.5 else out
