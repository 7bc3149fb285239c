"""The export registry and the bundle writer — the ONLY code that writes export files.

Every export format is a pure function ``build(design) -> ExportResult`` that returns
its files as bytes (relative path → content) and a JSON-able validation report. A
build that fails its validation raises :class:`ExportError`; exporters never touch
disk. Formats are registered with :func:`register_format` (the built-in ones in
:mod:`studio.exports.mixer`, :mod:`studio.exports.ardupilot` and
:mod:`studio.exports.px4`; others from the modules named in :data:`PLUGIN_MODULES`).

:func:`write_bundle` runs every requested exporter in memory first, then writes
everything into a temporary folder next to the target and renames it to
``<out_dir>/<design-name>-<short-hash>/`` with a ``manifest.json`` (design, studio
version, design hash, UTC time, formats, files with sha256, validation reports). An
existing folder is refused unless ``force`` (then replaced: old renamed aside, new
renamed in, old deleted). On any error nothing is left behind.

:func:`export_files` is what the studio app calls for downloads, so a downloaded
file is byte-identical to the CLI's file of the same format (the manifest differs
only by its timestamp).
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import re
import shutil
import unicodedata
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path, PurePosixPath
from types import MappingProxyType
from typing import Any

from studio import __version__
from studio.design import Design, design_hash, short_hash
from studio.design.io import design_to_dict
from studio.files import make_staging_dir

MANIFEST_NAME = "manifest.json"
"""File name of the manifest inside every bundle."""

BUILTIN_MODULES: tuple[str, ...] = (
    "studio.exports.mixer",
    "studio.exports.ardupilot",
    "studio.exports.px4",
)
"""Modules whose import registers the built-in formats (mixer, apm, px4, ...)."""

PLUGIN_MODULES: tuple[str, ...] = (
    "studio.fmu.export",
    "studio.manipulator.urdf",
)
"""Modules of other packages that call :func:`register_format` when imported.

A module listed here that does not exist (yet) is skipped silently; one that fails
to import for another reason is skipped with a warning, so one broken plugin never
breaks the other exports.
"""


class ExportError(Exception):
    """An export was refused or failed its validation; nothing was written.

    ``check`` names the validation that failed (e.g. ``"mixing_round_trip"``);
    ``refused`` is True when the request itself cannot be served (unknown format,
    design not fully actuated for a 6DoF export, existing folder without force) —
    the CLI exits 2 for those and 1 for failed validations.
    """

    def __init__(
        self, message: str, *, check: str | None = None, refused: bool = False,
        details: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        """One clear sentence (or a few lines) for the person exporting."""
        self.check = check
        """Name of the failed validation check, if any."""
        self.refused = refused
        """True for bad requests (exit 2), False for failed validations (exit 1)."""
        self.details = dict(details or {})
        """JSON-able measured values behind the failure."""


def _freeze_mapping(m: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(m))


@dataclass(frozen=True)
class ExportResult:
    """What one exporter produced: files in memory and its validation report."""

    files: Mapping[str, bytes] = field(default_factory=dict)
    """Relative POSIX path inside the bundle (e.g. ``"apm/6dof/frame.lua"``) → content."""
    report: Mapping[str, Any] = field(default_factory=dict)
    """JSON-able validation results (check name → measured values, ``passed``)."""

    def __post_init__(self) -> None:
        for path, content in self.files.items():
            _check_relative_path(path)
            if not isinstance(content, bytes):
                raise TypeError(f"export file {path!r} must be bytes, got {type(content).__name__}")
        json.dumps(self.report, allow_nan=False)  # JSON-able, or fail loudly here
        object.__setattr__(self, "files", _freeze_mapping(self.files))
        object.__setattr__(self, "report", _freeze_mapping(self.report))


def merge_results(*results: ExportResult) -> ExportResult:
    """One result with the files and reports of several (paths and keys must not clash)."""
    files: dict[str, bytes] = {}
    report: dict[str, Any] = {}
    for res in results:
        for path, content in res.files.items():
            if path in files:
                raise ValueError(f"two exporters produce the same file {path!r}")
            files[path] = content
        for key, value in res.report.items():
            if key in report:
                raise ValueError(f"two exporters report the same check {key!r}")
            report[key] = value
    return ExportResult(files=files, report=report)


def _check_relative_path(path: str) -> None:
    p = PurePosixPath(path)
    if not path or p.is_absolute() or ".." in p.parts or "\\" in path or path != str(p):
        raise ValueError(f"export file path {path!r} must be a plain relative POSIX path")
    if p.parts[0] == MANIFEST_NAME:
        raise ValueError(f"export file path {path!r} is reserved for the manifest")


Builder = Callable[[Design], ExportResult]
"""An exporter: design → in-memory files + validation report (raises ExportError)."""

FORMATS: dict[str, Builder] = {}
"""Registered export formats: name → exporter. Use :func:`register_format` to add one."""

FORMAT_DESCRIPTIONS: dict[str, str] = {}
"""One line per registered format, for ``--help`` and the app's download menu."""

