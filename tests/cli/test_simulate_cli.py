"""``studio simulate`` through the real entry point: files, exit codes, messages."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from studio.cli.main import main
from studio.design import dumps, load, with_changes


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_writes_csv_json_and_html(tmp_path, capsys):
    out = tmp_path / "run"
    code, stdout, _ = _run(capsys, "simulate", "prototype", "--scenario", "gust", "--out",
                           str(out), "--duration", "6")
    assert code == 0, stdout
    assert "PASSED" in stdout
    csv = (out / "prototype-gust.csv").read_text().splitlines()
    assert csv[0] == ("t,x,y,z,roll,pitch,yaw,vx,vy,vz,p,q,r,omega_1,omega_2,omega_3,omega_4,"
                      "omega_5,omega_6,Fx,Fy,Fz,Mx,My,Mz")
    rows = np.loadtxt(csv[1:], delimiter=",")
    assert rows[-1, 0] == 6.0
    doc = json.loads((out / "prototype-gust.json").read_text())
    assert doc["passed"] and doc["scenario"] == "gust"
    page = (out / "prototype-gust.html").read_text()
    assert "Rotor speeds with limits" in page and "plotly" in page.lower()
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_unknown_scenario_lists_valid_ones(capsys):
    code, _, err = _run_exit(capsys, "simulate", "prototype", "--scenario", "barrel-roll")
    assert code == 2
    assert "seed-6.3" in err and "cog-estimation" in err and "Traceback" not in err


def test_scenario_needing_full_actuation_is_refused(tmp_path, capsys):
    code, _, err = _run(capsys, "simulate", "hexa-x", "--scenario", "forward-saturation",
                        "--out", str(tmp_path))
    assert code == 2
    assert "fully-actuated" in err and "valid scenarios:" in err


def test_bad_duration_is_refused(capsys):
    code, _, err = _run_exit(capsys, "simulate", "prototype", "--scenario", "gust",
                             "--duration", "abc")
    assert code == 2 and "--duration" in err
    code, _, err = _run(capsys, "simulate", "prototype", "--scenario", "gust", "--duration", "1")
    assert code == 2 and "at least" in err


def _run_exit(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code)
    out, err = capsys.readouterr()
    return code, out, err


def test_diverging_run_exits_1_without_traceback(tmp_path):
    heavy = with_changes(load("prototype"), "body", mass_kg=12.0)
    path = tmp_path / "heavy.toml"
    path.write_text(dumps(with_changes(heavy, None, name="heavy")))
    proc = subprocess.run(
        [sys.executable, "-m", "studio", "simulate", str(path), "--scenario", "gust",
         "--out", str(tmp_path / "out"), "--duration", "4", "--no-plots"],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "FAILED" in proc.stderr and "pinned" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert (tmp_path / "out" / "heavy-gust.csv").is_file()  # partial results kept
