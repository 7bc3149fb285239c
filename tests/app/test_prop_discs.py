"""Propeller discs at their true size (issue 13): 12 rotors on L = 0.6171 m are no longer
silently shrunk; the Readouts badge warns about the overlap instead."""

from __future__ import annotations

import pytest

from studio.app import meshes
from studio.app.panels.airframe import AirframePanel
from studio.app.panels.readouts import badge_html
from studio.design import load, with_changes

from .test_simulate_panel import _ServerSession, server_session  # noqa: F401 (fixture)

TWELVE = with_changes(load("prototype"), "airframe", rotor_count=12, cross_span_m=0.6171)


def test_discs_are_drawn_at_the_true_diameter_and_follow_it(
        server_session: _ServerSession) -> None:  # noqa: F811
    s = server_session
    panel = AirframePanel()
    panel.build(s)
    panel.update(s, TWELVE, None)
    true_scale = 0.3302 / (2 * meshes.PROP_RADIUS_M)
    assert len(panel._rotors) == 12
    for rotor in panel._rotors:
        assert rotor["disc"].scale[0] == pytest.approx(true_scale)  # 13 inch, not shrunk
        assert rotor["spin"].scale == pytest.approx(true_scale)
    smaller = with_changes(TWELVE, "rotor", prop_diameter_m=0.127)  # only D changes
    panel.update(s, smaller, TWELVE)
    for rotor in panel._rotors:
        assert rotor["disc"].scale[0] == pytest.approx(0.127 / (2 * meshes.PROP_RADIUS_M))


def test_readouts_warn_when_discs_overlap():
    assert "studio-prop-overlap" not in badge_html(load("prototype"))
    badge = badge_html(TWELVE)
    assert "id='studio-prop-overlap'" in badge and "Propeller discs overlap" in badge
    assert "rotors 1–2" in badge
