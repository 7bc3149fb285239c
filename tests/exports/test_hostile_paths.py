"""The issue-10 vectors through the CLI (a design file) and the browser download path.

Through the CLI the loader may refuse the name (exit 2, nothing written); otherwise the
export must succeed with intact files. Either way no command runs: the payloads would
create marker files in the working directory.
"""

from __future__ import annotations

import dataclasses
import io
import re
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest
import tomli_w

from studio.cli.main import main
from studio.design import load
from studio.exports import validate
from studio.exports.lua_harness import run_script
from studio.manipulator.urdf import URDF_COMMENT
from tests.exports.test_escape import HOSTILE
from tests.exports.test_hostile_exports import BENIGN, _check_file, _normalise

PRESET = Path(__file__).resolve().parents[2] / "assets" / "presets" / "prototype.toml"
MARKERS = ("PWNED", "PWNED2")
RCE = "x\npython.builtins.__import__('os').system('touch PWNED')\n--"
RCE_OPEN = "x\npython.builtins.open('PWNED2', 'w')\n--"
PARM = "x\nARMING_CHECK 0\n#"

VECTORS = [
    (RCE, "apm-6dof"), (RCE, "apm"), (RCE, "apm-matrix"), (RCE, "all"), (RCE_OPEN, "apm"),
    (PARM, "mixer"), (PARM, "apm"), (PARM, "px4"), ("my--design", "urdf"),
    ("a]]b --[[ <!-- */", "all"),
]


def _design_file(folder: Path, name: str) -> Path:
    lines = PRESET.read_text(encoding="utf-8").splitlines()
    (k,) = [i for i, ln in enumerate(lines) if ln.startswith("name = ")]
    lines[k] = tomli_w.dumps({"name": name}).strip()
    path = folder / "evil.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _check_written(path: Path) -> None:
    """One exported file on disk is structurally intact (no injected line or call)."""
    text = path.read_text(encoding="utf-8")
    assert not re.search(r"^ARMING_CHECK", text, flags=re.M), path
    if path.suffix == ".lua":
        names = {c.name for c in run_script(text).calls}
        assert names <= validate._SIX_DOF_CALLS | {"MotorsMatrix:add_motor_raw",
                                                   "MotorsMatrix:init",
                                                   "MotorsMatrix:set_throttle_factor"}
    elif path.suffix == ".parm":
        validate.parse_parm(text)
    elif path.suffix == ".params":
        validate.parse_px4_params(text)
    elif path.suffix == ".urdf":
        parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
        root = ET.fromstring(text, parser=parser)
        assert [el.text for el in root.iter() if el.tag is ET.Comment] == [URDF_COMMENT]


@pytest.mark.parametrize(("name", "fmt"), VECTORS)
def test_cli_export_of_a_hostile_design_file_runs_nothing(
    name: str, fmt: str, tmp_path: Path, monkeypatch, capsys
) -> None:
    monkeypatch.chdir(tmp_path)
    design = _design_file(tmp_path, name)
    out = tmp_path / "out"
    code = main(["export", str(design), "--format", fmt, "--out", str(out)])
    _, err = capsys.readouterr()
    assert "Traceback" not in err
    for marker in MARKERS:
        assert not (tmp_path / marker).exists(), f"{marker} was created: a command ran"
    assert code in (0, 2), err
    written = [p for p in out.rglob("*") if p.is_file()] if out.exists() else []
    if code == 2:
        assert written == [], "a refused export wrote files"
        return
    assert written
    for path in written:
        _check_written(path)


@pytest.mark.parametrize(("name", "fmt"), VECTORS[:4] + VECTORS[5:7] + VECTORS[9:])
def test_cli_export_with_the_loader_bypassed_writes_intact_files(
    name: str, fmt: str, tmp_path: Path, monkeypatch, capsys
) -> None:
    """Even a design the loader never checked (built in code) exports safely via the CLI."""
    import studio.cli.export as cli_export

    evil = dataclasses.replace(load("prototype"), name=name)
    monkeypatch.setattr(cli_export, "load", lambda _source: evil)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    code = main(["export", "prototype", "--format", fmt, "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 0 and "Traceback" not in err, err
    assert not any((tmp_path / m).exists() for m in MARKERS)
    written = [p for p in out.rglob("*") if p.is_file()]
    assert len(written) >= 2  # the format files and manifest.json
    for path in written:
        _check_written(path)


@pytest.mark.parametrize("fmt", ["mixer", "apm", "px4", "urdf"])
@pytest.mark.parametrize("name", [RCE, PARM, "my--design", HOSTILE[5], HOSTILE[14]])
def test_browser_download_of_a_hostile_design(name: str, fmt: str, tmp_path: Path,
                                              monkeypatch) -> None:
    from studio.app.downloads import download_payload

    monkeypatch.chdir(tmp_path)
    proto = load("prototype")
    evil, plain = dataclasses.replace(proto, name=name), dataclasses.replace(proto, name=BENIGN)

    def members(design) -> tuple[str, dict[str, str]]:
        filename, data = download_payload(design, fmt)
        if filename.endswith(".zip"):
            with zipfile.ZipFile(io.BytesIO(data)) as zf:
                files = {n: zf.read(n) for n in zf.namelist()}
        else:
            files = {"urdf" if filename.endswith(".urdf") else fmt: data}
        return filename, {k: _normalise(design, v) for k, v in files.items()}

    filename, got = members(evil)
    _, want = members(plain)
    assert re.fullmatch(r"[a-z0-9][a-z0-9._-]*", filename) and len(filename) < 120
    assert sorted(got) == sorted(want)
    for key in want:
        path = "px4/airframe.params" if key == "px4" else key
        _check_file(path, want[key], got[key])
    assert not list(tmp_path.iterdir())
