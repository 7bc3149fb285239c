"""ArduPilot exports (format ``apm``; parts also as ``apm-6dof``, ``apm-matrix``, ``apm-standard``).

Files (under ``apm/``):

* ``6dof/frame_6dof.lua`` + ``6dof/frame_6dof.parm`` — 6DoF scripting frame
  (FRAME_CLASS 16): ``Motors_6DoF:add_motor`` per motor, ``Motors_6DoF:init(n)``
  and the roll/pitch-offset hook for FULLY_ACT-style flight (seed §6.5.1: throttle,
  forward, lateral and yaw commanded, roll and pitch regulated). Fully-actuated
  designs only.
* ``matrix/frame_matrix.lua`` + ``matrix/frame_matrix.parm`` — scripting matrix
  frame (FRAME_CLASS 15, ``MotorsMatrix:add_motor_raw``) for STABILIZE-style 4-DOF
  flight of any design.
* ``standard/frame_standard.parm`` — for parallel designs (β = 0) that match an
  ArduPilot standard frame: FRAME_CLASS/FRAME_TYPE and SERVOn_FUNCTION values that
  put ArduPilot's motor map(i) on output i (the map is in the file and FLASHING.md).
* ``*-qgc.params`` next to each ``.parm`` — the same parameters in QGroundControl's
  tab-separated format (:mod:`studio.exports.qgc`).
* ``FLASHING.md`` — the steps.

Every factor comes from :mod:`studio.exports.factors` (A⁺, FRD, normalisation
documented there and in each file header). Each script is executed in a real Lua
interpreter and the results checked before anything is returned
(:mod:`studio.exports.validate`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from studio.design import Design
from studio.exports import firmware_params, lean_limit, qgc, validate, validate_authority
from studio.exports.apm_frames import MotorMap, match_standard_frame
from studio.exports.bundle import ExportError, ExportResult, merge_results, register_format
from studio.exports.escape import (
    NAME_LIMIT,
    display_name,
    lua_comment,
    lua_string,
    markdown_text,
    parm_comment,
    quoted,
)
from studio.exports.factors import MixerFactors, mixer_factors
from studio.exports.text import num, provenance, sig

LUA_6DOF = "apm/6dof/frame_6dof.lua"
PARM_6DOF = "apm/6dof/frame_6dof.parm"
LUA_MATRIX = "apm/matrix/frame_matrix.lua"
PARM_MATRIX = "apm/matrix/frame_matrix.parm"
PARM_STANDARD = "apm/standard/frame_standard.parm"
QGC_6DOF = "apm/6dof/frame_6dof-qgc.params"
QGC_MATRIX = "apm/matrix/frame_matrix-qgc.params"
QGC_STANDARD = "apm/standard/frame_standard-qgc.params"
FLASHING = "apm/FLASHING.md"

SCRIPTING_SWITCH_OPTION = 300
"""RCx_OPTION value ``Scripting1``: the aux switch the 6DoF script reads."""

MOT_THST_HOVER_RANGE = (0.125, 0.6875)
"""ArduPilot's allowed range of MOT_THST_HOVER."""

FRAME_STRING_LIMIT = 22
"""Characters of a frame string that survive: ArduPilot formats ``"Frame: %s"`` into a
30-byte buffer (``GCS_MAVLink_Copter.cpp``, ``Log.cpp``): 30 − 7 − 1 (NUL) = 22."""


def motor_function(k: int) -> int:
    """SERVOn_FUNCTION value of ArduPilot motor ``k`` (1-based): Motor1–8 = 33–40, 9–12 = 82–85."""
    if not 1 <= k <= 12:
        raise ValueError(f"ArduPilot motor number {k} out of range 1..12")
    return 32 + k if k <= 8 else 73 + k


def standard_map(design: Design) -> MotorMap | None:
    """The standard-frame match of a parallel design (None if tilted or no frame fits)."""
    f = mixer_factors(design)
    if not np.allclose(f.axes_flu, [0.0, 0.0, 1.0], atol=1e-9):
        return None
    angles_cw = -np.degrees(np.arctan2(f.positions_flu_m[:, 1], f.positions_flu_m[:, 0]))
    return match_standard_frame(angles_cw, f.yaw_direction)


