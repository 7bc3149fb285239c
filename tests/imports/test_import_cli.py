"""``studio import FILE [--out design.toml] [--base DESIGN] [--json] [--force]``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from studio.cli.main import main
from studio.design import load, load_preset
from tests.imports.conftest import LUA_6DOF, PX4_PARAMS, axes_error, exported


def test_import_writes_a_valid_design_and_reports(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    design = load_preset("fa-hex-alpha-neg-cw")
    src = tmp_path / "frame_6dof.lua"
    src.write_text(exported(design, "apm-6dof", LUA_6DOF))
    out = tmp_path / "mine.toml"
    assert main(["import", str(src), "--out", str(out), "--base", "fa-hex-alpha-neg-cw"]) == 0
    text = capsys.readouterr().out
    assert "could not say" in text and "reproduces the file" in text and str(out) in text
    back = load(out)
    assert axes_error(back, design) < 2e-4
    assert back.airframe.spin_q1 == design.airframe.spin_q1  # from the base: the file can't say
    assert back.rotor == design.rotor and back.manipulator == design.manipulator
    # refuses to overwrite without --force, replaces with it
    assert main(["import", str(src), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["import", str(src), "--out", str(out), "--force", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["format"] == "apm-6dof" and doc["reproduced"] and doc["written"] == str(out)
    assert doc["cannot_say"] and doc["design"]["airframe"]["rotor_count"] == 6


def test_default_out_is_the_file_stem(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "airframe.params"
    src.write_text(exported(load_preset("octa-x"), "px4", PX4_PARAMS))
    monkeypatch.chdir(tmp_path)
    assert main(["import", str(src)]) == 0
    assert load(tmp_path / "airframe.toml").airframe.rotor_count == 8
    capsys.readouterr()


def test_bad_base_and_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "a.params"
    src.write_text(exported(load_preset("quad-x"), "px4", PX4_PARAMS))
    assert main(["import", str(src), "--base", "no-such-preset", "--out",
                 str(tmp_path / "x.toml")]) == 2
    assert "base design" in capsys.readouterr().err
    assert main(["import", str(tmp_path / "missing.lua"), "--out", str(tmp_path / "y.toml")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert not (tmp_path / "x.toml").exists() and not (tmp_path / "y.toml").exists()
