"""``modelDescription.xml`` (FMI 2.0, Co-Simulation and Model Exchange in one FMU).

Written with :mod:`xml.etree.ElementTree` (no string templates, no comments); the design
name reaches it only through :func:`studio.exports.escape.xml_text`.
"""

from __future__ import annotations

import uuid
import xml.etree.ElementTree as ET

from studio.design import Design, design_hash
from studio.exports.escape import display_name, xml_text
from studio.fmu.layout import UNITS, Layout

C_SOURCES: tuple[str, ...] = ("fmi2_plant.c", "plant.c")
"""C files compiled into the binary (listed as ``<SourceFiles>``); headers sit beside them."""

IDENTIFIER_LIMIT = 64
"""Longest model identifier (it names the binary and prefixes nothing else)."""

GENERATION_TOOL = "studio (multirotor design studio) FMU exporter"
"""``generationTool`` attribute."""


def fmu_guid(design: Design) -> str:
    """Deterministic GUID of a design's FMU (UUID5 of the design hash)."""
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "studio-fmu:" + design_hash(design))) + "}"


def model_identifier(design: Design) -> str:
    """A C identifier from the design name (the binary is ``<identifier>.so``).

    ASCII letters, digits and ``_`` only, at most :data:`IDENTIFIER_LIMIT` characters.
    """
    name = str(design.name)[:IDENTIFIER_LIMIT]
    out = "".join(c if c.isascii() and (c.isalnum() or c == "_") else "_" for c in name)
    out = out.strip("_") or "plant"
    return out if not out[0].isdigit() else f"m_{out}"[:IDENTIFIER_LIMIT]


def _fmt(value: float) -> str:
    return repr(float(value))


def model_description_xml(design: Design, lay: Layout, *, identifier: str, guid: str) -> bytes:
    """The XML document (UTF-8 bytes) for ``design``'s FMU with variable table ``lay``."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": xml_text(display_name(design.name)),
        "guid": guid,
        "description": xml_text(
            f"Multirotor plant of design '{display_name(design.name)}': Newton–Euler rigid body "
            "(seed Eq 2.30–2.32), gravity with CoG offset, gyroscopic rotor torque, "
            "first-order rotor lag with saturation, disturbance wrench input; FLU "
            "body frame, z-up inertial frame, quaternion attitude.", limit=600),
        "generationTool": GENERATION_TOOL,
        "variableNamingConvention": "flat",
        "numberOfEventIndicators": "0",
    })
    flags = {"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
             "providesDirectionalDerivative": "false"}
    me = ET.SubElement(root, "ModelExchange", {
        "modelIdentifier": identifier, "completedIntegratorStepNotNeeded": "true", **flags})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0", **flags})
    for parent in (me, cs):
        files = ET.SubElement(parent, "SourceFiles")
        for name in C_SOURCES:
            ET.SubElement(files, "File", {"name": name})

    used = sorted({v.unit for v in lay.variables})
    units = ET.SubElement(root, "UnitDefinitions")
    for name in used:
        unit = ET.SubElement(units, "Unit", {"name": name})
        ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in UNITS[name].items()})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0.0", "stopTime": "10.0", "tolerance": "1e-08", "stepSize": "0.01"})

    variables = ET.SubElement(root, "ModelVariables")
    index = {v.value_reference: k + 1 for k, v in enumerate(lay.variables)}
    for v in lay.variables:
        attrs = {"name": v.name, "valueReference": str(v.value_reference),
                 "description": v.description, "causality": v.causality,
                 "variability": v.variability}
        if v.initial is not None:
            attrs["initial"] = v.initial
        sv = ET.SubElement(variables, "ScalarVariable", attrs)
        real = {"unit": v.unit}
        if v.start is not None:
            real["start"] = _fmt(v.start)
        if v.derivative_of is not None:
            real["derivative"] = str(index[v.derivative_of])
        ET.SubElement(sv, "Real", real)

    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    for v in lay.variables:
        if v.causality == "output":
            ET.SubElement(outputs, "Unknown", {"index": str(index[v.value_reference])})
    ders = ET.SubElement(structure, "Derivatives")
    for v in lay.variables:
        if v.derivative_of is not None:
            ET.SubElement(ders, "Unknown", {"index": str(index[v.value_reference])})
    initial = ET.SubElement(structure, "InitialUnknowns")
    for v in lay.variables:
        if v.initial == "calculated" and (v.causality == "output" or v.derivative_of is not None):
            ET.SubElement(initial, "Unknown", {"index": str(index[v.value_reference])})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
