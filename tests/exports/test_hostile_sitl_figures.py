"""Hostile design names through the SITL export and the figure titles (issue 10 §1)."""

from __future__ import annotations

import json

import pytest

from studio.design import load
from studio.exports import export_files
from studio.figures.base import FigureContext
from studio.figures.registry import FIGURES, build
from tests.exports.test_escape import HOSTILE
from tests.exports.test_hostile_exports import BENIGN, named

PROTO = load("prototype")


def _sitl(design: object) -> tuple[str, dict[str, object]]:
    files = export_files(design, "sitl").files
    md = files["sitl/SITL.md"].decode()
    (frame,) = [v for k, v in files.items() if k.endswith("-sitl.json")]
    return md, json.loads(frame)


@pytest.mark.parametrize("index", range(len(HOSTILE)))
def test_hostile_names_keep_the_sitl_files_intact(index: int) -> None:
    md_b, frame_b = _sitl(named(PROTO, BENIGN))
    md_h, frame_h = _sitl(named(PROTO, HOSTILE[index]))
    assert len(md_h.splitlines()) == len(md_b.splitlines())
    assert md_h.count("```") == md_b.count("```")
    heading = md_h.splitlines()[0]
    assert heading.startswith("# Fly ") and heading.endswith(" in ArduPilot SITL")
    notes_b, notes_h = frame_b.pop("studio_notes"), frame_h.pop("studio_notes")
    assert frame_h == frame_b and len(notes_h) == len(notes_b)
    # SITL's JSON reader blanks everything after '#' on a line: no '#' and no line break
    assert all("#" not in n and "\n" not in n for n in notes_h)


@pytest.mark.parametrize("text", ["<b>x</b><a href='javascript:alert(1)'>y</a>", "a\nb"])
def test_figure_titles_escape_the_design_name(text: str) -> None:
    info = next(i for i in FIGURES if i.key == "fig-6.13-rotor-speeds")
    title = build(info, FigureContext(named(PROTO, text))).layout.title
    shown = str(title.text)
    assert "<b>" not in shown and "<a" not in shown and "\n" not in shown
