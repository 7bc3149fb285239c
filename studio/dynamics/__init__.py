"""Flight dynamics of a multirotor design (seed §2.3–2.4, Eq 2.30–2.32, Eq 6.1).

The public API (also the contract of the FMU's C re-implementation) lives in
:mod:`studio.dynamics.plant`; the compiled arithmetic in :mod:`studio.dynamics.kernel`.
"""

from __future__ import annotations

from studio.dynamics.plant import (
    POS,
    QUAT,
    RATES,
    ROTORS_START,
    VEL,
    PlantParams,
    body_wrench,
    derivative,
    euler_zyx,
    gyro_torque,
    hover_speeds,
    hover_wrench,
    initial_state,
    rk4_step,
)

__all__ = [
    "POS",
    "QUAT",
    "RATES",
    "ROTORS_START",
    "VEL",
    "PlantParams",
    "body_wrench",
    "derivative",
    "euler_zyx",
    "gyro_torque",
    "hover_speeds",
    "hover_wrench",
    "initial_state",
    "rk4_step",
]
