"""The design model: immutable dataclasses, validation, TOML I/O and presets."""

from __future__ import annotations

from studio.design.fields import DesignError, Problem
from studio.design.io import (
    assets_dir,
    design_hash,
    dumps,
    load,
    load_preset,
    loads,
    preset_names,
    save,
    short_hash,
)
from studio.design.model import (
    ORIENTATION_CLASSES,
    Airframe,
    Body,
    Design,
    Rotor,
    validate,
    with_changes,
)

__all__ = [
    "ORIENTATION_CLASSES",
    "Airframe",
    "Body",
    "Design",
    "DesignError",
    "Problem",
    "Rotor",
    "assets_dir",
    "design_hash",
    "dumps",
    "load",
    "load_preset",
    "loads",
    "preset_names",
    "save",
    "short_hash",
    "validate",
    "with_changes",
]