NOT_IN_ALL: set[str] = set()
"""Formats registered with ``in_all=False`` (not produced by ``--format all``)."""

_loaded = False


def register_format(
    name: str, build: Builder, *, in_all: bool = True, description: str = ""
) -> None:
    """Register exporter ``build`` under ``name`` (re-registering replaces it).

    ``in_all=False`` keeps it out of ``all`` (slow or special formats must be asked
    for by name).
    """
    if not re.fullmatch(r"[a-z][a-z0-9-]*", name) or name == "all":
        raise ValueError(f"format name {name!r}: lower-case letters, digits and '-', not 'all'")
    FORMATS[name] = build
    FORMAT_DESCRIPTIONS[name] = description
    if in_all:
        NOT_IN_ALL.discard(name)
    else:
        NOT_IN_ALL.add(name)


def load_formats() -> dict[str, Builder]:
    """Import the built-in and plugin exporter modules once; return :data:`FORMATS`."""
    global _loaded
    if not _loaded:
        _loaded = True
        for module in BUILTIN_MODULES:
            importlib.import_module(module)
        for module in PLUGIN_MODULES:
            try:
                importlib.import_module(module)
            except ModuleNotFoundError as exc:
                if exc.name is None or not module.startswith(exc.name):
                    warnings.warn(f"export plugin {module} failed to import: {exc}", stacklevel=2)
            except Exception as exc:  # a broken plugin must not break the other formats
                warnings.warn(f"export plugin {module} failed to import: {exc}", stacklevel=2)
    return FORMATS


def format_names(*, only_all: bool = False) -> list[str]:
    """Registered format names (sorted); ``only_all`` gives those that ``all`` expands to."""
    names = sorted(load_formats())
    return [n for n in names if n not in NOT_IN_ALL] if only_all else names


def resolve_formats(requested: Sequence[str]) -> list[str]:
    """Expand ``all`` and comma lists, drop duplicates (order kept), refuse unknown names."""
    known = load_formats()
    out: list[str] = []
    for item in requested:
        for raw in str(item).split(","):
            name = raw.strip().lower()
            if not name:
                continue
            expanded = format_names(only_all=True) if name == "all" else [name]
            for n in expanded:
                if n not in known:
                    raise ExportError(
                        f"unknown export format {raw.strip()!r}; allowed: "
                        + ", ".join([*format_names(), "all"]),
                        refused=True,
                    )
                if n not in out:
                    out.append(n)
    if not out:
        raise ExportError("no export format given; allowed: " + ", ".join([*format_names(), "all"]),
                          refused=True)
    return out


def export_files(design: Design, fmt: str) -> ExportResult:
    """Run one exporter in memory (what the app's downloads use; same bytes as the CLI)."""
    names = resolve_formats([fmt])
    if len(names) != 1:
        raise ExportError(f"export_files takes one format name, got {fmt!r}", refused=True)
    name = names[0]
    result = FORMATS[name](design)
    if not isinstance(result, ExportResult):
        raise TypeError(f"exporter {name!r} returned {type(result).__name__}, not ExportResult")
    return result


