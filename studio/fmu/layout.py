"""The FMU's variables: one table, from which the XML and the C header are both generated.

Every variable is an FMI 2.0 ``Real`` with a value reference equal to its index in the
table, so the C side keeps all of them in one ``double r[NVR]`` array. Variables come in
groups of consecutive value references (``VR_<GROUP>`` in the generated ``config.h``):

========== ============ =====================================================
group      causality    contents
========== ============ =====================================================
MASS …     parameter    design values: mass, inertia, gravity, CoG, rotor model,
                        internal step, rotor geometry (positions, axes, spins)
INIT_*     parameter    initial state (position, velocity, ZYX Euler, rates, rotor speeds)
CMD        input        rotor speed commands ω_cmd,i (rad/s)
DIST       input        disturbance wrench: force (inertial frame, N), torque (body, N·m)
STATE      output       the continuous state (Model Exchange states), in plant order:
                        position, velocity, quaternion (w, x, y, z), body rates, rotor speeds
EULER      output       roll, pitch, yaw (ZYX, rad) of the quaternion
WRENCH     output       rotor body wrench Γ_u = A·(ω∘ω) [Fx, Fy, Fz, Mx, My, Mz] (FLU)
DER        local        the state derivatives ``der(·)``
========== ============ =====================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from studio.conventions import GRAVITY_M_S2
from studio.design import Design
from studio.geometry import rotor_geometry

STATE_BASE: tuple[tuple[str, str, str], ...] = (
    ("x", "m", "position x (inertial frame, z up)"),
    ("y", "m", "position y (inertial frame, z up)"),
    ("z", "m", "position z (inertial frame, z up)"),
    ("vx", "m/s", "velocity x (inertial frame)"),
    ("vy", "m/s", "velocity y (inertial frame)"),
    ("vz", "m/s", "velocity z (inertial frame)"),
    ("qw", "1", "attitude quaternion w (body→inertial, scalar first)"),
    ("qx", "1", "attitude quaternion x"),
    ("qy", "1", "attitude quaternion y"),
    ("qz", "1", "attitude quaternion z"),
    ("p", "rad/s", "body rate about body x (FLU, forward)"),
    ("q", "rad/s", "body rate about body y (FLU, left)"),
    ("r", "rad/s", "body rate about body z (FLU, up)"),
)
"""(name, unit, description) of the 13 rigid-body states, in state-vector order."""

UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "N.s2/rad2": {"kg": 1, "m": 1, "rad": -2},
    "N.m.s2/rad2": {"kg": 1, "m": 2, "rad": -2},
    "1/s": {"s": -1},
    "m/s3": {"m": 1, "s": -3},
    "rad/s2": {"rad": 1, "s": -2},
}
"""FMI unit name → SI base-unit exponents (``<BaseUnit>`` attributes)."""

INTERNAL_STEP_S = 1e-3
"""Start value of ``internal_step``: the plant's fixed RK4 step (s), 1 kHz as in the studio."""

_DER_UNIT = {"m": "m/s", "m/s": "m/s2", "1": "1/s", "rad/s": "rad/s2"}


@dataclass(frozen=True)
class Variable:
    """One FMI ``ScalarVariable`` (type Real)."""

    name: str
    """Variable name (flat naming convention)."""
    value_reference: int
    """Value reference = index into the C array ``r``."""
    causality: str
    """``parameter``, ``input``, ``output`` or ``local``."""
    variability: str
    """``fixed`` (parameters) or ``continuous``."""
    initial: str | None
    """``exact`` (parameters), ``calculated`` (outputs, derivatives) or None (inputs)."""
    unit: str
    """Unit name, a key of :data:`UNITS`."""
    description: str
    """What it is, with frame and sign conventions."""
    start: float | None
    """Start value (the design's value for parameters; None when calculated)."""
    group: str
    """Group name; ``VR_<GROUP>`` is the first value reference of the group in C."""
    derivative_of: int | None = None
    """For ``der(·)`` variables: the value reference of the state (1-based index in XML)."""