def _hover_parm_lines(f: MixerFactors) -> list[str]:
    lo, hi = MOT_THST_HOVER_RANGE
    hover = min(max(f.hover_throttle, lo), hi)
    lines = [
        "# Thrust curve: the factors are thrust fractions (omega^2/omega_max^2).",
        "# MOT_THST_EXPO = 0 tells ArduPilot the ESC output is already thrust-linear;",
        "# if your ESC/motor is not, measure its curve and set MOT_THST_EXPO to match.",
        *firmware_params.parm_lines(),
        f"# Hover thrust fraction from the flying weight (body, arm, payload): "
        f"{num(f.hover_throttle, 4)}",
    ]
    if hover != f.hover_throttle:
        lines.append(f"# (outside ArduPilot's range {lo}..{hi}; clamped)")
    lines.append(f"MOT_THST_HOVER,{num(hover, 4)}")
    return lines


def _servo_lines(functions: list[int], note: str) -> list[str]:
    lines = [f"# Motor outputs: {note}"]
    lines += [f"SERVO{i + 1}_FUNCTION,{fn}" for i, fn in enumerate(functions)]
    return lines


def _parm(lines: list[str]) -> bytes:
    return ("\n".join(lines) + "\n").encode()


def _planar_lines(s: dict[str, float]) -> list[str]:
    """Header lines on the forward/right normalisation."""
    if s["planar_ratio"] <= 0:
        return ["--   forward, right: this design produces no planar force (factors 0);"]
    return [
        f"--   forward, right: one unit = {sig(s['forward_N'], 5)} N, the same force as one",
        "--     throttle unit, so a lean target theta (forward = -sin(pitch), lateral =",
        "--     sin(roll), times throttle) gives horizontal/vertical force sin(theta);",
        f"--     rho = {num(s['planar_ratio'], 4)} is the ratio reachable in every direction with",
        "--     no rotor below zero (circle inscribed in the zero-torque force polygon);",
        "--     the .parm bounds the lean targets to stay within it (FLASHING.md);",
    ]


def _lua_header(design: Design, f: MixerFactors, title: str) -> list[str]:
    s = f.scales
    return [
        f"-- {title}",
        lua_comment(f"for {provenance(design)}. Generated: do not edit by hand, re-export "
                    "instead."),
        "-- Install: copy this file to APM/scripts on the SD card, load the matching .parm",
        "-- file, reboot (see FLASHING.md).",
        "--",
        "-- Motor k (from 0) is studio rotor k+1 on output k+1 (SERVO<k+1>_FUNCTION = Motor<k+1>).",
        "-- Rotor 1 is front-right; numbering runs clockwise seen from above.",
        "-- Axes are ArduPilot's FRD body frame: roll + right side down, pitch + nose up,",
        "-- yaw + nose right.",
        "--",
        "-- Normalisation (factors = thrust fraction omega^2/omega_max^2 per unit command,",
        "-- from the minimum-norm inverse A+ of the studio's allocation):",
        "--   throttle: largest factor 1, so full throttle drives no motor past 1;",
        f"--     one unit = {sig(s['throttle_N'], 5)} N of upward force;",
        *_planar_lines(s),
        "--   roll, pitch, yaw: each scaled so its largest |factor| is 0.5, like ArduPilot's",
        f"--     standard frames; one unit = {sig(s['roll_Nm'], 5)} / {sig(s['pitch_Nm'], 5)} / "
        f"{sig(s['yaw_Nm'], 5)} N*m.",
        f"-- omega_max = {sig(f.max_speed_rad_s)} rad/s; "
        f"hover throttle = {num(f.hover_throttle, 4)}.",
    ]


