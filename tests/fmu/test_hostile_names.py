"""FMU files of designs with hostile names (built in code): XML, HTML and C stay intact."""

from __future__ import annotations

import dataclasses
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import pytest

from studio.design import Design, load
from studio.dynamics import hover_speeds
from studio.fmu.build import FmuError, compile_binary, find_compiler, source_files
from studio.fmu.documentation import documentation_html
from studio.fmu.layout import Layout, layout
from studio.fmu.model_description import (
    IDENTIFIER_LIMIT,
    fmu_guid,
    model_description_xml,
    model_identifier,
)
from tests.exports.test_escape import HOSTILE

PROTO = load("prototype")
LAYOUT = layout(PROTO, tuple(float(w) for w in hover_speeds(PROTO)))


def named(name: str) -> Design:
    return dataclasses.replace(PROTO, name=name)


def _xml(design: Design, lay: Layout = LAYOUT) -> ET.Element:
    data = model_description_xml(design, lay, identifier=model_identifier(design),
                                 guid=fmu_guid(design))
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    return ET.fromstring(data.decode("utf-8"), parser=parser)


class _Tags(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, str]] = []

    def handle_starttag(self, tag: str, attrs: list) -> None:
        self.tags.append(("start", tag))

    def handle_endtag(self, tag: str) -> None:
        self.tags.append(("end", tag))

    def handle_comment(self, data: str) -> None:
        self.tags.append(("comment", data))


def _tags(design: Design) -> list[tuple[str, str]]:
    parser = _Tags()
    parser.feed(documentation_html(design, LAYOUT, identifier=model_identifier(design)).decode())
    return parser.tags


@pytest.mark.parametrize("index", range(len(HOSTILE)))
def test_model_description_keeps_its_structure(index: int) -> None:
    design = named(HOSTILE[index])
    ident = model_identifier(design)
    assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident) and len(ident) <= IDENTIFIER_LIMIT
    root, ref = _xml(design), _xml(named("benign"))
    assert not [el for el in root.iter() if el.tag is ET.Comment]
    for key in ("modelName", "description"):
        value = root.get(key, "")
        assert "\n" not in value and len(value) < 700
    changing = {"modelName", "description", "guid", "modelIdentifier"}

    def shape(el: ET.Element) -> list:
        return [(e.tag, {k: v for k, v in e.attrib.items() if k not in changing})
                for e in el.iter()]

    assert shape(root) == shape(ref)


@pytest.mark.parametrize("index", range(len(HOSTILE)))
def test_documentation_page_keeps_its_tags(index: int) -> None:
    assert _tags(named(HOSTILE[index])) == _tags(named("benign"))


def test_c_sources_of_a_hostile_name_compile() -> None:
    try:
        cc = find_compiler()
    except FmuError:
        pytest.skip("no C compiler")
    design = named("x*/ int evil; /* ??/ \"q\" \\\n#define A 1\n\ud800 " + "y" * 5000)
    ident = model_identifier(design)
    sources = source_files(design, LAYOUT, identifier=ident, guid=fmu_guid(design))
    benign = source_files(named("benign"), LAYOUT, identifier="benign", guid=fmu_guid(design))
    for name in ("README.txt", "config.h", "start_values.h"):
        assert sources[name].count(b"\n") == benign[name].count(b"\n")
        sources[name].decode("ascii")
    assert compile_binary(sources, identifier=ident, cc=cc)
