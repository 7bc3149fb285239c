"""Shared helpers of the import tests: export files in memory with the studio's exporters."""

from __future__ import annotations

import numpy as np

from studio.design import Design
from studio.exports.bundle import export_files
from studio.geometry import rotor_geometry

LUA_6DOF = "apm/6dof/frame_6dof.lua"
LUA_MATRIX = "apm/matrix/frame_matrix.lua"
PARM_STANDARD = "apm/standard/frame_standard.parm"
PX4_PARAMS = "px4/airframe.params"


def exported(design: Design, fmt: str, path: str) -> str:
    """The text of one exported file (the exporters' own pure functions, no disk)."""
    return export_files(design, fmt).files[path].decode()


def axes_error(a: Design, b: Design) -> float:
    """Largest difference between the rotor thrust axes of two designs (unit vectors)."""
    return float(np.max(np.abs(np.asarray(rotor_geometry(a).axes)
                               - np.asarray(rotor_geometry(b).axes))))


def positions_error_m(a: Design, b: Design) -> float:
    """Largest distance between corresponding rotor positions (m)."""
    return float(np.max(np.linalg.norm(np.asarray(rotor_geometry(a).positions_m)
                                       - np.asarray(rotor_geometry(b).positions_m), axis=1)))


def spins(design: Design) -> tuple[int, ...]:
    """q_i of every rotor."""
    return tuple(int(q) for q in rotor_geometry(design).spin)
