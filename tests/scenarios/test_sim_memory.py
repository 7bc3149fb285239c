"""Simulation size bounds, chunked reference, spooled records and the first sample's saturation."""

from __future__ import annotations

import numpy as np
import pytest

import studio.simulate as sim_mod
from studio.design import load, with_changes
from studio.scenarios import run_scenario
from studio.scenarios.output import csv_chunks, csv_text, plot_indices, plots_html
from studio.simulate import MAX_STEPS, check_run_size, record_interval, simulate
from studio.trajectory.reference import qlq_pose_reference

TARGET = np.array([0.25, 0.5, 1.0, 0.1, 0.05, 0.7])


def _reference(t: np.ndarray):
    return qlq_pose_reference(t, np.zeros(6), TARGET, eta=0.5, duration_s=1.0)


def _gust(t: np.ndarray) -> np.ndarray:
    out = np.zeros((t.shape[0], 6))
    out[t >= 0.3, 1] = 2.0
    return out


def _fields(run) -> list[np.ndarray]:
    return [run.t, run.states, run.euler, run.wrench, run.wrench_cmd, run.saturated,
            run.cog_estimate, run.reference.position, run.reference.euler,
            run.reference.force_command, run.peak_rotor_speed_rad_s]


def test_run_size_bounds() -> None:
    assert check_run_size(8.0, 1e-3) == 8000
    for duration, dt, words in ((1e9, 1e-3, "at most 3600 s"), (float("nan"), 1e-3, "> 0"),
                                (1.0, 1e-9, "1e-05 <= dt"), (1.0, 0.5, "<= 0.02"),
                                (3000.0, 1e-4, f"at most {MAX_STEPS:,} steps")):
        with pytest.raises(ValueError, match=words):
            check_run_size(duration, dt)
    with pytest.raises(ValueError, match="at most"):
        simulate(load("prototype"), duration_s=1e5)
    assert record_interval(1000, 10) == 10
    assert record_interval(10 * sim_mod.MAX_RECORDS, 1) == 11


def test_chunking_does_not_change_the_result() -> None:
    design = load("prototype")
    a = simulate(design, duration_s=1.2, reference=_reference, disturbance=_gust)
    b = simulate(design, duration_s=1.2, reference=_reference, disturbance=_gust,
                 chunk_steps=37)
    for x, y in zip(_fields(a), _fields(b), strict=True):
        assert np.array_equal(x, y)
    assert a.t[-1] == pytest.approx(1.2) and a.t.shape == (121,)


def test_a_spooled_record_equals_the_in_memory_one(monkeypatch: pytest.MonkeyPatch,
                                                   tmp_path) -> None:
    design = load("prototype")
    ram = simulate(design, duration_s=0.6, reference=_reference, disturbance=_gust)
    monkeypatch.setattr(sim_mod, "SPOOL_BYTES", 0)
    disk = simulate(design, duration_s=0.6, reference=_reference, disturbance=_gust,
                    spool_dir=tmp_path)
    assert list(tmp_path.iterdir()) == []  # the spool file has no name
    assert not disk.states.flags.owndata and not disk.states.flags.writeable
    for x, y in zip(_fields(ram), _fields(disk), strict=True):
        assert np.array_equal(x, y)
    result = run_scenario(design, "gust", duration_s=4.0)
    assert result.sim.t.shape[0] == 401


def test_long_runs_record_fewer_samples(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sim_mod, "MAX_RECORDS", 40)
    run = simulate(load("prototype"), duration_s=1.0, reference=_reference)
    assert run.record_dt_s == pytest.approx(0.026) and run.t.shape[0] <= 40
    assert np.allclose(np.diff(run.t), 0.026)


def test_the_first_sample_respects_the_rotor_saturation() -> None:
    heavy = with_changes(load("prototype"), "body", mass_kg=300.0)
    result = run_scenario(heavy, "seed-6.3", duration_s=4.0)
    omega = result.sim.rotor_speeds
    assert np.all(omega[0] <= heavy.rotor.max_speed_rad_s)
    assert np.all(omega <= heavy.rotor.max_speed_rad_s) and np.all(omega >= 0)
    first = [float(v) for v in csv_text(result.sim).splitlines()[1].split(",")[13:19]]
    assert max(first) == heavy.rotor.max_speed_rad_s
    assert max(result.summary["peak_rotor_speed_rad_s"]) <= heavy.rotor.max_speed_rad_s


def test_csv_blocks_and_plot_decimation() -> None:
    result = run_scenario(load("prototype"), "gust", duration_s=4.0)
    text = csv_text(result.sim)
    assert b"".join(csv_chunks(result.sim, block_rows=7)).decode() == text
    assert len(text.splitlines()) == result.sim.t.shape[0] + 1
    assert plot_indices(5).tolist() == [0, 1, 2, 3, 4]
    idx = plot_indices(100_001, limit=1000)
    assert idx[0] == 0 and idx[-1] == 100_000 and idx.shape[0] <= 1001
    assert "The plots show" not in plots_html(result)
