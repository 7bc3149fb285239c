"""The firmware motor chain: one set of numbers for the .parm, the SITL frame and the bridge."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.design import load
from studio.exports.firmware_params import (
    FIRMWARE_CHAIN,
    MOT_PWM_MAX,
    MOT_PWM_MIN,
    MOT_SPIN_MAX,
    MOT_SPIN_MIN,
    MOT_THST_EXPO,
    MOT_YAW_HEADROOM,
    MotorChain,
    parm_lines,
)
from studio.sitl.frame_model import frame_json
from studio.sitl.sitl_model import load_sitl_json, pwm_to_command


def test_values_are_ardupilots_defaults_with_linear_thrust() -> None:
    assert (MOT_PWM_MIN, MOT_PWM_MAX, MOT_SPIN_MIN, MOT_SPIN_MAX) == (1000, 2000, 0.15, 0.95)
    assert (MOT_THST_EXPO, MOT_YAW_HEADROOM) == (0.0, 200)
    lines = parm_lines()
    for text in ("MOT_PWM_MIN,1000", "MOT_PWM_MAX,2000", "MOT_SPIN_MIN,0.15",
                 "MOT_SPIN_MAX,0.95", "MOT_THST_EXPO,0", "MOT_YAW_HEADROOM,200"):
        assert text in lines
    assert all(line.startswith("#") or "," in line for line in lines)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0))
def test_pwm_chain_inverts(fraction: float) -> None:
    assert FIRMWARE_CHAIN.thrust_fraction(FIRMWARE_CHAIN.pwm(fraction)) == pytest.approx(
        fraction, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 2500.0))
def test_sitl_frame_reads_pwm_like_the_bridge(pwm: float) -> None:
    params = load_sitl_json(frame_json(load("hexa-x")).decode())
    assert pwm_to_command(params, pwm) == pytest.approx(FIRMWARE_CHAIN.thrust_fraction(pwm),
                                                        abs=1e-12)


def test_chain_limits() -> None:
    assert FIRMWARE_CHAIN.thrust_fraction(0) == 0.0
    assert FIRMWARE_CHAIN.thrust_fraction(1150) == 0.0
    assert FIRMWARE_CHAIN.thrust_fraction(1950) == 1.0
    assert FIRMWARE_CHAIN.thrust_fraction(1550) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="MOT_SPIN"):
        MotorChain(spin_min=0.5, spin_max=0.4)
    with pytest.raises(ValueError, match="MOT_PWM_MAX"):
        MotorChain(pwm_min=2000, pwm_max=1000)
