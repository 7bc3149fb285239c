"""PX4 control-allocation parameters (format ``px4``): ``px4/airframe.params``.

A QGroundControl parameter file (``Vehicle-Id Component-Id Name Value Type``,
tab-separated; load with *Parameters > Tools > Load from file*) with CA_AIRFRAME = 0
(multirotor), CA_ROTOR_COUNT and, for PX4 rotor k = studio rotor k+1:

* ``CA_ROTORk_PX/PY/PZ``: position in m, FRD, relative to the studio's body origin;
* ``CA_ROTORk_AX/AY/AZ``: unit thrust direction, FRD (a level rotor has AZ = −1);
* ``CA_ROTORk_CT``: thrust at full command in N, ``b·ω_max²`` (PX4 assumes thrust
  linear in its normalised command);
* ``CA_ROTORk_KM``: yaw moment per thrust in m, ``d/b`` with PX4's sign (positive for
  a CCW propeller: PX4's moment is ``CT·(p × a) − CT·KM·a``).

Stock PX4 multirotor control commands body-z thrust only: for a tilted airframe the
allocator uses these axes for roll/pitch/yaw/thrust, but lateral force is not
commanded (the file says so).
"""

from __future__ import annotations

from studio.allocation import allocation
from studio.design import Design
from studio.exports import validate
from studio.exports.bundle import ExportResult, register_format
from studio.exports.escape import px4_comment
from studio.exports.factors import mixer_factors
from studio.exports.text import provenance, sig

PARAMS = "px4/airframe.params"

_INT32 = 6
"""MAV_PARAM_TYPE_INT32."""
_REAL32 = 9
"""MAV_PARAM_TYPE_REAL32."""


def px4_params(design: Design) -> bytes:
    """The ``.params`` text of ``design``."""
    f = mixer_factors(design)
    b = design.rotor.thrust_coeff
    ct = b * design.rotor.max_speed_rad_s ** 2
    km = design.drag_to_thrust_m
    tilted = any(abs(az - 1.0) > 1e-9 for az in f.axes_flu[:, 2])
    lines = [
        px4_comment(f"PX4 control allocation for {provenance(design)}"),
        "# Load in QGroundControl: Parameters > Tools > Load from file, then reboot.",
        "# PX4 rotor k is studio rotor k+1 (rotor 1 front-right, clockwise seen from above).",
        "# Frame FRD (x forward, y right, z down); positions in m from the studio's body origin.",
        f"# CT = b * omega_max^2 = {sig(ct)} N (thrust at full command); KM = d/b = {sig(km)} m,",
        "# positive for CCW propellers. Assign the motor outputs (Actuators tab) yourself.",
        "# NOTE: stock PX4 multirotor control commands body-z thrust only: lateral force is",
        "# not commanded" + (" although this airframe's tilted rotors could produce it." if tilted
                             else "."),
    ]
    cog = design.body.cog_offset_m
    if any(abs(c) > 0 for c in cog):
        lines.append(f"# The design's CoG offset {list(cog)} m (FLU) is not subtracted here.")
    lines.append("#")
    lines.append("# Vehicle-Id\tComponent-Id\tName\tValue\tType")
    rows: list[tuple[str, str, int]] = [("CA_AIRFRAME", "0", _INT32),
                                        ("CA_ROTOR_COUNT", str(f.rotor_count), _INT32)]
    for k in range(f.rotor_count):
        p, a = f.positions_frd_m[k], f.axes_frd[k]
        rows += [(f"CA_ROTOR{k}_P{c}", sig(p[j], 9), _REAL32) for j, c in enumerate("XYZ")]
        rows += [(f"CA_ROTOR{k}_A{c}", sig(a[j], 9), _REAL32) for j, c in enumerate("XYZ")]
        rows += [(f"CA_ROTOR{k}_CT", sig(ct, 9), _REAL32),
                 (f"CA_ROTOR{k}_KM", sig(-f.spin[k] * km, 9), _REAL32)]
    lines += [f"1\t1\t{name}\t{value}\t{kind}" for name, value, kind in rows]
    return ("\n".join(lines) + "\n").encode()


def export_px4(design: Design) -> ExportResult:
    """Format ``px4``: the parameter file, validated against the studio's A (check 4)."""
    text = px4_params(design)
    report = validate.check_px4(design, text.decode())
    report["lateral_force_commanded"] = False
    report["rank"] = allocation(design).rank
    return ExportResult(files={PARAMS: text}, report={"px4": report})


register_format("px4", export_px4,
                description="PX4 control-allocation parameters (CA_ROTORn_*), QGC .params")
