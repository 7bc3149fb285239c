"""Reading and writing design files (TOML), presets and the design hash.

Reading never raises anything but :class:`DesignError`, whose problems name the
key, the value and what is allowed (TOML syntax errors carry their line).
Writing goes to a temporary file that is renamed into place, so a crash never
leaves a half-written design behind.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tomllib
import typing
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from types import MappingProxyType
from typing import Any

import tomli_w

from studio.design.fields import (
    DesignError,
    Problem,
    did_you_mean,
    parse_section,
    section_to_toml,
)
from studio.design.limits import (
    MAX_DESIGN_BYTES,
    capped,
    data_depth_problem,
    pre_parse_problem,
    size_problem,
    text_problems,
)
from studio.design.model import SCHEMA_VERSION, Design, class_problems, cross_check, validate
from studio.design.propulsion import inject_derived
from studio.design.render import one_line
from studio.design.rotors import RotorSpec
from studio.files import write_atomic

_TOP_LEVEL = ("schema_version", "name", "description")

ROTORS_KEY = "rotors"
"""The array of ``[[rotors]]`` tables of a free layout."""


def assets_dir() -> Path:
    """The ``assets/`` folder: inside the installed package, else the source checkout."""
    here = Path(__file__).resolve().parent.parent
    for candidate in (here / "assets", here.parent / "assets"):
        if (candidate / "presets").is_dir():
            return candidate
    raise FileNotFoundError("studio assets folder not found (expected assets/presets)")


@cache
def _section_types() -> Mapping[str, tuple[type, bool]]:
    """Design fields that are TOML tables: name → (dataclass, required), in field order
    (read-only; the type hints are resolved once, not on every read and write)."""
    hints = typing.get_type_hints(Design)
    out: dict[str, tuple[type, bool]] = {}
    for f in dataclasses.fields(Design):
        hint = hints[f.name]
        args = typing.get_args(hint) or (hint,)
        cls = next((a for a in args if dataclasses.is_dataclass(a)), None)
        if cls is None:
            continue
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        out[f.name] = (cls, required)
    return MappingProxyType(out)


def design_from_dict(data: dict[str, Any]) -> Design:
    """Build and validate a design from parsed TOML data."""
    problems: list[Problem] = []
    data, derived = inject_derived(data, problems)
    sections = _section_types()
    for key in data:
        if key not in _TOP_LEVEL and key not in sections and key != ROTORS_KEY:
            allowed = ", ".join((*_TOP_LEVEL, *(f"[{s}]" for s in sections),
                                 f"[[{ROTORS_KEY}]]"))
            hint = did_you_mean(key, (*_TOP_LEVEL, *sections, ROTORS_KEY))
            problems.append(Problem(key, data[key], f"unknown key; {hint}allowed: {allowed}"))
    version = data.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION or isinstance(version, bool):
        problems.append(Problem("schema_version", version,
                                f"this studio reads schema_version = {SCHEMA_VERSION}"))
    name = data.get("name")
    description = data.get("description", "")
    problems += text_problems(name, description, name_given="name" in data)
    built: dict[str, Any] = {}
    for key, (cls, required) in sections.items():
        if key not in data:
            if required:
                problems.append(Problem(key, None, f"required table [{key}] is missing"))
            continue
        try:
            built[key] = parse_section(cls, data[key], key, problems)
        except DesignError as exc:  # a section's own cross-field checks (the manipulator)
            problems += exc.problems
    rotors = _parse_rotors(data.get(ROTORS_KEY), problems) if ROTORS_KEY in data else None
    if isinstance(data.get("airframe"), dict):
        problems += class_problems(data["airframe"], ROTORS_KEY in data)
    if problems:
        raise DesignError(capped(problems))
    design = Design(name=name, description=description, schema_version=SCHEMA_VERSION,
                    derived=derived, rotors=rotors, **built)
    problems = cross_check(design)
    if problems:
        raise DesignError(capped(problems))
    return validate(design)


def _parse_rotors(raw: Any, problems: list[Problem]) -> tuple[RotorSpec, ...] | None:
    """The ``[[rotors]]`` tables (problems appended; None if any table is bad)."""
    if not isinstance(raw, list) or not raw:
        problems.append(Problem(ROTORS_KEY, raw, "an array of [[rotors]] tables, one per rotor "
                                "(position_m, axis, spin, ...)"))
        return None
    before = len(problems)
    specs = [parse_section(RotorSpec, table, f"{ROTORS_KEY}[{k}]", problems)
             for k, table in enumerate(raw, start=1)]
    if len(problems) > before:
        return None
    return tuple(specs)


def design_to_dict(design: Design) -> dict[str, Any]:
    """TOML-ready dict of a design (round-trips through :func:`design_from_dict`)."""
    out: dict[str, Any] = {"schema_version": design.schema_version, "name": design.name}
    if design.description:
        out["description"] = design.description
    for key in _section_types():
        section = getattr(design, key)
        if section is not None:
            table = section_to_toml(section)
            for dotted in design.derived:  # part-derived values are not stated in the file
                sec, name = dotted.split(".")
                if sec == key:
                    table.pop(name, None)
            out[key] = table
    if design.rotors is not None:
        out[ROTORS_KEY] = [section_to_toml(r) for r in design.rotors]
    return out


def loads(text: str) -> Design:
    """Parse a design from TOML text (at most :data:`MAX_DESIGN_BYTES` bytes of UTF-8).

    Size and nesting are checked before the TOML parser runs; parsed data nested
    deeper than the schema allows is refused before it is interpreted.
    """
    return design_from_dict(parse_toml(text))


def parse_toml(text: str, *, kind: str = "design file") -> dict[str, Any]:
    """TOML ``text`` parsed with the design-file limits; :class:`DesignError` otherwise.

    At most :data:`MAX_DESIGN_BYTES` bytes, at most ``MAX_NESTING`` levels (checked
    before parsing, and again on the parsed data); the parser's own failures (syntax,
    recursion, integers of over 4,300 digits) become one problem naming ``(file)``.
    The one owner of reading TOML for every input of the studio (designs, SPEC files,
    lessons: ``kind`` names the file in the nesting refusal).
    """
    if not isinstance(text, str):
        raise DesignError([Problem("(file)", type(text).__name__, "must be TOML text")])
    too_big = size_problem(_utf8_size(text), "(text)")
    if too_big is not None:
        raise DesignError([too_big])
    too_deep = pre_parse_problem(text, kind=kind)
    if too_deep is not None:
        raise DesignError([too_deep])
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError([Problem("(file)", "TOML syntax", f"not valid TOML: {exc}")]) from None
    except RecursionError:
        raise DesignError([Problem("(file)", "TOML syntax",
                                   "nested too deeply for the TOML reader")]) from None
    except ValueError as exc:  # e.g. an integer of more than 4,300 digits
        why = ("an integer with more than 4,300 digits" if "digits" in str(exc)
               else one_line(str(exc)))
        raise DesignError([Problem("(file)", "TOML syntax",
                                   f"not a valid TOML value: {why}")]) from None
    too_deep = data_depth_problem(data, kind=kind)
    if too_deep is not None:
        raise DesignError([too_deep])
    return data


def _utf8_size(text: str) -> int:
    """Bytes of ``text`` in UTF-8, without encoding texts that are clearly too big."""
    if len(text) > MAX_DESIGN_BYTES:
        return len(text)
    return len(text.encode("utf-8", "surrogatepass"))


def dumps(design: Design) -> str:
    """TOML text of a design."""
    header = "# Multirotor Design Studio design file (schema_version 1). Units are in key names.\n"
    return header + tomli_w.dumps(design_to_dict(design))


def save(design: Design, path: str | os.PathLike[str]) -> Path:
    """Write a design atomically (temporary file in the same folder, then rename)."""
    return write_atomic(path, dumps(design))


def preset_names() -> list[str]:
    """Names of the presets shipped in ``assets/presets``."""
    return sorted(p.stem for p in (assets_dir() / "presets").glob("*.toml"))


@cache
def load_preset(name: str) -> Design:
    """Load a preset by name (cached: designs are immutable)."""
    names = preset_names()
    if name not in names:
        raise DesignError([Problem("preset", name, unknown_preset_text(name, names))])
    return loads((assets_dir() / "presets" / f"{name}.toml").read_text(encoding="utf-8"))


def unknown_preset_text(name: str, names: list[str]) -> str:
    """The refusal of an unknown preset, with a "did you mean" suggestion when one is close."""
    return (f"unknown preset; {did_you_mean(name, names)}one of {', '.join(names)} "
            "(or a path to a .toml file)")


def load(source: str | os.PathLike[str]) -> Design:
    """Load a design from a preset name or a TOML file path."""
    text_source = os.fsdecode(source) if isinstance(source, os.PathLike) else str(source)
    path = Path(text_source)
    if path.suffix == ".toml" or os.sep in text_source or _exists(path):
        if not _is_file(path):
            raise DesignError([Problem("(file)", text_source, "no such design file")])
        return loads(read_text_limited(path, text_source))
    return load_preset(text_source)


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except (OSError, ValueError):  # a name too long for the file system, or with NUL
        return False


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def read_text_limited(path: Path, shown: str) -> str:
    """The UTF-8 text of ``path``, refusing files over :data:`MAX_DESIGN_BYTES` unread.

    ``shown`` names the file in refusals (:class:`DesignError`).

    The size is checked before reading and at most limit + 1 bytes are ever read, so
    a file that grows or lies about its size (``/proc``, a device) cannot exhaust memory.
    """
    try:
        too_big = size_problem(path.stat().st_size, shown)
        if too_big is not None:
            raise DesignError([too_big])
        with path.open("rb") as handle:
            data = handle.read(MAX_DESIGN_BYTES + 1)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise DesignError([Problem("(file)", shown, f"cannot be read: {reason}")]) from None
    too_big = size_problem(len(data), shown)
    if too_big is not None:
        raise DesignError([too_big])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DesignError([Problem("(file)", shown, f"is not UTF-8 text (byte {exc.start} "
                                   "cannot be decoded)")]) from None


def design_hash(design: Design) -> str:
    """Stable SHA-256 (hex) of the design's content."""
    canonical = json.dumps(design_to_dict(design), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()


def short_hash(design: Design) -> str:
    """First 8 hex digits of :func:`design_hash`."""
    return design_hash(design)[:8]
