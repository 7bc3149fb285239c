"""``studio export DESIGN --format mixer|apm|px4|all [--out exports/] [--force]``.

Writes one validated bundle folder ``<out>/<design-name>-<short-hash>/`` through
:func:`studio.exports.write_bundle`. ``--format`` may be repeated or comma-separated
(``--format mixer,px4``); besides ``mixer``, ``apm``, ``px4`` and ``all`` it takes
``apm-6dof``, ``apm-matrix``, ``apm-standard`` and formats registered by plugins
(e.g. ``fmu``, ``urdf``). Exit codes: 0 written, 1 a validation failed, 2 bad input
or refused request (unknown format, design not fully actuated for 6DoF, folder
exists without ``--force``). Nothing is written unless every check passes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from studio.design import load


def register(sub: Any) -> None:
    """Add the ``export`` sub-command."""
    parser = sub.add_parser(
        "export", help="write validated mixer / ArduPilot / PX4 exports of a design",
        description="Export a design (preset name or TOML path) into one validated folder "
                    "<out>/<design-name>-<short-hash>/ with manifest.json.")
    parser.add_argument("design", metavar="DESIGN", help="preset name or design TOML file")
    parser.add_argument(
        "--format", dest="formats", action="append", required=True, metavar="FORMAT",
        help="mixer, apm, px4 or all (also apm-6dof, apm-matrix, apm-standard and plugin "
             "formats); repeat or comma-separate for several")
    parser.add_argument("--out", type=Path, default=Path("exports"),
                        help="folder that receives the bundle folder (default: exports/)")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing bundle folder of the same design")
    parser.set_defaults(func=run)


def _summary(validation: dict[str, Any]) -> str:
    """One line from the manifest's validation reports."""
    bits: list[str] = []
    for fmt, report in validation.items():
        rt = report.get("mixing_round_trip")
        if rt:
            bits.append(f"{fmt}: 6DoF round trip max cross-coupling "
                        f"{rt['max_cross_coupling_pct']:.2g} % (limit {rt['limit_pct']:g} %)")
        std = report.get("standard_frame")
        if std and std.get("passed"):
            bits.append(f"{fmt}: matches ArduPilot {std['frame']}")
        if "lua_6dof" in report or "lua_matrix" in report:
            bits.append(f"{fmt}: Lua ran")
        six = report.get("6dof")
        if six and not six.get("exported", True):
            bits.append(f"{fmt}: no 6DoF (rank {six['rank']})")
        px4 = report.get("px4")
        if px4:
            bits.append(f"px4: effectiveness = A (rel. error {px4['relative_error']:.1e})")
        if fmt not in ("apm", "px4", "apm-6dof", "apm-matrix", "apm-standard") and not any(
                b.startswith(fmt) for b in bits):
            bits.append(f"{fmt}: ok")
    return "validation passed: " + "; ".join(bits)


class _Progress:
    """Progress on stderr for multi-format exports (tqdm, as ``studio simulate``; silent for one
    format)."""

    def __init__(self, total: int) -> None:
        self._bar: Any = None
        if total > 1:
            from tqdm import tqdm

            self._bar = tqdm(total=total + 1, desc="exporting", file=sys.stderr, leave=False)

    def __enter__(self) -> _Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()

    def __call__(self, step: str, done: int, total: int) -> None:
        if self._bar is not None:
            self._bar.set_description(f"export {step}")
            self._bar.n = done
            self._bar.refresh()


def run(args: argparse.Namespace) -> int:
    """Export; print the folder and a one-line validation summary."""
    import json

    from studio.exports import ExportError, resolve_formats, write_bundle

    design = load(args.design)
    try:
        names = resolve_formats(args.formats)
        with _Progress(len(names)) as progress:
            folder = write_bundle(design, names, out_dir=args.out, force=args.force,
                                  progress=progress)
    except ExportError as exc:
        kind = "refused" if exc.refused else "failed validation"
        print(f"studio: export {kind}: {exc.message}", file=sys.stderr)
        print("studio: nothing was written", file=sys.stderr)
        return 2 if exc.refused else 1
    except OSError as exc:
        print(f"studio: cannot write the export into {args.out}: {exc}", file=sys.stderr)
        return 2
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    print(f"wrote {folder}/ ({len(manifest['files'])} files: {', '.join(names)})")
    print(_summary(manifest["validation"]))
    return 0
