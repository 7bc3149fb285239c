"""The ``[manipulator]`` section: an arm hung under the body (seed §5.2, Table 5.1).

The arm is a modified (Craig) Denavit–Hartenberg chain. Row ``i`` (1-based, as in
Table 5.1) maps frame ``i−1`` to frame ``i``::

    ^{i−1}T_i = Rx(α_{i−1})·Tx(a_{i−1}) · Tz(d_i)·Rz(θ_i)

Frame 0 is the mount frame, placed in the FLU body frame by ``mount_position_m``
and ``mount_rpy_deg``. Rows listed in ``joint_rows`` are servos: their θ_i is
``dh_theta_deg[i] + joint position``; the other rows are fixed. The last row's
frame is the tool frame (where a payload and the tool wrench act).

Each row's frame carries a rigid mass (``link_mass_kg``) with its centre of mass
(``link_com_m``, 3 numbers per row, in that frame) and its inertia about that
centre (``link_inertia_kg_m2``, 6 numbers per row: Ixx, Iyy, Izz, Ixy, Ixz, Iyz in
that frame). A mass on a fixed row moves with the previous servo's link.

Every default is the seed's 5-servo arm (five AX-12+ servos, 0.621 kg in all);
the seed gives neither lengths nor masses, so the defaults are assumptions
documented in ``assets/ASSUMPTIONS-arm.md``. A design without a ``[manipulator]``
table has no arm; an empty ``[manipulator]`` table means the seed's arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from studio.design.fields import DesignError, Problem, check_section, spec_field

MAX_DH_ROWS = 12
"""Longest DH table accepted."""

ARM_LENGTH_RANGE_M = (-10.0, 10.0)
"""Every length of the arm (mount position, DH a and d, link CoM coordinates), m."""
ARM_ANGLE_RANGE_DEG = (-360.0, 360.0)
"""Every fixed angle of the arm (mount roll/pitch/yaw, DH α and θ), deg."""
JOINT_ANGLE_RANGE_DEG = (-720.0, 720.0)
"""Joint limits and positions, deg (a servo may turn at most 720° between its limits)."""
LINK_MASS_RANGE_KG = (0.0, 1000.0)
"""Mass of each DH row's link, kg."""
LINK_INERTIA_LIMIT_KG_M2 = 1e4
"""Largest magnitude of any link inertia entry, kg·m²."""
PAYLOAD_RANGE_KG = (0.0, 100.0)
"""Payload at the tool frame, kg."""


def _finite_list(values: tuple[float, ...]) -> bool:
    return 1 <= len(values) <= MAX_DH_ROWS * 6 and all(math.isfinite(v) for v in values)


def _nonneg_list(values: tuple[float, ...]) -> bool:
    return _finite_list(values) and all(v >= 0.0 for v in values)


def _rows(values: tuple[float, ...]) -> bool:
    return 1 <= len(values) <= MAX_DH_ROWS


def _joint_rows(values: tuple[int, ...]) -> bool:
    increasing = list(values) == sorted(set(values))
    return 1 <= len(values) <= MAX_DH_ROWS and increasing and min(values) >= 1


