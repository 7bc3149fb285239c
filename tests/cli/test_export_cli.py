"""``studio export`` through the real entry point: files, messages, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from studio.cli.main import main
from studio.design import dumps, load, short_hash, with_changes
from studio.exports import ardupilot


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_export_all_writes_one_validated_folder(tmp_path: Path, capsys) -> None:
    code, out, err = _run(capsys, "export", "prototype", "--format", "all", "--out", str(tmp_path))
    assert code == 0, err
    folder = tmp_path / f"prototype-{short_hash(load('prototype'))}"
    assert f"wrote {folder}/" in out
    summary = out.strip().splitlines()[-1]
    assert summary.startswith("validation passed:") and "round trip" in summary
    manifest = json.loads((folder / "manifest.json").read_text())
    assert set(manifest["formats"]) >= {"mixer", "apm", "px4"}
    assert (folder / "apm" / "6dof" / "frame_6dof.lua").is_file()
    assert "Traceback" not in err


@pytest.mark.parametrize("fmt", ["mixer", "apm", "px4"])
def test_each_listed_format_works_alone(tmp_path: Path, capsys, fmt: str) -> None:
    code, _out, _ = _run(capsys, "export", "hexa-x", "--format", fmt, "--out", str(tmp_path))
    assert code == 0
    folder = tmp_path / f"hexa-x-{short_hash(load('hexa-x'))}"
    assert json.loads((folder / "manifest.json").read_text())["formats"] == [fmt]
    assert (folder / fmt).is_dir()


def test_repeated_and_comma_separated_formats(tmp_path: Path, capsys) -> None:
    code, out, _ = _run(capsys, "export", "hexa-x", "--format", "mixer,px4", "--format", "apm",
                        "--out", str(tmp_path))
    assert code == 0 and "files: mixer, px4, apm)" in out


def test_existing_folder_needs_force(tmp_path: Path, capsys) -> None:
    args = ("export", "hexa-x", "--format", "mixer", "--out", str(tmp_path))
    assert _run(capsys, *args)[0] == 0
    code, _, err = _run(capsys, *args)
    # message changed with the per-hash bundle (issue 13): it names the format it already has
    assert code == 2 and "already has format mixer; use --force" in err
    assert "nothing was written" in err
    assert _run(capsys, *args, "--force")[0] == 0


def test_design_from_a_toml_file(tmp_path: Path, capsys) -> None:
    # "#" is no longer allowed in design names (issue 10)
    design = with_changes(load("prototype"), None, name="My Hex 1")
    path = tmp_path / "mine.toml"
    path.write_text(dumps(design))
    code, out, _ = _run(capsys, "export", str(path), "--format", "px4", "--out", str(tmp_path))
    assert code == 0 and f"my-hex-1-{short_hash(design)}" in out


def test_6dof_of_an_underactuated_design_is_refused_clearly(tmp_path: Path, capsys) -> None:
    code, _out, err = _run(capsys, "export", "hexa-x", "--format", "apm-6dof", "--out",
                          str(tmp_path))
    assert code == 2
    assert "rank of A = 4 < 6, missing axes Fx, Fy" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_bad_input_exits_2(tmp_path: Path, capsys) -> None:
    code, _, err = _run(capsys, "export", "hexa-x", "--format", "dxf", "--out", str(tmp_path))
    assert code == 2 and "unknown export format 'dxf'" in err and "mixer" in err
    code, _, err = _run(capsys, "export", "no-such-preset", "--format", "mixer")
    assert code == 2 and "unknown preset" in err
    with pytest.raises(SystemExit) as info:
        main(["export", "hexa-x"])  # --format is required
    assert info.value.code == 2
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code, _, err = _run(capsys, "export", "hexa-x", "--format", "mixer", "--out", str(blocker))
    assert code == 2 and "cannot write the export" in err


def test_a_failed_validation_exits_1_and_writes_nothing(tmp_path: Path, capsys,
                                                        monkeypatch) -> None:
    good = ardupilot.lua_matrix

    def missing_motor(design):
        lines = good(design).decode().splitlines(keepends=True)
        return "".join(l for l in lines if not l.startswith("MotorsMatrix:add_motor_raw(2,")
                       ).encode()

    monkeypatch.setattr(ardupilot, "lua_matrix", missing_motor)
    code, out, err = _run(capsys, "export", "prototype", "--format", "all", "--out",
                          str(tmp_path))
    assert code == 1 and out == ""
    assert "export failed validation: lua_matrix: motor numbers" in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
