"""Shared FMU fixtures: the prototype's FMU is built and validated once per test session."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import pytest

from studio.design import Design, load, with_changes
from studio.fmu import FmuExport, export_fmu


def unzip(data: bytes, where: Path) -> Path:
    """Extract FMU bytes into ``where``; returns ``where``."""
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        zf.extractall(where)
    return where


@pytest.fixture(scope="session")
def prototype() -> Design:
    """The seed's prototype."""
    return load("prototype")


@pytest.fixture(scope="session")
def prototype_fmu(prototype: Design) -> FmuExport:
    """The prototype's validated FMU (built once; export_fmu caches it per design)."""
    return export_fmu(prototype)


@pytest.fixture(scope="session")
def prototype_dir(prototype_fmu: FmuExport, tmp_path_factory: pytest.TempPathFactory) -> str:
    """The prototype's FMU unzipped (what fmpy.simulate_fmu accepts)."""
    return str(unzip(prototype_fmu.data, tmp_path_factory.mktemp("prototype_fmu")))


@pytest.fixture(scope="session")
def odd_design() -> Design:
    """An 8-rotor parallel design with a CoG offset and a non-diagonal inertia."""
    return with_changes(load("octa-x"), "body", cog_offset_m=(0.01, -0.02, 0.005),
                        inertia_kg_m2=((0.08, 0.002, -0.001), (0.002, 0.09, 0.0015),
                                       (-0.001, 0.0015, 0.15)))
