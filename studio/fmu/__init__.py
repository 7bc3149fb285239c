"""FMU export of the plant: FMI 2.0 Co-Simulation + Model Exchange, compiled from C, validated.

Public API:

- :func:`export_fmu` (design → :class:`FmuExport`: ``filename``, ``data`` bytes, ``report``),
  what the CLI (format ``fmu`` of ``studio export``) and the studio's download use;
- :func:`build_fmu` (unvalidated :class:`BuiltFmu`), :func:`validate_fmu_bytes`,
  :func:`compare_with_plant`, :func:`layout` (the variable table);
- :class:`FmuError` (``message``, ``check``, ``details``).

C sources live in ``studio/fmu/c/`` (package data); see :mod:`studio.fmu.build`.
"""

from __future__ import annotations

from studio.fmu.build import BuiltFmu, FmuError, build_fmu, find_compiler
from studio.fmu.export import FmuExport, export_fmu
from studio.fmu.layout import Layout, Variable, layout
from studio.fmu.validate import compare_with_plant, standard_cases, validate_fmu_bytes

__all__ = [
    "BuiltFmu",
    "FmuError",
    "FmuExport",
    "Layout",
    "Variable",
    "build_fmu",
    "compare_with_plant",
    "export_fmu",
    "find_compiler",
    "layout",
    "standard_cases",
    "validate_fmu_bytes",
]
