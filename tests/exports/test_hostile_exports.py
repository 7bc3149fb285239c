"""Exports of designs built in code with hostile names/descriptions keep their structure.

The design loader refuses such names, but the exporters must be safe on their own: each
design here is made with ``dataclasses.replace`` (no load-time check). For every format
the hostile export is compared with the export of the same design named ``benign``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import re
import xml.etree.ElementTree as ET

import pytest

from studio import __version__
from studio.design import Design, design_hash, load
from studio.exports import export_files, validate
from studio.exports.lua_harness import run_script
from studio.manipulator.urdf import URDF_COMMENT
from tests.exports.test_escape import HOSTILE

BENIGN = "benign"
PROTO = load("prototype")
HEXA = load("hexa-x")
FORMATS = ("mixer", "apm", "px4", "urdf")  # apm holds the apm-6dof and apm-matrix files


def named(design: Design, name: str) -> Design:
    return dataclasses.replace(design, name=name)


def _normalise(design: Design, data: bytes) -> str:
    full = design_hash(design)
    text = data.decode("utf-8")
    return text.replace(full, "<hash>").replace(full[:8], "<short>").replace(__version__, "<v>")


def _files(design: Design, fmt: str) -> dict[str, str]:
    """Export files by kind (the URDF file name depends on the name) → normalised text."""
    out = {}
    for path, data in export_files(design, fmt).files.items():
        key = "urdf" if path.startswith("urdf/") else path
        out[key] = _normalise(design, data)
    return out


_MD_LIVE = set("\\`*_[]<>|{}~$&#")


def _same_lines(path: str, benign: str, hostile: str) -> None:
    """Same line count; a differing line differs only where the benign line has the name."""
    lines_b, lines_h = benign.split("\n"), hostile.split("\n")
    assert len(lines_h) == len(lines_b), f"{path}: line count changed"
    for lb, lh in zip(lines_b, lines_h, strict=True):
        if lb == lh:
            continue
        assert BENIGN in lb, f"{path}: a line without the name changed: {lh[:120]!r}"
        i = lb.index(BENIGN)
        prefix, suffix = lb[:i], lb[i + len(BENIGN):]
        assert lh.startswith(prefix) and lh.endswith(suffix), f"{path}: {lh[:160]!r}"
        middle = lh[len(prefix):len(lh) - len(suffix)]
        assert len(middle) <= 200
        if path.endswith(".md"):
            assert not set(re.sub(r"\\.", "", middle)) & _MD_LIVE, f"{path}: live {middle!r}"
        if path.endswith((".lua", ".parm", ".params", ".csv")):
            assert middle.isascii() or path.endswith(".csv")


def _check_lua(benign: str, hostile: str) -> None:
    calls_b, calls_h = run_script(benign).calls, run_script(hostile).calls
    assert [c.name for c in calls_h] == [c.name for c in calls_b]
    for cb, ch in zip(calls_b, calls_h, strict=True):
        if cb.name == "motors:set_frame_string":
            assert ch.types == ("string",) and re.fullmatch(r"[A-Za-z0-9 ._-]*", ch.args[0])
        else:
            assert ch == cb


def _check_urdf(benign: str, hostile: str) -> None:
    def parse(text: str) -> ET.Element:
        parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
        return ET.fromstring(text, parser=parser)

    root_b, root_h = parse(benign), parse(hostile)
    comments = [el.text for el in root_h.iter() if el.tag is ET.Comment]
    assert comments == [URDF_COMMENT]
    assert re.fullmatch(r"[A-Za-z0-9_-]+", root_h.get("name", ""))
    shape = [(el.tag, dict(el.attrib)) for el in root_b.iter() if el is not root_b]
    assert [(el.tag, dict(el.attrib)) for el in root_h.iter() if el is not root_h] == shape


def _check_file(path: str, benign: str, hostile: str) -> None:
    if path == "urdf":
        _check_urdf(benign, hostile)
        return
    if path.endswith(".json"):
        doc_b, doc_h = json.loads(benign), json.loads(hostile)
        assert isinstance(doc_h.pop("design"), str) and doc_b.pop("design") == BENIGN
        assert doc_h == doc_b
        return
    _same_lines(path, benign, hostile)
    if path.endswith(".lua"):
        _check_lua(benign, hostile)
    elif path.endswith(".parm"):
        assert validate.parse_parm(hostile) == validate.parse_parm(benign)
        for line in hostile.splitlines():
            assert line.startswith("#") or re.fullmatch(r"[A-Z][A-Z0-9_]*,-?[0-9.]+", line)
    elif path.endswith(".params"):
        assert validate.parse_px4_params(hostile) == validate.parse_px4_params(benign)
        assert all(ln.startswith("#") or len(ln.split("\t")) == 5 for ln in hostile.splitlines())
    elif path.endswith(".csv"):
        def rows(text: str) -> list[list[str]]:
            body = "\n".join(ln for ln in text.splitlines() if not ln.startswith("#"))
            return list(csv.reader(io.StringIO(body)))

        assert rows(hostile) == rows(benign)


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("index", range(len(HOSTILE)))
def test_hostile_names_keep_every_file_intact(fmt: str, index: int, tmp_path, monkeypatch
                                              ) -> None:
    monkeypatch.chdir(tmp_path)  # a payload writing "PWNED" would land here
    hostile = _files(named(PROTO, HOSTILE[index]), fmt)
    benign = _files(named(PROTO, BENIGN), fmt)
    assert sorted(hostile) == sorted(benign)
    for path in benign:
        _check_file(path, benign[path], hostile[path])
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("index", range(len(HOSTILE)))
def test_hostile_names_in_refusals_and_standard_frames(index: int) -> None:
    """hexa-x: the 6DoF refusal (in FLASHING.md) and the standard-frame .parm quote the name."""
    hostile = _files(named(HEXA, HOSTILE[index]), "apm")
    benign = _files(named(HEXA, BENIGN), "apm")
    assert "apm/standard/frame_standard.parm" in hostile
    for path in benign:
        _check_file(path, benign[path], hostile[path])


@pytest.mark.parametrize("fmt", FORMATS)
def test_the_description_never_reaches_a_file(fmt: str) -> None:
    plain = dataclasses.replace(PROTO, name=BENIGN, description="")
    for text in HOSTILE[:8]:
        evil = dataclasses.replace(plain, description=text)
        assert _files(evil, fmt) == _files(plain, fmt)