@dataclass(frozen=True, eq=False)
class Layout:
    """All variables of a design's FMU and the group offsets."""

    variables: tuple[Variable, ...]
    """Every variable, ordered by value reference."""
    groups: dict[str, tuple[int, int]]
    """Group name → (first value reference, count)."""
    rotor_count: int
    """n."""

    @property
    def state_count(self) -> int:
        """Number of continuous states: 13 + n."""
        return 13 + self.rotor_count

    def by_name(self) -> dict[str, Variable]:
        """Name → variable."""
        return {v.name: v for v in self.variables}

    def names(self, group: str) -> list[str]:
        """Names of one group, in value-reference order."""
        first, count = self.groups[group]
        return [v.name for v in self.variables[first:first + count]]


class _Builder:
    def __init__(self) -> None:
        self.variables: list[Variable] = []
        self.groups: dict[str, tuple[int, int]] = {}
        self._group: str | None = None

    def group(self, name: str) -> None:
        self._group = name
        self.groups[name] = (len(self.variables), 0)

    def add(self, name: str, unit: str, description: str, *, causality: str,
            start: float | None = None, derivative_of: int | None = None) -> int:
        assert self._group is not None and unit in UNITS, (name, unit)
        variability = "fixed" if causality == "parameter" else "continuous"
        initial = {"parameter": "exact", "input": None}.get(causality, "calculated")
        vr = len(self.variables)
        self.variables.append(Variable(
            name=name, value_reference=vr, causality=causality, variability=variability,
            initial=initial, unit=unit, description=description,
            start=None if start is None else float(start), group=self._group,
            derivative_of=derivative_of))
        first, count = self.groups[self._group]
        self.groups[self._group] = (first, count + 1)
        return vr


def _param_groups(b: _Builder, design: Design, hover: np.ndarray) -> None:
    body, rotor = design.body, design.rotor
    geo = rotor_geometry(design)
    n = geo.rotor_count
    par = {"causality": "parameter"}
    b.group("MASS")
    b.add("mass", "kg", "vehicle mass m*", start=body.mass_kg, **par)
    b.group("INERTIA")
    inertia = np.asarray(body.inertia_kg_m2, dtype=float)
    for i in range(3):
        for j in range(3):
            b.add(f"J_{i + 1}{j + 1}", "kg.m2",
                  f"inertia J*[{i + 1},{j + 1}] about the body origin (FLU); keep J symmetric",
                  start=inertia[i, j], **par)
    b.group("GRAVITY")
    b.add("gravity", "m/s2", "gravitational acceleration g (acts along −z)",
          start=GRAVITY_M_S2, **par)
    b.group("COG")
    for k, axis in enumerate("xyz"):
        b.add(f"cog_{axis}", "m", f"centre-of-gravity offset P_C,{axis} from the body origin (FLU)",
              start=body.cog_offset_m[k], **par)
    b.group("ROTOR_MODEL")
    b.add("thrust_coeff", "N.s2/rad2", "thrust coefficient b: thrust = b·ω²",
          start=rotor.thrust_coeff, **par)
    b.add("drag_coeff", "N.m.s2/rad2", "drag coefficient d: drag torque = q·d·ω² along the axis",
          start=rotor.drag_coeff, **par)
    b.add("omega_max", "rad/s", "rotor speed limit ω_max: commands are clipped to [0, ω_max]",
          start=rotor.max_speed_rad_s, **par)
    b.add("time_constant", "s", "first-order motor lag τ: dω/dt = (clip(ω_cmd) − ω)/τ",
          start=rotor.time_constant_s, **par)
    b.add("rotor_inertia", "kg.m2", "rotor + propeller inertia J_r (gyroscopic torque)",
          start=rotor.inertia_kg_m2, **par)
    b.group("STEP")
    b.add("internal_step", "s",
          "fixed RK4 step (Co-Simulation sub-steps each communication step with it)",
          start=INTERNAL_STEP_S, **par)
    b.group("ROTOR_POS")
    for i in range(n):
        for k, axis in enumerate("xyz"):
            b.add(f"rotor_{i + 1}_{axis}", "m", f"rotor {i + 1} hub position {axis} (FLU body)",
                  start=geo.positions_m[i, k], **par)
    b.group("ROTOR_AXIS")
    for i in range(n):
        for k, axis in enumerate("xyz"):
            b.add(f"rotor_{i + 1}_axis_{axis}", "1",
                  f"rotor {i + 1} unit thrust axis, {axis} component (FLU body)",
                  start=geo.axes[i, k], **par)
    b.group("ROTOR_SPIN")
    for i in range(n):
        q = int(geo.spin[i])
        b.add(f"rotor_{i + 1}_spin", "1",
              f"rotor {i + 1} spin q: -1 counter-clockwise, +1 clockwise seen from above "
              f"(design: {'CW' if q > 0 else 'CCW'})", start=q, **par)
    b.group("INIT")
    for name, unit, desc in STATE_BASE[:6]:
        b.add(f"init_{name}", unit, f"initial {desc}", start=0.0, **par)
    for name, desc in (("roll", "roll φ"), ("pitch", "pitch θ"), ("yaw", "yaw ψ")):
        b.add(f"init_{name}", "rad", f"initial {desc} (ZYX Euler)", start=0.0, **par)
    for name, unit, desc in STATE_BASE[10:]:
        b.add(f"init_{name}", unit, f"initial {desc}", start=0.0, **par)
    for i in range(n):
        b.add(f"init_omega_{i + 1}", "rad/s",
              f"initial speed of rotor {i + 1} (design hover speed by default)",
              start=hover[i], **par)


