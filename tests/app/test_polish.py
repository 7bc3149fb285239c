"""Rough edges of issue 13 ("A scene a designer can read") in a real session without a
browser: efficiency legends say which curve is dashed and which solid and show no NaN on
hover, the Arm tab counts the gripper servo, long messages stay compact (the rest in a
closed <details>), and every tab strip is styled to stay on one row."""

from __future__ import annotations

import re
from html import unescape
from typing import Any

import pytest

from studio.app.panels.arm import ArmPanel, servo_text
from studio.app.panels.efficiency import EfficiencyPanel
from studio.app.session import MESSAGE_LINE_CHARS, TAB_STRIP_CSS, Session, compact_text
from studio.design import DesignError, Problem

from .fake_client import panel_of


@pytest.fixture
def session(tab: tuple[Any, Session]) -> Session:
    """The session of one headless tab of the module's studio (conftest's ``tab``)."""
    return tab[1]


_panel = panel_of


def _text(fragment: str) -> str:
    return " ".join(unescape(re.sub(r"<[^>]+>", " ", fragment)).split())


def _outside_details(fragment: str) -> str:
    """What is in view while every <details> is closed: the rest and its <summary>."""
    return _text(re.sub(r"<details[^>]*>(<summary.*?</summary>).*?</details>", r" \1 ",
                        fragment, flags=re.S))


def test_efficiency_legends_name_line_styles_and_show_no_hover_values(session: Session) -> None:
    panel = _panel(session, EfficiencyPanel)
    for plot in (panel.torque_plot, panel.yaw_plot, panel.iso_plot):
        labels = [s["label"] for s in plot.series[1:]]
        assert len(set(labels)) == len(labels)  # each curve told apart in the key
        for s in plot.series[1:]:
            label = s["label"]
            if s.get("width", 1) == 0:  # a marker, not a line
                assert "dot" in label
            elif "dash" not in s:
                assert "solid" in label, label
            elif s["dash"][0] <= 1:
                assert "dotted" in label, label
            else:
                assert "dashed" in label, label
        # A live legend printed "this design (β, L): NaN" away from the marker's β, and the
        # marker's hover dot (NaN has no position) sat on the title.
        assert plot.legend == {"live": False}
        assert plot.cursor == {"points": {"show": False}}


def test_arm_tab_counts_the_gripper_servo(session: Session) -> None:
    panel = _panel(session, ArmPanel)
    m = session.design.manipulator
    assert m is not None and len(m.joint_rows) == 4
    summary = _text(panel._summary.content)
    assert "5 servos: 4 joint servos (θ2, θ3, θ4, θ5)" in summary
    assert "gripper" in summary
    assert "1 joint servo (θ3)" in servo_text((3,)) and servo_text((3,)).startswith("2 servos")


def test_a_long_refusal_shows_one_problem_and_keeps_the_rest_folded(session: Session) -> None:
    problems = [Problem(f"rotor.field_{i}", i, "a positive number " + "x" * 60)
                for i in range(6)]
    session.show_refusal(DesignError(problems))
    html = session.message("refusal") or ""
    shown = _outside_details(html)
    assert str(problems[0]) in shown
    assert not any(str(p) in shown for p in problems[1:])
    assert "5 more problems" in shown
    assert "<details" in html and "open" not in html.split("<details", 1)[1].split(">", 1)[0]
    assert all(str(p) in _text(html) for p in problems)  # nothing dropped
    session.show_refusal(DesignError(problems[:1]))
    assert "<details" not in (session.message("refusal") or "")  # one problem: nothing folded
    session.clear_message("refusal")


def test_long_plain_messages_fold_after_their_first_line(session: Session) -> None:
    long = "Redraw failed: " + " ".join(f"word{i}" for i in range(60)) + "\nTraceback line"
    folded = compact_text(long)
    shown = _outside_details(folded)
    assert shown.startswith("Redraw failed: word0")
    assert len(shown) <= MESSAGE_LINE_CHARS + len(" … details")
    assert "word59" in _text(folded) and "Traceback line" in _text(folded)
    assert compact_text("Nothing to undo.") == "Nothing to undo."
    assert compact_text("<b> & x") == "&lt;b&gt; &amp; x"  # plain text stays escaped
    session.show_message("export", long, kind="info")
    assert "<details" in (session.message("export") or "")
    session.clear_message("export")


def test_tab_strips_are_styled_to_one_scrolling_row(session: Session) -> None:
    box = session._message_box.content
    assert f"<style>{TAB_STRIP_CSS}</style>" in box
    assert "flex-wrap:nowrap" in TAB_STRIP_CSS and "overflow-x:auto" in TAB_STRIP_CSS
    session.show_message("export", "x", kind="info")  # refreshing the box keeps the style
    assert f"<style>{TAB_STRIP_CSS}</style>" in session._message_box.content
    session.clear_message("export")
    assert f"<style>{TAB_STRIP_CSS}</style>" in session._message_box.content