def lua_6dof(design: Design) -> bytes:
    """``frame_6dof.lua``: Motors_6DoF frame plus the FULLY_ACT roll/pitch-offset hook."""
    f = mixer_factors(design)
    n = f.rotor_count
    lines = _lua_header(design, f, "ArduPilot 6DoF scripting frame (FRAME_CLASS 16)")
    lines += [
        "-- Motors_6DoF does not normalise: these numbers are used exactly as written; each",
        "-- motor output is clamped to +-1 and forward/right are scaled by throttle.",
        "",
        "-- add_motor(motor, roll, pitch, yaw, throttle, forward, right, reversible, test order)",
    ]
    for i in range(n):
        vals = ", ".join(num(v) for v in f.factors[i])
        lines.append(f"Motors_6DoF:add_motor({i}, {vals}, false, {i + 1})")
    lines += [
        "",
        f"assert(Motors_6DoF:init({n}), 'studio: unable to set up {n} motors')",
        f"motors:set_frame_string({lua_string(frame_string('6DoF', design.name))})",
        "",
        "-- FULLY_ACT-style flight (seed section 6.5.1): throttle, forward, lateral and yaw are",
        "-- commanded while roll and pitch are regulated at the offsets below. With an RC",
        f"-- switch set to RCx_OPTION = {SCRIPTING_SWITCH_OPTION} (Scripting1): low = 4DoF",
        "-- (STABILIZE-like: the vehicle leans to move), mid/high = 6DoF (forward/lateral thrust).",
        "-- Without that switch the frame flies 6DoF.",
        "local ROLL_OFFSET_DEG = 0",
        "local PITCH_OFFSET_DEG = 0",
        f"local switch = rc:find_channel_for_option({SCRIPTING_SWITCH_OPTION})",
        "local six_dof = nil",
        "",
        "local function update()",
        "  local want = true",
        "  if switch and switch:get_aux_switch_pos() == 0 then",
        "    want = false",
        "  end",
        "  if want ~= six_dof then",
        "    attitude_control:set_offset_roll_pitch(ROLL_OFFSET_DEG, PITCH_OFFSET_DEG)",
        "    attitude_control:set_forward_enable(want)",
        "    attitude_control:set_lateral_enable(want)",
        "    gcs:send_text(6, want and 'studio: 6DoF (FULLY_ACT)' or 'studio: 4DoF')",
        "    six_dof = want",
        "  end",
        "  return update, 100",
        "end",
        "",
        "return update()",
    ]
    return ("\n".join(lines) + "\n").encode()


def frame_label(name: str) -> str:
    """The design name as shown in the GCS frame string: ASCII letters, digits, `` -_.``."""
    return "".join(c for c in str(name)[:NAME_LIMIT]
                   if c.isascii() and (c.isalnum() or c in " -_."))


def frame_string(kind: str, name: str) -> str:
    """``"<kind> <name>"`` cut to :data:`FRAME_STRING_LIMIT` characters (what the GCS shows
    after ``Frame: ``)."""
    return f"{kind} {frame_label(name)}"[:FRAME_STRING_LIMIT]


def _frame_md(kind: str, name: str) -> str:
    """:func:`frame_string` for Markdown: the fixed kind, then the escaped name part."""
    return f"{kind} {markdown_text(frame_string(kind, name)[len(kind) + 1:])}"


def lua_matrix(design: Design) -> bytes:
    """``frame_matrix.lua``: MotorsMatrix (FRAME_CLASS 15) roll/pitch/yaw/throttle factors."""
    f = mixer_factors(design)
    n = f.rotor_count
    lines = _lua_header(design, f, "ArduPilot scripting matrix frame (FRAME_CLASS 15), 4-DOF")
    lines += [
        "-- STABILIZE-style flight: roll, pitch, yaw and throttle only (forward/right unused).",
        "-- The firmware re-normalises roll/pitch/yaw to 0.5 and throttle to 1 (no change here).",
        "",
        "-- add_motor_raw(motor, roll, pitch, yaw, testing order)",
    ]
    roll, pitch, yaw, thr = (f.column(c) for c in ("roll", "pitch", "yaw", "throttle"))
    for i in range(n):
        lines.append(f"MotorsMatrix:add_motor_raw({i}, {num(roll[i])}, {num(pitch[i])}, "
                     f"{num(yaw[i])}, {i + 1})")
    if not np.allclose(thr, 1.0, atol=5e-7):
        lines.append("-- throttle factors differ between motors:")
        lines += [f"MotorsMatrix:set_throttle_factor({i}, {num(thr[i])})" for i in range(n)]
    lines += [
        "",
        f"assert(MotorsMatrix:init({n}), 'studio: unable to set up {n} motors')",
        f"motors:set_frame_string({lua_string(frame_string('matrix', design.name))})",
    ]
    return ("\n".join(lines) + "\n").encode()


