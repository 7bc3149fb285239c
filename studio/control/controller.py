"""Controller configuration: mode, gains (from the design's ``[control]``), what it knows.

The arithmetic is in :mod:`studio.control.kernel` (compiled); this module turns a
design into the arrays the kernel reads and offers a Python-level
:class:`Controller` for stepping by hand (tests, the app).

Modes (``ControllerConfig.mode``):

- ``"backstepping"`` — Eq 5.6–5.8: 6-DOF pose tracking with feed-forward of gravity,
  the CoG torque, the gyroscopic torque and the known disturbance (fully-actuated designs).
- ``"fully_act"`` — §6.5.1 FULLY_ACT: throttle, forward and lateral force and yaw
  commanded (here by the position and yaw loops), roll and pitch regulated to zero.
- ``"fully_act_manual"`` — FULLY_ACT with the body forces given directly by the reference's
  ``force_command`` (the pilot's throttle, forward, lateral sticks).
- ``"stabilize"`` — cascaded position → attitude → rate control, thrust along body z only
  (STABILIZE-style 4 DOF); the mode for parallel (under-actuated) designs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from studio.allocation import allocation
from studio.control import kernel
from studio.design import Design
from studio.design.control import ControlGains
from studio.dynamics.plant import PlantParams

Vec = NDArray[np.float64]

MODES: dict[str, int] = {
    "backstepping": kernel.MODE_BACKSTEPPING,
    "fully_act": kernel.MODE_FULLY_ACT,
    "fully_act_manual": kernel.MODE_FULLY_ACT_MANUAL,
    "stabilize": kernel.MODE_STABILIZE,
}
"""Mode name → kernel mode number."""

GAIN_LAYOUT: tuple[str, ...] = (
    "position_d1", "position_d2", "position_d3", "position_integral",
    "attitude_d1", "attitude_d2", "attitude_d3", "attitude_integral",
    "position_integral_limit_m_s2",
    "cascade_position_kp", "cascade_position_kd", "cascade_position_ki",
    "cascade_attitude_kp", "cascade_rate_kp", "cascade_rate_ki", "cascade_max_tilt_rad",
    "adaptive_gain", "adaptive", "attitude_integral_limit_rad_s2",
)
"""Entries of the kernel's gain vector ``kg``, in order (booleans as 0.0/1.0)."""

STATE_SIZE = 12
"""Length of the controller state ``cs`` (see :mod:`studio.control.kernel`)."""


def default_mode(design: Design) -> str:
    """``"backstepping"`` for fully-actuated designs, else ``"stabilize"``."""
    return "backstepping" if allocation(design).fully_actuated else "stabilize"


def gain_vector(gains: ControlGains, *, adaptive: bool = False) -> Vec:
    """The kernel's ``kg`` (:data:`GAIN_LAYOUT`) from the design's gains."""
    values = {f: float(getattr(gains, f)) for f in GAIN_LAYOUT
              if f not in ("cascade_max_tilt_rad", "adaptive")}
    values["cascade_max_tilt_rad"] = math.radians(gains.cascade_max_tilt_deg)
    values["adaptive"] = 1.0 if adaptive else 0.0
    return np.array([values[k] for k in GAIN_LAYOUT], dtype=float)


@dataclass(frozen=True, eq=False)
class ControllerConfig:
    """What the controller is and what it believes about the vehicle."""

    mode: str
    """One of :data:`MODES`."""
    gains: ControlGains
    """Gains (normally ``design.control``)."""
    pinv: Vec
    """(n, 6) A⁺ used by the mixer (from :mod:`studio.allocation`)."""
    cog_model_m: Vec = field(default_factory=lambda: np.zeros(3))
    """(3,) P_C the controller assumes; the initial estimate when ``adaptive_cog``."""
    adaptive_cog: bool = False
    """Estimate P_C online with the MRAC law of Eq 7.11 (backstepping modes only)."""
    disturbance_known: bool = False
    """Feed the true disturbance forward (Eq 5.1's known Γ_w); otherwise it is unknown."""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode = {self.mode!r}: one of {', '.join(MODES)}")
        if self.adaptive_cog and self.mode == "stabilize":
            raise ValueError("adaptive_cog needs a backstepping mode, not 'stabilize'")

    @property
    def mode_id(self) -> int:
        """Kernel mode number."""
        return MODES[self.mode]

    def gain_vector(self) -> Vec:
        """``kg`` for the kernel."""
        return gain_vector(self.gains, adaptive=self.adaptive_cog)

    def initial_state(self) -> Vec:
        """(12,) controller state: zero integrators, P̂_C = ``cog_model_m``."""
        cs = np.zeros(STATE_SIZE)
        cs[9:12] = self.cog_model_m
        return cs

    @classmethod
    def for_design(cls, design: Design, *, mode: str | None = None,
                   cog_model_m: Vec | None = None, adaptive_cog: bool = False,
                   disturbance_known: bool = False) -> ControllerConfig:
        """The controller of ``design``: its gains, A⁺, P_C and the default mode for its kind."""
        chosen = default_mode(design) if mode is None else mode
        if chosen in ("backstepping", "fully_act", "fully_act_manual") and not allocation(
                design).fully_actuated:
            raise ValueError(
                f"mode {chosen!r} needs a fully-actuated design; {design.name!r} cannot produce "
                f"{', '.join(allocation(design).missing_axes)} independently (use 'stabilize')")
        cog = np.asarray(design.body.cog_offset_m if cog_model_m is None else cog_model_m,
                         dtype=float).reshape(3)
        return cls(mode=chosen, gains=design.control, pinv=allocation(design).pinv,
                   cog_model_m=cog, adaptive_cog=adaptive_cog,
                   disturbance_known=disturbance_known)


class Controller:
    """A stateful controller stepped from Python (the simulation loop uses the kernel directly)."""

    def __init__(self, config: ControllerConfig, plant: PlantParams, *, dt: float = 1e-3) -> None:
        self.config = config
        self.plant = plant
        self.dt = float(dt)
        self.state = config.initial_state()
        self._kg = config.gain_vector()
        # writable copies so every call matches the loop's compiled signature
        self._pinv = np.array(config.pinv, dtype=float)
        self._cog = np.array(config.cog_model_m, dtype=float)

    def step(self, x: Vec, ref_row: Vec, known_disturbance: Vec | None = None
             ) -> tuple[Vec, Vec, bool]:
        """(omega_cmd (n,) rad/s, wrench_cmd (6,), saturated) for state ``x`` and one ref row."""
        n = self.plant.rotor_count
        omega = np.empty(n)
        wrench = np.empty(6)
        known = np.zeros(6) if known_disturbance is None else np.array(
            known_disturbance, dtype=float)
        sat = kernel.control_step(self.config.mode_id, np.array(x, dtype=float),
                                  np.array(ref_row, dtype=float), known, self.state,
                                  self.dt, self._kg, self._pinv, self._cog,
                                  omega, wrench, *self.plant.kernel_args)
        return omega, wrench, bool(sat)
