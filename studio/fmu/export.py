"""The ``fmu`` export format: build, validate, and hand the bundle writer the ``.fmu`` bytes.

:func:`export_fmu` is the one entry point (CLI through the export registry, and the
studio app's download): it builds the FMU in memory, validates it (fmpy's checks and the
comparison with the Python plant, :mod:`studio.fmu.validate`) and returns the bytes with
the validation report. A failed validation raises and produces nothing. Importing this
module registers the format ``fmu`` with :mod:`studio.exports.bundle`.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from studio.design import Design
from studio.fmu.build import BuiltFmu, FmuError, Progress, build_fmu
from studio.fmu.validate import validate_fmu_bytes

if TYPE_CHECKING:
    from studio.exports.bundle import ExportResult

_CACHE: dict[Design, FmuExport] = {}
_CACHE_SIZE = 4


@dataclass(frozen=True)
class FmuExport:
    """A validated FMU."""

    filename: str
    """``<design-name>.fmu`` (file-system-safe slug of the design name)."""
    data: bytes
    """The FMU archive."""
    report: dict[str, Any]
    """JSON-able validation report (goes into the export manifest)."""
    built: BuiltFmu
    """Build facts (identifier, GUID, platform, compiler, variable table)."""


def _slug(name: str) -> str:
    from studio.exports.bundle import slugify

    return slugify(name)


def stderr_progress() -> Progress:
    """A progress callback printing each step on stderr (a live line on a terminal)."""
    tty = sys.stderr.isatty()

    def show(message: str) -> None:
        if tty:
            sys.stderr.write(f"\r\033[Kstudio fmu: {message}")
            if message.startswith("done"):
                sys.stderr.write("\n")
        else:
            sys.stderr.write(f"studio fmu: {message}\n")
        sys.stderr.flush()

    return show


def export_fmu(design: Design, *, progress: Progress | None = None) -> FmuExport:
    """Build and validate ``design``'s FMU (cached per design).

    Raises :class:`studio.design.DesignError` (invalid design) or :class:`FmuError` (no
    compiler, compile failure, design cannot hover, validation failure).
    """
    cached = _CACHE.get(design)
    if cached is not None:
        return cached
    say = progress or (lambda _msg: None)
    built = build_fmu(design, progress=say)
    report = validate_fmu_bytes(built.data, design, built.layout, progress=say)
    report = {
        "fmi_version": "2.0", "fmi_types": ["CoSimulation", "ModelExchange"],
        "model_identifier": built.model_identifier, "guid": built.guid,
        "platform": built.platform, "compiler": built.compiler,
        "variables": len(built.layout.variables), "states": built.layout.state_count,
        **report,
        "passed": True,
    }
    worst = {mode: max(c[mode]["max_rel_error"] for c in report["comparison"]["cases"].values())
             for mode in ("cs", "me")}
    say(f"done: validated (max relative error CS {worst['cs']:.2g}, ME {worst['me']:.2g})")
    out = FmuExport(filename=f"{_slug(design.name)}.fmu", data=built.data, report=report,
                    built=built)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[design] = out
    return out


def fmu_format(design: Design) -> ExportResult:
    """The registered ``fmu`` exporter: ``{<design-name>.fmu: bytes}`` and the report.

    :class:`FmuError` becomes :class:`~studio.exports.bundle.ExportError` with ``check``
    ``fmu.<step>``; no compiler or a design that cannot hover is a refusal (CLI exit 2), a
    failed compile or validation a failure (exit 1). Progress goes to stderr.
    """
    from studio.exports.bundle import ExportError, ExportResult

    try:
        fmu = export_fmu(design, progress=stderr_progress())
    except FmuError as exc:
        raise ExportError(exc.message, check=f"fmu.{exc.check}", details=exc.details,
                          refused=exc.check in ("compiler", "hover")) from exc
    return ExportResult(files={fmu.filename: fmu.data}, report=fmu.report)


def _register() -> None:
    try:
        from studio.exports.bundle import register_format
    except ImportError:  # the export bundle is optional for building FMUs
        return
    register_format("fmu", fmu_format, in_all=False, description=(
        "FMI 2.0 FMU (Co-Simulation + Model Exchange) of the plant, compiled with the system "
        "C compiler and validated against the Python plant (ask for it by name)"))


_register()