def parm_scripting(design: Design, *, frame_class: int, script: str) -> bytes:
    """``.parm`` of a scripting frame: FRAME_CLASS, SCR_ENABLE, outputs, MOT_ thrust curve."""
    f = mixer_factors(design)
    lines = [
        f"# ArduPilot parameters: FRAME_CLASS {frame_class} scripting frame",
        parm_comment(f"for {provenance(design)}"),
        f"# Load this file, copy {script} to APM/scripts, reboot (see FLASHING.md).",
        f"FRAME_CLASS,{frame_class}",
        "SCR_ENABLE,1",
        *_servo_lines([motor_function(i + 1) for i in range(f.rotor_count)],
                      "studio rotor i on output i (Motor i)"),
        *_hover_parm_lines(f),
    ]
    if frame_class == 16:
        try:
            limit = lean_limit.lean_limit(design)
        except ValueError as exc:
            raise ExportError(f"{quoted(design.name)}: {exc}; a 6DoF export is refused",
                              check="lean_limit", refused=True) from None
        lines += lean_limit.parm_lines(limit)
        lines += [
            f"# Optional 4DoF/6DoF switch: give one RC channel option {SCRIPTING_SWITCH_OPTION}"
            " (Scripting1), e.g.",
            f"# RC7_OPTION,{SCRIPTING_SWITCH_OPTION}",
        ]
    return _parm(lines)


def parm_standard(design: Design, mapping: MotorMap) -> bytes:
    """``frame_standard.parm``: FRAME_CLASS/FRAME_TYPE and outputs that apply the motor map."""
    f = mixer_factors(design)
    fr = mapping.frame
    pairs = ", ".join(f"{i + 1}->{k}" for i, k in enumerate(mapping.ardupilot_motor))
    lines = [
        f"# ArduPilot parameters: standard frame {fr.label} (FRAME_CLASS {fr.frame_class}, "
        f"FRAME_TYPE {fr.frame_type})",
        parm_comment(f"for {provenance(design)}"),
        f"# Motor map, studio rotor -> ArduPilot motor: {pairs}",
        f"FRAME_CLASS,{fr.frame_class}",
        f"FRAME_TYPE,{fr.frame_type}",
        *_servo_lines([motor_function(k) for k in mapping.ardupilot_motor],
                      "wire studio rotor i to output i; output i drives ArduPilot motor map(i)"),
        *_hover_parm_lines(f),
    ]
    return _parm(lines)


def _sitl_lines(design: Design, *, six_dof: bool) -> list[str]:
    """FLASHING.md's "fly it in SITL first" section (both of ArduPilot's SITL routes)."""
    from studio.exports.sitl import json_name, sitl_unsupported
    from studio.sitl.frame_model import model_argument

    folder = "6dof" if six_dof else "matrix"
    parm = f"<bundle>/apm/{folder}/frame_{folder}.parm"
    lines = [
        "## Fly it in ArduPilot SITL first\n",
        f"Run SITL from a folder of your own with `{folder}/frame_{folder}.lua` copied to its "
        "`scripts/` (SITL strips a leading `/` from model paths, so paths are relative to "
        "that folder).\n",
    ]
    why = sitl_unsupported(design)
    if why is None:
        model = model_argument(design, json_name(design))
        lines += [
            "1. SITL's own multicopter model with this design's frame file (export it with "
            "`--format sitl`; `sitl/SITL.md` lists what SITL's model cannot represent):\n",
            "   ```bash",
            f"   arducopter --model {model} --defaults {parm}",
            "   ```",
        ]
    else:
        lines += [f"1. SITL's own multicopter model cannot fly this design: "
                  f"{markdown_text(why)}\n"]
    lines += [
        "2. The studio's exact plant as SITL's physics, through its JSON interface "
        "(the design's own b, d, inertia, motor lag and gyroscopic terms):\n",
        "   ```bash",
        "   studio sitl DESIGN          # listens on udp 127.0.0.1:9002",
        f"   arducopter --model JSON:127.0.0.1 --defaults {parm}",
        "   ```\n",
    ]
    return lines