@dataclass(frozen=True)
class Manipulator:
    """An arm under the body: modified DH table, link inertia, limits, mount, pose, payload."""

    mount_position_m: tuple[float, ...] = spec_field(
        (0.0, 0.0, -0.05), kind="floats", length=3, low=ARM_LENGTH_RANGE_M[0],
        high=ARM_LENGTH_RANGE_M[1],
        allowed="a list of 3 lengths in metres, each from -10 to 10 (FLU body frame; negative z "
                "is below the body)")
    """(3,) origin of DH frame 0 in the FLU body frame (m); the arm hangs below (z < 0)."""
    mount_rpy_deg: tuple[float, ...] = spec_field(
        (0.0, 0.0, 0.0), kind="floats", length=3, low=ARM_ANGLE_RANGE_DEG[0],
        high=ARM_ANGLE_RANGE_DEG[1],
        allowed="a list of 3 angles in degrees [roll, pitch, yaw] (ZYX), each from -360 to 360")
    """(3,) orientation of frame 0 relative to the body, ZYX Euler (deg)."""
    dh_alpha_deg: tuple[float, ...] = spec_field(
        (180.0, 0.0, 90.0, 0.0, 0.0, 0.0), kind="floats", check=_rows,
        low=ARM_ANGLE_RANGE_DEG[0], high=ARM_ANGLE_RANGE_DEG[1],
        allowed=f"a list of 1 to {MAX_DH_ROWS} angles in degrees, α_(i−1) of each DH row, "
                "each from -360 to 360")
    """(k,) α_{i−1} of each row (deg): twist about x_{i−1}."""
    dh_a_m: tuple[float, ...] = spec_field(
        (0.0, 0.0, 0.0, 0.10, 0.10, 0.08), kind="floats", check=_rows,
        low=ARM_LENGTH_RANGE_M[0], high=ARM_LENGTH_RANGE_M[1],
        allowed=f"a list of 1 to {MAX_DH_ROWS} lengths in metres, a_(i−1) of each DH row, "
                "each from -10 to 10")
    """(k,) a_{i−1} of each row (m): offset along x_{i−1} (Table 5.1: a3, a4, a5)."""
    dh_d_m: tuple[float, ...] = spec_field(
        (0.045, 0.0, 0.0, 0.0, 0.0, 0.0), kind="floats", check=_rows,
        low=ARM_LENGTH_RANGE_M[0], high=ARM_LENGTH_RANGE_M[1],
        allowed=f"a list of 1 to {MAX_DH_ROWS} lengths in metres, d_i of each DH row, "
                "each from -10 to 10")
    """(k,) d_i of each row (m): offset along z_i (Table 5.1: d1)."""
    dh_theta_deg: tuple[float, ...] = spec_field(
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), kind="floats", check=_rows,
        low=ARM_ANGLE_RANGE_DEG[0], high=ARM_ANGLE_RANGE_DEG[1],
        allowed=f"a list of 1 to {MAX_DH_ROWS} angles in degrees, θ_i (offset for servo rows), "
                "each from -360 to 360")
    """(k,) θ_i of fixed rows, or the zero offset of servo rows (deg)."""
    joint_rows: tuple[int, ...] = spec_field(
        (2, 3, 4, 5), kind="ints", check=_joint_rows,
        allowed="a strictly increasing list of 1-based DH row numbers whose θ is a servo")
    """(nq,) 1-based DH rows that are revolute servo joints (Table 5.1: θ2…θ5)."""
    joint_min_deg: tuple[float, ...] = spec_field(
        (-150.0, 0.0, -150.0, -150.0), kind="floats", check=_rows,
        low=JOINT_ANGLE_RANGE_DEG[0], high=JOINT_ANGLE_RANGE_DEG[1],
        allowed="a list of angles in degrees, one lower limit per servo row, each from -720 "
                "to 720")
    """(nq,) lower joint limits (deg)."""
    joint_max_deg: tuple[float, ...] = spec_field(
        (150.0, 150.0, 150.0, 150.0), kind="floats", check=_rows,
        low=JOINT_ANGLE_RANGE_DEG[0], high=JOINT_ANGLE_RANGE_DEG[1],
        allowed="a list of angles in degrees, one upper limit per servo row, each from -720 "
                "to 720")
    """(nq,) upper joint limits (deg)."""
    joint_positions_deg: tuple[float, ...] = spec_field(
        (-45.0, 45.0, 30.0, 0.0), kind="floats", check=_rows,
        low=JOINT_ANGLE_RANGE_DEG[0], high=JOINT_ANGLE_RANGE_DEG[1],
        allowed="a list of angles in degrees, one per servo row, within the joint limits")
    """(nq,) the design's arm pose (deg); default the seed's §6.3.2 θ_J = [−π/4, π/4, π/6]."""
    link_mass_kg: tuple[float, ...] = spec_field(
        (0.1146, 0.0996, 0.1296, 0.1246, 0.1526, 0.0), kind="floats", check=_nonneg_list,
        low=LINK_MASS_RANGE_KG[0], high=LINK_MASS_RANGE_KG[1],
        allowed="a list of masses in kg >= 0 (each at most 1000), one per DH row")
    """(k,) mass carried by each row's frame (kg); default sums to 0.621 kg."""
    link_com_m: tuple[float, ...] = spec_field(
        (0.0, 0.0, -0.0225,
         0.0, 0.0, 0.012,
         0.065, 0.0, 0.0,
         0.065, 0.0, 0.0,
         0.045, 0.0, 0.0,
         0.0, 0.0, 0.0), kind="floats", check=_finite_list,
        low=ARM_LENGTH_RANGE_M[0], high=ARM_LENGTH_RANGE_M[1],
        allowed="a list of 3 lengths in metres per DH row: [x, y, z] of each CoM in its frame, "
                "each from -10 to 10")
    """(3k,) centre of mass of each row's mass in its own frame (m), x, y, z per row."""
    link_inertia_kg_m2: tuple[float, ...] = spec_field(
        (3.462e-5, 4.321e-5, 3.916e-5, 0.0, 0.0, 0.0,
         2.656e-5, 3.403e-5, 3.403e-5, 0.0, 0.0, 0.0,
         3.806e-5, 1.191e-4, 1.350e-4, 0.0, 0.0, 0.0,
         3.659e-5, 1.145e-4, 1.298e-4, 0.0, 0.0, 0.0,
         4.481e-5, 9.441e-5, 1.132e-4, 0.0, 0.0, 0.0,
         0.0, 0.0, 0.0, 0.0, 0.0, 0.0), kind="floats", check=_finite_list,
        low=-LINK_INERTIA_LIMIT_KG_M2, high=LINK_INERTIA_LIMIT_KG_M2,
        allowed="a list of 6 numbers in kg·m² per DH row: Ixx, Iyy, Izz, Ixy, Ixz, Iyz "
                "about the row's CoM in its frame, each at most 10000 in magnitude")
    """(6k,) inertia of each row's mass about its CoM in its frame (kg·m²)."""
    payload_kg: float = spec_field(
        0.0, kind="float", low=PAYLOAD_RANGE_KG[0], high=PAYLOAD_RANGE_KG[1],
        allowed="a mass in kg from 0 to 100 (point mass held at the tool frame origin)")
    """Payload held at the tool frame origin (kg)."""

    def __post_init__(self) -> None:
        problems = check_section(self, "manipulator")
        if not problems:
            problems = manipulator_problems(self)
        if problems:
            raise DesignError(problems)

    @property
    def row_count(self) -> int:
        """k, the number of DH rows (frames 1..k; frame k is the tool)."""
        return len(self.dh_alpha_deg)

    @property
    def joint_count(self) -> int:
        """nq, the number of servo joints."""
        return len(self.joint_rows)

    @property
    def arm_mass_kg(self) -> float:
        """Total arm mass without payload (kg)."""
        return float(sum(self.link_mass_kg))


