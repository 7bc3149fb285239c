"""Parameter files: ArduPilot ``.parm`` / ``.param``, QGroundControl ``.params``, PX4 scripts.

Accepted line forms (one parameter per line; blank lines and ``#`` comments skipped):

* ``NAME,VALUE`` or ``NAME VALUE`` (Mission Planner / MAVProxy; a trailing ``# …`` is dropped);
* ``VEHICLE COMPONENT NAME VALUE TYPE`` tab- or space-separated (QGroundControl);
* ``param set NAME VALUE`` / ``param set-default NAME VALUE`` (PX4 airframe scripts).

Anything else is counted and quoted in the report, never interpreted. Values are read
with a strict decimal pattern (no ``nan``, ``inf``, ``1_000`` or hexadecimal): a
parameter the import uses whose value is not a finite number is refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from studio.design import Problem
from studio.imports.source import MAX_FACTOR_MAGNITUDE, quote

_NAME = r"[A-Za-z][A-Za-z0-9_]{0,31}"
_VALUE = r"\S+"
_LINE_FORMS = (
    re.compile(rf"param\s+set(?:-default)?\s+({_NAME})\s+({_VALUE})"),
    re.compile(rf"\d+\s+\d+\s+({_NAME})\s+({_VALUE})(?:\s+\d+)?"),
    re.compile(rf"({_NAME})\s*[,\s]\s*({_VALUE})"),
)
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


@dataclass(frozen=True)
class Param:
    """One parameter line."""

    name: str
    """Upper-case parameter name."""
    raw: str
    """The value as written."""
    line: int
    """1-based line number."""

    @property
    def value(self) -> float | None:
        """The value as a finite float, or None if it is not a plain decimal number."""
        if not _DECIMAL.fullmatch(self.raw):
            return None
        v = float(self.raw)
        return v if abs(v) <= MAX_FACTOR_MAGNITUDE else None


@dataclass(frozen=True)
class ParamFile:
    """The parameters of a file (the last line wins for names given twice)."""

    params: dict[str, Param]
    """Name → parameter."""
    repeated: dict[str, tuple[Param, ...]] = field(default_factory=dict)
    """Names given more than once with different values → every line of them."""
    unknown_lines: tuple[tuple[int, str], ...] = ()
    """(line, text) of lines that are neither parameters, comments nor blank."""

    def has(self, name: str) -> bool:
        """True if ``name`` is set."""
        return name in self.params

    def number(self, name: str, problems: list[Problem], *, default: float | None = None,
               integer: bool = False, allowed: str = "a finite number") -> float | None:
        """The value of ``name`` (or ``default`` when absent; a problem when required)."""
        if name in self.repeated:
            lines = ", ".join(f"line {p.line} = {quote(p.raw, 20)}" for p in self.repeated[name])
            problems.append(Problem(name, quote(lines), "given more than once with different "
                                    "values; give it once"))
            return None
        p = self.params.get(name)
        if p is None:
            if default is None:
                problems.append(Problem(name, "(missing)", f"required; {allowed}"))
            return default
        v = p.value
        if v is None or (integer and v != int(v)):
            what = "a finite whole number" if integer else "a finite decimal number"
            problems.append(Problem(f"{name} (line {p.line})", quote(p.raw),
                                    f"{what}; {allowed}"))
            return None
        return v


def read_params(text: str) -> ParamFile:
    """Parse every line of a parameter file (nothing is evaluated)."""
    params: dict[str, Param] = {}
    seen: dict[str, list[Param]] = {}
    unknown: list[tuple[int, str]] = []
    for number, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.strip()
        if not line or line.startswith("#"):
            continue
        if "#" in line:
            line = line.split("#", 1)[0].strip()
        for form in _LINE_FORMS:
            m = form.fullmatch(line)
            if m:
                p = Param(m.group(1).upper(), m.group(2).rstrip(","), number)
                params[p.name] = p
                seen.setdefault(p.name, []).append(p)
                break
        else:
            unknown.append((number, quote(line)))
    repeated = {name: tuple(ps) for name, ps in seen.items()
                if len({p.raw for p in ps}) > 1}
    return ParamFile(params, repeated, tuple(unknown))