def flashing_md(design: Design, *, six_dof: bool, mapping: MotorMap | None,
                refusal: str | None) -> bytes:
    """``FLASHING.md``: what to copy where, in order, and what to check before flying.

    ``refusal`` is Markdown text (its design name already escaped).
    """
    f = mixer_factors(design)
    rows = "\n".join(
        f"| {i + 1} | {i} | {i + 1} | {f.spin_names()[i].upper()} | "
        + (f"{mapping.ardupilot_motor[i]} |" if mapping else "– |")
        for i in range(f.rotor_count))
    parts = [
        f"# Flashing ArduPilot: {markdown_text(provenance(design))}\n",
        "Rotor 1 is front-right, numbering runs clockwise seen from above. Propeller "
        "directions are seen from above. Check every motor with Mission Planner's motor "
        "test (it runs in testing order = studio rotor order) before fitting propellers.\n",
        "| studio rotor | script motor | output | propeller | standard-frame motor |",
        "|---:|---:|---:|---|---:|",
        rows,
        "",
    ]
    if six_dof:
        parts += [
            "## 6DoF scripting frame (FRAME_CLASS 16) — full actuation\n",
            "1. Load `6dof/frame_6dof.parm` (Mission Planner: Config > Full Parameter List > "
            "Load from file; MAVProxy: `param load frame_6dof.parm`).",
            "2. Copy `6dof/frame_6dof.lua` to `APM/scripts/` on the SD card (remove other frame "
            "scripts).",
            "3. Reboot. The GCS messages show "
            f"“Frame: {_frame_md('6DoF', design.name)}” "
            f"(ArduPilot keeps {FRAME_STRING_LIMIT} characters of a frame string).",
            f"4. Optional: give an RC switch `RCx_OPTION = {SCRIPTING_SWITCH_OPTION}`; low = "
            "4DoF (leans to move), mid/high = 6DoF FULLY_ACT (throttle, forward, lateral, yaw; "
            "roll and pitch held level — seed §6.5.1).",
            "5. Motor test each output, then a tethered hover before free flight.\n",
            *lean_limit.flashing_lines(lean_limit.lean_limit(design)),
        ]
    elif refusal:
        parts += [f"## 6DoF scripting frame: not exported\n\n{refusal}\n"]  # Markdown-escaped
    parts += [
        "## Scripting matrix frame (FRAME_CLASS 15) — 4-DOF, STABILIZE-style\n",
        "1. Load `matrix/frame_matrix.parm`. 2. Copy `matrix/frame_matrix.lua` to "
        "`APM/scripts/`. 3. Reboot (the GCS shows "
        f"“Frame: {_frame_md('matrix', design.name)}”) and motor-test.\n",
    ]
    if mapping:
        parts += [
            f"## Standard frame {mapping.frame.label} (no script)\n",
            f"Load `standard/frame_standard.parm` (FRAME_CLASS {mapping.frame.frame_class}, "
            f"FRAME_TYPE {mapping.frame.frame_type}). Wire studio rotor i to output i: the "
            "SERVOn_FUNCTION values apply the motor map in the table above.\n",
        ]
    parts += _sitl_lines(design, six_dof=six_dof)
    parts += [
        "## QGroundControl\n",
        "QGroundControl does not read `.parm` files. Each `.parm` has a twin `*-qgc.params` "
        "with the same parameters in QGroundControl's tab-separated format (Vehicle > "
        "Parameters > Tools > Load from file). QGroundControl refuses the whole file when "
        f"the vehicle's system id (`SYSID_THISMAV`) is not {qgc.VEHICLE_ID}: set it, or "
        "change the first column of every line to your id.\n",
        "## Notes\n",
        "- Factors are thrust fractions (ω²/ω_max²); `MOT_THST_EXPO = 0` is exported, which "
        "is right only for a thrust-linear ESC/motor — measure yours and set it to match.",
        f"- Motor output chain, written explicitly: `MOT_PWM_MIN = {firmware_params.MOT_PWM_MIN}`, "
        f"`MOT_PWM_MAX = {firmware_params.MOT_PWM_MAX}`, `MOT_SPIN_MIN = "
        f"{firmware_params.MOT_SPIN_MIN:g}`, `MOT_SPIN_MAX = {firmware_params.MOT_SPIN_MAX:g}`, "
        f"`MOT_YAW_HEADROOM = {firmware_params.MOT_YAW_HEADROOM}` (ArduPilot's defaults); thrust "
        "fraction t gives PWM = PWM_MIN + (PWM_MAX − PWM_MIN)·(SPIN_MIN + (SPIN_MAX − "
        "SPIN_MIN)·t). Calibrate your ESCs to this PWM range.",
        f"- `MOT_THST_HOVER` is set to the design's hover fraction {num(f.hover_throttle, 4)}: "
        "the flying weight (body, and the arm with its payload when there is one) over the "
        "thrust of full throttle (ArduPilot keeps learning it).",
        "- Every exported factor passed the studio's checks before this folder was written; "
        "the results are in `manifest.json`.",
    ]
    return ("\n".join(parts) + "\n").encode()


