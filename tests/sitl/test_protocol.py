"""ArduPilot SITL JSON interface: servo packets and state lines (SIM_JSON.h / readme.md)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.sitl.protocol import (
    MAGIC_16,
    MAGIC_32,
    PacketError,
    parse_servo_packet,
    read_state_like_sitl,
    servo_packet,
    state_line,
)


def _ardupilot_packet(magic: int, rate: int, count: int, pwm: list[int]) -> bytes:
    """The C struct of SIM_JSON.h, packed independently (uint16, uint16, uint32, uint16[N])."""
    return struct.pack(f"<HHI{len(pwm)}H", magic, rate, count, *pwm)


def test_16_and_32_channel_packets() -> None:
    pwm16 = list(range(1000, 1016))
    p = parse_servo_packet(_ardupilot_packet(MAGIC_16, 1200, 7, pwm16))
    assert (p.frame_rate_hz, p.frame_count, p.pwm_us) == (1200, 7, tuple(pwm16))
    pwm32 = list(range(1100, 1132))
    p = parse_servo_packet(_ardupilot_packet(MAGIC_32, 400, 2**32 - 1, pwm32))
    assert (p.frame_rate_hz, p.frame_count, p.pwm_us) == (400, 2**32 - 1, tuple(pwm32))
    assert len(_ardupilot_packet(MAGIC_16, 1, 1, pwm16)) == 40
    assert servo_packet(pwm16, frame_rate_hz=1200, frame_count=7) == _ardupilot_packet(
        MAGIC_16, 1200, 7, pwm16)
    assert len(servo_packet([1500] * 20)) == 72


@pytest.mark.parametrize(("data", "reason"), [
    (b"", "size"),
    (b"\x1a\x48\x00", "size"),
    (_ardupilot_packet(12345, 1200, 0, [1500] * 16), "magic"),
    (_ardupilot_packet(MAGIC_16, 1200, 0, [1500] * 15), "size"),
    (_ardupilot_packet(MAGIC_16, 1200, 0, [1500] * 32), "size"),
    (_ardupilot_packet(MAGIC_32, 1200, 0, [1500] * 16), "size"),
    (_ardupilot_packet(MAGIC_16, 0, 0, [1500] * 16), "frame_rate"),
    (b'{"timestamp":1}', "magic"),
])
def test_malformed_packets_are_refused_with_a_reason(data: bytes, reason: str) -> None:
    with pytest.raises(PacketError) as info:
        parse_servo_packet(data)
    assert info.value.reason == reason


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=100))
def test_any_bytes_parse_or_raise_packet_error(data: bytes) -> None:
    try:
        p = parse_servo_packet(data)
    except PacketError:
        return
    assert len(p.pwm_us) in (16, 32) and p.frame_rate_hz > 0


def test_state_line_reads_like_sitl() -> None:
    line = state_line(timestamp_s=2.5, gyro_frd=np.array([0.1, -0.2, 3e-7]),
                      accel_body_frd=np.array([0.0, 0.0, -9.80665]),
                      position_ned_m=np.array([1.0, 2.0, -3.0]),
                      velocity_ned_m_s=np.array([0.5, 0.0, -1e-12]),
                      quaternion_wxyz=np.array([1.0, 0.0, 0.0, 0.0]))
    assert line.startswith(b"\n{") and line.endswith(b"}\n") and line.count(b"\n") == 2
    assert b'": ' not in line  # SITL skips exactly `":` before the value
    got = read_state_like_sitl(line)
    assert got["timestamp"] == 2.5
    assert got["gyro"] == [0.1, -0.2, 3e-7]
    assert got["accel_body"] == [0.0, 0.0, -9.80665]
    assert got["position"] == [1.0, 2.0, -3.0]
    assert got["velocity"] == [0.5, 0.0, -1e-12]
    assert got["quaternion"] == [1.0, 0.0, 0.0, 0.0]


def test_sitl_reader_rejects_spaced_json() -> None:
    with pytest.raises(ValueError, match="gyro"):
        read_state_like_sitl(b'\n{"timestamp": 1, "imu": {"gyro": [0, 0, 0]}}\n')