def slugify(text: str) -> str:
    """File-system-safe lower-case slug: ASCII letters, digits, '-' (never empty)."""
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    slug = re.sub(r"[^a-z0-9]+", "-", ascii_text.lower()).strip("-")
    return slug[:60].strip("-") or "design"


def bundle_name(design: Design) -> str:
    """``<slug of design name>-<short hash>``: the bundle folder's name."""
    return f"{slugify(design.name)}-{short_hash(design)}"


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def build_manifest(
    design: Design, formats: Sequence[str], results: Mapping[str, ExportResult],
    *, created_utc: datetime | None = None,
) -> dict[str, Any]:
    """The manifest dict of a bundle (JSON-able)."""
    when = (created_utc or datetime.now(UTC)).astimezone(UTC)
    files: dict[str, Any] = {}
    for fmt in formats:
        for path, content in sorted(results[fmt].files.items()):
            files.setdefault(path, {"sha256": _sha256(content), "bytes": len(content),
                                    "format": fmt})
    return {
        "manifest_version": 1,
        "studio_version": __version__,
        "design_name": design.name,
        "design_hash": design_hash(design),
        "created_utc": when.isoformat(timespec="seconds").replace("+00:00", "Z"),
        "formats": list(formats),
        "files": files,
        "validation": {fmt: dict(results[fmt].report) for fmt in formats},
        "design": design_to_dict(design),
    }


def build_bundle(
    design: Design, formats: Sequence[str], *,
    progress: Callable[[str, int, int], None] | None = None,
) -> tuple[list[str], dict[str, ExportResult]]:
    """Run every requested exporter in memory (no disk); returns (formats, results)."""
    names = resolve_formats(formats)
    results: dict[str, ExportResult] = {}
    seen: dict[str, str] = {}
    for k, name in enumerate(names):
        if progress is not None:
            progress(name, k, len(names))
        result = export_files(design, name)
        for path, content in result.files.items():
            if path in seen and results[seen[path]].files[path] != content:
                raise ExportError(f"formats {seen[path]!r} and {name!r} both write {path!r}",
                                  refused=True)
            seen.setdefault(path, name)
        results[name] = result
    if progress is not None:
        progress("write", len(names), len(names))
    return names, results


def write_bundle(
    design: Design, formats: Sequence[str], *, out_dir: Path = Path("exports"),
    force: bool = False, progress: Callable[[str, int, int], None] | None = None,
) -> Path:
    """Export ``formats`` of ``design`` into ``out_dir/<name>-<hash>/`` atomically.

    ``progress(step, done, total)`` is called before each format and once before
    writing. Returns the bundle folder. Raises :class:`ExportError` (nothing written)
    when a format is unknown, a validation fails, or the folder exists without force.
    """
    out_dir = Path(out_dir)
    target = out_dir / bundle_name(design)
    if target.exists() and not force:
        raise ExportError(f"{target} already exists; use --force to replace it", refused=True)
    names, results = build_bundle(design, formats, progress=progress)
    manifest = build_manifest(design, names, results)
    payload = json.dumps(manifest, indent=2, sort_keys=False, allow_nan=False).encode() + b"\n"

    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = make_staging_dir(out_dir, target.name, ".tmp")
    aside: Path | None = None
    try:
        for name in names:
            for rel, content in results[name].files.items():
                dest = tmp.joinpath(*PurePosixPath(rel).parts)
                dest.parent.mkdir(parents=True, exist_ok=True)
                dest.write_bytes(content)
        (tmp / MANIFEST_NAME).write_bytes(payload)
        if target.exists():
            if not force:  # appeared while we were exporting
                raise ExportError(f"{target} already exists; use --force to replace it",
                                  refused=True)
            aside = make_staging_dir(out_dir, target.name, ".old")
            os.replace(target, aside / "old")
        try:
            os.replace(tmp, target)
        except BaseException:
            if aside is not None:
                os.replace(aside / "old", target)  # put the old bundle back
            raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)
        raise
    if aside is not None:
        shutil.rmtree(aside, ignore_errors=True)
    return target
