"""The ``fmu`` export format: registry, bundle, and bad inputs (no compiler, bad designs)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import pytest

from studio.design import Design, DesignError, with_changes
from studio.exports import ExportError, export_files, format_names, write_bundle
from studio.fmu import FmuError, FmuExport, build_fmu, export_fmu
from studio.fmu import build as fmu_build
from studio.fmu import validate as fmu_validate
from studio.fmu.export import fmu_format


def test_registered_but_not_in_all() -> None:
    assert "fmu" in format_names()
    assert "fmu" not in format_names(only_all=True)


def test_export_files_gives_the_validated_fmu(prototype: Design,
                                              prototype_fmu: FmuExport) -> None:
    result = export_files(prototype, "fmu")
    assert dict(result.files) == {"prototype.fmu": prototype_fmu.data}
    assert result.report["passed"] is True
    assert result.report["comparison"]["passed"] is True
    json.dumps(dict(result.report), allow_nan=False)


def test_bundle_has_the_fmu_and_the_report(prototype: Design, prototype_fmu: FmuExport,
                                           tmp_path: Path) -> None:
    folder = write_bundle(prototype, ["fmu"], out_dir=tmp_path)
    data = (folder / "prototype.fmu").read_bytes()
    assert data == prototype_fmu.data
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["files"]["prototype.fmu"]["sha256"] == hashlib.sha256(data).hexdigest()
    fmu_report = manifest["validation"]["fmu"]
    assert fmu_report["passed"] is True
    assert fmu_report["comparison"]["cases"]["rotor_step"]["cs"]["max_rel_error"] <= 1e-6


def test_no_compiler_says_how_to_install_one(prototype: Design,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(fmu_build.shutil, "which", lambda _name: None)
    with pytest.raises(FmuError) as info:
        build_fmu(prototype)
    assert info.value.check == "compiler"
    assert "apt-get install gcc" in info.value.message and "build-essential" in info.value.message
    uncached = with_changes(prototype, None, name="no-compiler")
    with pytest.raises(ExportError) as exported:
        fmu_format(uncached)
    assert "apt-get install gcc" in exported.value.message
    assert exported.value.check == "fmu.compiler" and exported.value.refused


def test_compiler_failure_is_reported(prototype: Design, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fmu_build, "find_compiler", lambda: "/bin/false")
    with pytest.raises(FmuError) as info:
        build_fmu(prototype)
    assert info.value.check == "compile" and "the C compiler failed" in info.value.message


def test_invalid_design_names_the_field(prototype: Design) -> None:
    broken = dataclasses.replace(prototype, body=dataclasses.replace(prototype.body, mass_kg=-1.0))
    with pytest.raises(DesignError) as info:
        export_fmu(broken)
    assert [p.key for p in info.value.problems] == ["body.mass_kg"]


def test_design_that_cannot_hover_is_refused(prototype: Design) -> None:
    heavy = with_changes(prototype, "body", mass_kg=100.0)
    with pytest.raises(FmuError) as info:
        build_fmu(heavy)
    assert info.value.check == "hover" and "750" in info.value.message
    with pytest.raises(ExportError) as exported:
        fmu_format(heavy)
    assert exported.value.refused


def test_failed_validation_writes_nothing(prototype: Design, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """A plant the FMU disagrees with (2 % heavier) must stop the export: no folder, no FMU."""
    original = fmu_validate.reference_outputs

    def heavier(design: Design, case, **kw):
        return original(with_changes(design, "body", mass_kg=design.body.mass_kg * 1.02), case,
                        **kw)

    monkeypatch.setattr(fmu_validate, "reference_outputs", heavier)
    design = with_changes(prototype, None, name="validation-must-fail")
    with pytest.raises(ExportError) as info:
        write_bundle(design, ["fmu"], out_dir=tmp_path)
    assert info.value.check == "fmu.comparison"
    assert "disagrees with the studio's Python plant" in info.value.message
    assert list(tmp_path.iterdir()) == []
    err = capsys.readouterr().err
    assert "studio fmu: compiling" in err and "studio fmu: validating: hover" in err


def test_cli_writes_the_fmu(prototype_fmu: FmuExport, tmp_path: Path,
                            capsys: pytest.CaptureFixture[str]) -> None:
    from studio.cli.main import main

    assert main(["export", "prototype", "--format", "fmu", "--out", str(tmp_path)]) == 0
    (folder,) = tmp_path.iterdir()
    assert (folder / "prototype.fmu").read_bytes() == prototype_fmu.data
    assert "fmu" in capsys.readouterr().out


def test_cli_without_compiler_explains_and_writes_nothing(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    from studio.cli.main import main
    from studio.design import dumps, load

    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(fmu_build.shutil, "which", lambda _name: None)
    design_file = tmp_path / "other.toml"
    design_file.write_text(dumps(with_changes(load("prototype"), None, name="cli-no-cc")))
    out = tmp_path / "out"
    assert main(["export", str(design_file), "--format", "fmu", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "apt-get install gcc" in err and "nothing was written" in err
    assert not out.exists() or list(out.iterdir()) == []


def test_cli_invalid_design_file_exit_2(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    from studio.cli.main import main
    from studio.design import dumps, load

    text = dumps(load("prototype")).replace("mass_kg = 3.188", "mass_kg = -3.0")
    assert "mass_kg = -3.0" in text
    design_file = tmp_path / "bad.toml"
    design_file.write_text(text)
    assert main(["export", str(design_file), "--format", "fmu", "--out", str(tmp_path)]) == 2
    assert "body.mass_kg" in capsys.readouterr().err