def _inertia_ok(six: tuple[float, ...]) -> str | None:
    ixx, iyy, izz, ixy, ixz, iyz = six
    m = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    eig = np.linalg.eigvalsh(m)
    scale = max(1e-12, float(np.abs(eig).max()))
    if eig.min() < -1e-9 * scale:
        return "is not positive semi-definite"
    e = np.sort(eig)
    if e[0] + e[1] < e[2] - 1e-9 * scale:
        return "violates the triangle inequality (no rigid body has these principal moments)"
    return None


def manipulator_problems(m: Manipulator) -> list[Problem]:
    """Checks across the fields of ``[manipulator]`` (lengths, limits, pose, inertia)."""
    problems: list[Problem] = []
    k = len(m.dh_alpha_deg)
    for key in ("dh_a_m", "dh_d_m", "dh_theta_deg", "link_mass_kg"):
        value = getattr(m, key)
        if len(value) != k:
            problems.append(Problem(f"manipulator.{key}", list(value),
                                    f"must list one value per DH row (dh_alpha_deg has {k} rows)"))
    for key, per in (("link_com_m", 3), ("link_inertia_kg_m2", 6)):
        value = getattr(m, key)
        if len(value) != per * k:
            problems.append(Problem(f"manipulator.{key}", list(value),
                                    f"must list {per} numbers per DH row, {per * k} in all "
                                    f"for {k} rows"))
    bad_rows = [r for r in m.joint_rows if r > k]
    if bad_rows:
        problems.append(Problem("manipulator.joint_rows", list(m.joint_rows),
                                f"row numbers must be from 1 to {k} (the DH table has {k} rows)"))
    nq = len(m.joint_rows)
    for key in ("joint_min_deg", "joint_max_deg", "joint_positions_deg"):
        value = getattr(m, key)
        if len(value) != nq:
            problems.append(Problem(f"manipulator.{key}", list(value),
                                    f"must list one value per servo row ({nq} in joint_rows)"))
    if problems:
        return problems
    for j, (lo, hi) in enumerate(zip(m.joint_min_deg, m.joint_max_deg, strict=True)):
        if not lo < hi or hi - lo > 720.0:
            problems.append(Problem("manipulator.joint_max_deg", list(m.joint_max_deg),
                                    f"joint {j + 1} (row {m.joint_rows[j]}): need "
                                    f"joint_min_deg < joint_max_deg <= joint_min_deg + 720, "
                                    f"got [{lo}, {hi}]"))
    if not problems:
        for j, q in enumerate(m.joint_positions_deg):
            lo, hi = m.joint_min_deg[j], m.joint_max_deg[j]
            if not lo <= q <= hi:
                problems.append(Problem("manipulator.joint_positions_deg",
                                        list(m.joint_positions_deg),
                                        f"joint {j + 1} (row {m.joint_rows[j]}) = {q} is outside "
                                        f"its limits [{lo}, {hi}] deg"))
    for i in range(k):
        why = _inertia_ok(m.link_inertia_kg_m2[6 * i: 6 * i + 6])
        if why:
            problems.append(Problem("manipulator.link_inertia_kg_m2",
                                    list(m.link_inertia_kg_m2[6 * i: 6 * i + 6]),
                                    f"row {i + 1}: the inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] "
                                    f"{why}"))
    if sum(m.link_mass_kg) <= 0.0:
        problems.append(Problem("manipulator.link_mass_kg", list(m.link_mass_kg),
                                "the arm must have a positive total mass"))
    return problems


def seed_arm() -> Manipulator:
    """The seed's 5-servo arm with the documented assumed values (all defaults)."""
    return Manipulator()


__all__ = ["ARM_ANGLE_RANGE_DEG", "ARM_LENGTH_RANGE_M", "JOINT_ANGLE_RANGE_DEG",
           "LINK_INERTIA_LIMIT_KG_M2", "LINK_MASS_RANGE_KG", "MAX_DH_ROWS", "PAYLOAD_RANGE_KG",
           "Manipulator", "manipulator_problems", "seed_arm"]
