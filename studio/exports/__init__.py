"""Validated exports: mixer tables, ArduPilot frames, PX4 parameters (and plugins).

Public API (see :mod:`studio.exports.bundle`): :class:`ExportResult`,
:class:`ExportError`, :data:`FORMATS`, :func:`register_format`, :func:`export_files`,
:func:`write_bundle`, :func:`resolve_formats`, :func:`format_names`.
"""

from __future__ import annotations

from studio.exports.bundle import (
    FORMATS,
    ExportError,
    ExportResult,
    bundle_name,
    export_files,
    format_names,
    load_formats,
    merge_results,
    register_format,
    resolve_formats,
    write_bundle,
)

__all__ = [
    "FORMATS",
    "ExportError",
    "ExportResult",
    "bundle_name",
    "export_files",
    "format_names",
    "load_formats",
    "merge_results",
    "register_format",
    "resolve_formats",
    "write_bundle",
]