@lru_cache(maxsize=64)
def layout(design: Design, hover_speeds: tuple[float, ...]) -> Layout:
    """The variable table of ``design``'s FMU.

    ``hover_speeds`` (n,) rad/s are the start values of the rotor commands and of the
    initial rotor speeds, so the FMU hovers out of the box.
    """
    n = design.airframe.rotor_count
    hover = np.asarray(hover_speeds, dtype=float)
    if hover.shape != (n,):
        raise ValueError(f"hover_speeds must have {n} values, got {hover.shape}")
    b = _Builder()
    _param_groups(b, design, hover)
    b.group("CMD")
    for i in range(n):
        b.add(f"omega_cmd_{i + 1}", "rad/s", f"speed command of rotor {i + 1} (clipped to "
              "[0, omega_max] before the motor lag)", start=hover[i], causality="input")
    b.group("DIST")
    for axis in "xyz":
        b.add(f"dist_F{axis}", "N", f"disturbance force {axis} (inertial frame, Eq 2.32)",
              start=0.0, causality="input")
    for axis in "xyz":
        b.add(f"dist_M{axis}", "N.m", f"disturbance torque about body {axis} (FLU)",
              start=0.0, causality="input")
    b.group("STATE")
    states = [(name, unit, desc) for name, unit, desc in STATE_BASE]
    states += [(f"omega_{i + 1}", "rad/s", f"speed of rotor {i + 1} (after lag, >= 0)")
               for i in range(n)]
    state_vrs = [b.add(name, unit, desc, causality="output") for name, unit, desc in states]
    b.group("EULER")
    b.add("roll", "rad", "roll φ (ZYX Euler, R = Rz(yaw)·Ry(pitch)·Rx(roll))", causality="output")
    b.add("pitch", "rad", "pitch θ (ZYX Euler)", causality="output")
    b.add("yaw", "rad", "yaw ψ (ZYX Euler)", causality="output")
    b.group("WRENCH")
    for axis in "xyz":
        b.add(f"F{axis}", "N", f"rotor force {axis} on the body, A·ω² (FLU body)",
              causality="output")
    for axis in "xyz":
        b.add(f"M{axis}", "N.m", f"rotor torque about body {axis}, A·ω² (FLU body)",
              causality="output")
    b.group("DER")
    for (name, unit, desc), vr in zip(states, state_vrs, strict=True):
        b.add(f"der({name})", _DER_UNIT[unit], f"time derivative of {desc}",
              causality="local", derivative_of=vr)
    return Layout(variables=tuple(b.variables), groups=dict(b.groups), rotor_count=n)
