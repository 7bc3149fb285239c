"""ArduPilot SITL's JSON interface: servo packets in, state lines out.

From ``libraries/SITL/SIM_JSON.h`` / ``SIM_JSON.cpp`` and ``libraries/SITL/examples/JSON/
readme.md`` (upstream master, July 2025):

* SITL → physics, binary, little-endian, no padding: ``uint16 magic, uint16 frame_rate,
  uint32 frame_count, uint16 pwm[N]`` with magic 18458 for N = 16 (40 bytes) and 29569
  for N = 32 (72 bytes, ``SERVO_32_ENABLE = 1``). ``frame_rate`` (Hz) sets the time step;
  ``frame_count`` increments per frame, repeats when SITL re-sends after a timeout and
  goes back when SITL restarts.
* physics → SITL, one text line ``"\\n{...}\\n"``: ``timestamp`` (s, absolute physics time),
  ``imu.gyro`` (rad/s, body FRD), ``imu.accel_body`` (m/s², body FRD specific force),
  ``position`` and ``velocity`` (m, m/s, NED), ``quaternion`` (w, x, y, z, body FRD →
  NED). SITL's parser is ``strstr`` for the key, then skips the two characters ``":`` and
  reads ``[%f, %f, %f]``: so no space after the colon (compact separators).
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]

MAGIC_16: int = 18458
"""Magic of the 16-channel servo packet."""
MAGIC_32: int = 29569
"""Magic of the 32-channel servo packet (SERVO_32_ENABLE = 1)."""
HEADER = struct.Struct("<HHI")
"""magic, frame_rate (Hz), frame_count."""
PACKET_SIZES: dict[int, int] = {MAGIC_16: HEADER.size + 2 * 16, MAGIC_32: HEADER.size + 2 * 32}
"""Exact datagram size per magic (bytes)."""
_PWM = {MAGIC_16: struct.Struct("<16H"), MAGIC_32: struct.Struct("<32H")}


class PacketError(ValueError):
    """A datagram that is not an ArduPilot servo packet; ``reason`` is a short key."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason
        """``size``, ``magic`` or ``frame_rate``."""


@dataclass(frozen=True)
class ServoPacket:
    """One decoded servo packet."""

    frame_rate_hz: int
    """Physics rate requested by SITL (Hz); the step is 1/frame_rate."""
    frame_count: int
    """SITL's frame counter."""
    pwm_us: tuple[int, ...]
    """16 or 32 servo outputs (µs); channel k+1 is ``pwm_us[k]``."""


def parse_servo_packet(data: bytes) -> ServoPacket:
    """Decode a datagram; raises :class:`PacketError` for anything else."""
    if len(data) < HEADER.size:
        raise PacketError("size", f"{len(data)} bytes: shorter than the 8-byte header")
    magic, rate, count = HEADER.unpack_from(data)
    size = PACKET_SIZES.get(magic)
    if size is None:
        raise PacketError("magic", f"magic {magic}: expected {MAGIC_16} (16 channels) or "
                                   f"{MAGIC_32} (32 channels)")
    if len(data) != size:
        raise PacketError("size", f"{len(data)} bytes with magic {magic}: expected {size}")
    if rate == 0:
        raise PacketError("frame_rate", "frame_rate 0 Hz: the time step would be infinite")
    return ServoPacket(frame_rate_hz=rate, frame_count=count,
                       pwm_us=_PWM[magic].unpack_from(data, HEADER.size))


def servo_packet(pwm_us: tuple[int, ...] | list[int], *, frame_rate_hz: int = 1200,
                 frame_count: int = 0) -> bytes:
    """Encode a servo packet as ArduPilot sends it (16 channels, or 32 if more are given)."""
    pwm = list(pwm_us)
    channels = 16 if len(pwm) <= 16 else 32
    if len(pwm) > 32:
        raise ValueError(f"{len(pwm)} PWM values: at most 32")
    pwm += [0] * (channels - len(pwm))
    magic = MAGIC_16 if channels == 16 else MAGIC_32
    return HEADER.pack(magic, frame_rate_hz, frame_count & 0xFFFFFFFF) + _PWM[magic].pack(*pwm)


def _nums(v: Vec | list[float] | tuple[float, ...]) -> str:
    vals = [float(x) for x in v]
    if not all(map(math.isfinite, vals)):
        raise ValueError(f"state values {vals} are not all finite")
    return ",".join(map(repr, vals))  # repr: the shortest text that reads back exactly


def state_line(*, timestamp_s: float, gyro_frd: Vec, accel_body_frd: Vec,
               position_ned_m: Vec, velocity_ned_m_s: Vec, quaternion_wxyz: Vec) -> bytes:
    """The state reply ``"\\n{...}\\n"``: compact JSON (no spaces) that SITL's parser reads;
    the same text ``json.dumps(..., separators=(",", ":"))`` would give."""
    return (f'\n{{"timestamp":{_nums((timestamp_s,))},"imu":{{"gyro":[{_nums(gyro_frd)}],'
            f'"accel_body":[{_nums(accel_body_frd)}]}},"position":[{_nums(position_ned_m)}],'
            f'"velocity":[{_nums(velocity_ned_m_s)}],"quaternion":[{_nums(quaternion_wxyz)}]}}\n'
            ).encode()


_FLOAT = r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"


def read_state_like_sitl(line: bytes) -> dict[str, list[float] | float]:
    """Read a state line the way ``SIM_JSON::parse_sensors`` does (for tests and checks).

    For each key: find the section, then the key after it, skip ``key":``, then read a
    number (``timestamp``) or ``[a, b, c]`` / ``[a, b, c, d]``. Raises ``ValueError`` where
    SITL would report a missing or unparsable field.
    """
    text = line.decode()
    out: dict[str, list[float] | float] = {}
    for section, key, count in (("", "timestamp", 0), ("imu", "gyro", 3),
                                ("imu", "accel_body", 3), ("", "position", 3),
                                ("", "velocity", 3), ("", "quaternion", 4)):
        start = text.find(section) + len(section) + 1 if section else 0
        pos = text.find(key, start if section else 0)
        if pos < 0 or (section and text.find(section) < 0):
            raise ValueError(f"SITL would not find {section}/{key}")
        rest = text[pos + len(key) + 2:]
        if count == 0:
            m = re.match(_FLOAT, rest)
            if not m:
                raise ValueError(f"SITL would read no number for {key}")
            out[key] = float(m.group(1))
            continue
        pattern = r"\[" + r"\s*,".join([_FLOAT] * count) + r"\s*\]"
        m = re.match(pattern, rest)
        if not m:
            raise ValueError(f"SITL would fail to parse {key}: {rest[:60]!r}")
        out[key] = [float(g) for g in m.groups()]
    return out