def _refusal_text(design: Design, *, markdown: bool = False) -> str:
    """Why there is no 6DoF frame (plain for the report, or with a Markdown-escaped name)."""
    f = mixer_factors(design)
    name = f"'{markdown_text(display_name(design.name))}'" if markdown else quoted(design.name)
    return (f"{name} is not fully actuated (rank of A = {f.rank} < 6; missing axes: "
            f"{', '.join(f.missing_axes)}), so it has no 6DoF frame; use the 4-DOF exports.")


def export_6dof(design: Design) -> ExportResult:
    """Format ``apm-6dof``: the 6DoF script and parameters (refused if not fully actuated)."""
    report: dict[str, Any] = {"fully_actuated": validate.check_fully_actuated(design)}
    lua = lua_6dof(design)
    parm = parm_scripting(design, frame_class=16, script="frame_6dof.lua")
    n = mixer_factors(design).rotor_count
    lua_report, motors, offsets = validate.check_lua_6dof(lua.decode(), n)
    report["lua_6dof"] = lua_report
    report["parm_6dof"] = validate.check_scripting_parm(parm.decode(), n, frame_class=16)
    report["mixing_round_trip"] = validate.check_mixing_round_trip(design, motors, offsets=offsets)
    params = validate.parse_parm(parm.decode(), check="parm_class_16")
    report["motor_chain_6dof"] = validate_authority.check_motor_chain(params)
    report["lean_authority"] = validate_authority.check_lean_authority(design, motors, params)
    qgc_file, report["qgc_6dof"] = _qgc_twin(design, parm, "frame_6dof.parm", "6DoF scripting")
    return ExportResult(files={LUA_6DOF: lua, PARM_6DOF: parm, QGC_6DOF: qgc_file}, report=report)


def _qgc_twin(design: Design, parm: bytes, source: str, title: str
              ) -> tuple[bytes, dict[str, Any]]:
    """The QGroundControl twin of a ``.parm`` file, parsed back and compared."""
    text = qgc.ardupilot_qgc(parm.decode(), comments=[
        f"# ArduPilot parameters ({title} frame), the same as {source}",
        parm_comment(f"for {provenance(design)}"),
    ])
    return text, {"passed": True, **qgc.check_qgc_matches_parm(parm.decode(), text.decode())}


