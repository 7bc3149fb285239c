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
from functools import cache
from pathlib import Path
from typing import Any

import tomli_w

from studio.design.fields import DesignError, Problem, parse_section, section_to_toml
from studio.design.model import SCHEMA_VERSION, Design, cross_check, validate
from studio.files import write_atomic

_TOP_LEVEL = ("schema_version", "name", "description")


def assets_dir() -> Path:
    """The ``assets/`` folder: inside the installed package, else the source checkout."""
    here = Path(__file__).resolve().parent.parent
    for candidate in (here / "assets", here.parent / "assets"):
        if (candidate / "presets").is_dir():
            return candidate
    raise FileNotFoundError("studio assets folder not found (expected assets/presets)")


def _section_types() -> dict[str, tuple[type, bool]]:
    """Design fields that are TOML tables: name → (dataclass, required)."""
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
    return out


def design_from_dict(data: dict[str, Any]) -> Design:
    """Build and validate a design from parsed TOML data."""
    problems: list[Problem] = []
    sections = _section_types()
    for key in data:
        if key not in _TOP_LEVEL and key not in sections:
            allowed = ", ".join((*_TOP_LEVEL, *(f"[{s}]" for s in sections)))
            problems.append(Problem(key, data[key], f"unknown key; allowed: {allowed}"))
    version = data.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION or isinstance(version, bool):
        problems.append(Problem("schema_version", version,
                                f"this studio reads schema_version = {SCHEMA_VERSION}"))
    name = data.get("name")
    if not isinstance(name, str) or not name.strip() or len(name) > 80:
        problems.append(
            Problem("name", name, "required; a non-empty text of at most 80 characters")
        )
    description = data.get("description", "")
    if not isinstance(description, str):
        problems.append(Problem("description", description, "a text"))
    built: dict[str, Any] = {}
    for key, (cls, required) in sections.items():
        if key not in data:
            if required:
                problems.append(Problem(key, None, f"required table [{key}] is missing"))
            continue
        built[key] = parse_section(cls, data[key], key, problems)
    if problems:
        raise DesignError(problems)
    design = Design(name=name, description=description, schema_version=SCHEMA_VERSION, **built)
    problems = cross_check(design)
    if problems:
        raise DesignError(problems)
    return validate(design)


def design_to_dict(design: Design) -> dict[str, Any]:
    """TOML-ready dict of a design (round-trips through :func:`design_from_dict`)."""
    out: dict[str, Any] = {"schema_version": design.schema_version, "name": design.name}
    if design.description:
        out["description"] = design.description
    for key in _section_types():
        section = getattr(design, key)
        if section is not None:
            out[key] = section_to_toml(section)
    return out


def loads(text: str) -> Design:
    """Parse a design from TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError([Problem("(file)", "TOML syntax", f"not valid TOML: {exc}")]) from None
    return design_from_dict(data)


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
    path = assets_dir() / "presets" / f"{name}.toml"
    if not path.is_file():
        allowed = "unknown preset; one of " + ", ".join(preset_names())
        raise DesignError([Problem("preset", name, allowed)])
    return loads(path.read_text(encoding="utf-8"))


def load(source: str | os.PathLike[str]) -> Design:
    """Load a design from a preset name or a TOML file path."""
    text_source = str(source)
    path = Path(text_source)
    if path.suffix == ".toml" or os.sep in text_source or path.exists():
        if not path.is_file():
            raise DesignError([Problem("(file)", text_source, "no such design file")])
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise DesignError([Problem("(file)", text_source, f"cannot be read: {exc}")]) from None
        return loads(text)
    return load_preset(text_source)


def design_hash(design: Design) -> str:
    """Stable SHA-256 (hex) of the design's content."""
    canonical = json.dumps(design_to_dict(design), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()


def short_hash(design: Design) -> str:
    """First 8 hex digits of :func:`design_hash`."""
    return design_hash(design)[:8]
