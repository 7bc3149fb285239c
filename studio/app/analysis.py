"""The analysis bundle the session computes once per redraw (before any panel runs).

Uses ``studio.analysis.summary.analyse`` (cached by design) when it exists;
panels otherwise call the library's cached functions directly. The app never
computes physics itself.
"""

from __future__ import annotations

import importlib
from functools import cache
from typing import Any

from studio.design import Design


@cache
def _summary() -> Any:
    try:
        return importlib.import_module("studio.analysis.summary")
    except ImportError:
        return None


def analyse(design: Design) -> Any:
    """``studio.analysis.summary.analyse(design)``, or ``None`` before that module exists."""
    module = _summary()
    if module is None or not hasattr(module, "analyse"):
        return None
    return module.analyse(design)
