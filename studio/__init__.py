"""Multirotor Design Studio: design, analyse, fly and export fully-actuated multirotors."""

from __future__ import annotations

__version__ = "0.1.0"