def export_matrix(design: Design) -> ExportResult:
    """Format ``apm-matrix``: the 4-DOF scripting matrix frame (any design)."""
    lua = lua_matrix(design)
    parm = parm_scripting(design, frame_class=15, script="frame_matrix.lua")
    n = mixer_factors(design).rotor_count
    lua_report, factors = validate.check_lua_matrix(lua.decode(), n)
    report: dict[str, Any] = {
        "lua_matrix": lua_report,
        "parm_matrix": validate.check_scripting_parm(parm.decode(), n, frame_class=15),
        "matrix_axes": validate.check_matrix_axes(design, factors),
    }
    report["motor_chain_matrix"] = validate_authority.check_motor_chain(
        validate.parse_parm(parm.decode(), check="parm_class_15"))
    qgc_matrix, report["qgc_matrix"] = _qgc_twin(design, parm, "frame_matrix.parm",
                                                 "scripting matrix")
    mapping = standard_map(design)
    files = {LUA_MATRIX: lua, PARM_MATRIX: parm, QGC_MATRIX: qgc_matrix}
    if mapping is not None:
        std = parm_standard(design, mapping)
        report["standard_frame"] = validate.check_standard_frame(design, factors, std.decode())
        files[PARM_STANDARD] = std
        files[QGC_STANDARD], report["qgc_standard"] = _qgc_twin(
            design, std, "frame_standard.parm", f"standard {mapping.frame.label}")
    return ExportResult(files=files, report=report)


def export_standard(design: Design) -> ExportResult:
    """Format ``apm-standard``: FRAME_CLASS/FRAME_TYPE + motor map (parallel designs only)."""
    mapping = standard_map(design)
    if mapping is None:
        raise ExportError(
            f"{quoted(design.name)} matches no ArduPilot standard frame (needs β = 0 and the rotor "
            "angles and propeller directions of a QUAD/HEXA/OCTA/DECA X frame); use the "
            "scripting matrix (apm-matrix)", check="standard_frame", refused=True)
    result = export_matrix(design)
    return ExportResult(files={PARM_STANDARD: result.files[PARM_STANDARD],
                               QGC_STANDARD: result.files[QGC_STANDARD]},
                        report={"standard_frame": result.report["standard_frame"],
                                "qgc_standard": result.report["qgc_standard"]})


def export_apm(design: Design) -> ExportResult:
    """Format ``apm``: every ArduPilot variant the design supports, plus FLASHING.md."""
    matrix = export_matrix(design)
    f = mixer_factors(design)
    mapping = standard_map(design)
    parts = [matrix]
    refusal = None
    if f.fully_actuated:
        parts.append(export_6dof(design))
    else:
        refusal = _refusal_text(design)
        parts.append(ExportResult(report={"6dof": {"exported": False, "reason": refusal,
                                                   "rank": f.rank,
                                                   "missing_axes": list(f.missing_axes)}}))
    if mapping is None:
        parts.append(ExportResult(report={"standard_frame": {
            "exported": False, "reason": "no ArduPilot standard frame matches this design"}}))
    doc = flashing_md(design, six_dof=f.fully_actuated, mapping=mapping,
                      refusal=None if refusal is None else _refusal_text(design, markdown=True))
    parts.append(ExportResult(files={FLASHING: doc}))
    return merge_results(*parts)


register_format("apm", export_apm,
                description="ArduPilot: 6DoF script (FRAME_CLASS 16), scripting matrix (15), "
                            "standard frame, .parm files, FLASHING.md")
register_format("apm-6dof", export_6dof, in_all=False,
                description="ArduPilot 6DoF scripting frame only (fully-actuated designs)")
register_format("apm-matrix", export_matrix, in_all=False,
                description="ArduPilot scripting matrix frame only (4-DOF, any design)")
register_format("apm-standard", export_standard, in_all=False,
                description="ArduPilot standard FRAME_CLASS/FRAME_TYPE + motor map (β = 0)")
