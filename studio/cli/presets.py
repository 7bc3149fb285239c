"""``studio presets``: list the shipped presets with a one-line description each."""

from __future__ import annotations

import argparse
from typing import Any

from studio.design import load_preset, preset_names


def register(sub: Any) -> None:
    """Add the ``presets`` sub-command."""
    parser = sub.add_parser("presets", help="list the preset designs")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print one line per preset."""
    names = preset_names()
    width = max(map(len, names))
    for name in names:
        print(f"{name:<{width}}  {load_preset(name).description}")
    return 0
