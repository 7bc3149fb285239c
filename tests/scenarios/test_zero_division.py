"""A ZeroDivisionError raised by the compiled loop (numba raises where NumPy would give
inf/NaN) ends the run as a failure at the step that raised, found by bisecting replays of
the chunk (studio.simulate._replay_to_zero_division).

Which first — NaN or a division by zero — a real diverging design meets depends on the
NumPy/numba versions' floating-point details, so the raise is injected here at a chosen step
through a wrapper that runs the real loop up to that step: the bisection must find exactly
that step for any chunk size, and the records stop at the last good step."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from studio import simulate as sim
from studio.design import load

REAL_LOOP = sim._loop


def _raising_at(step: int) -> Any:
    def loop(x: np.ndarray, cs: np.ndarray, k0: int, k1: int, *rest: Any) -> tuple[int, int]:
        if k1 <= step:
            return REAL_LOOP(x, cs, k0, k1, *rest)
        if k0 < step:
            REAL_LOOP(x, cs, k0, step, *rest)
        raise ZeroDivisionError("float division by zero")

    return loop


@pytest.mark.parametrize(("step", "chunk"), [(137, 5000), (137, 50), (1, 5000), (400, 100)])
def test_a_division_by_zero_ends_the_run_at_its_step(monkeypatch: pytest.MonkeyPatch,
                                                     step: int, chunk: int) -> None:
    design = load("prototype")
    clean = sim.simulate(design, duration_s=1.0, dt_s=1e-3, record_every=1, chunk_steps=chunk)
    assert clean.ok
    monkeypatch.setattr(sim, "_loop", _raising_at(step))
    result = sim.simulate(design, duration_s=1.0, dt_s=1e-3, record_every=1, chunk_steps=chunk)
    assert result.failure == ("the simulation diverged (a division by zero in the plant or "
                              f"controller) at t = {step * 1e-3:.3f} s")
    rows = len(result.t)
    assert rows == step  # samples of steps 0 … step − 1: the last good state is the last row
    np.testing.assert_array_equal(result.t, clean.t[:rows])
    np.testing.assert_array_equal(result.states, clean.states[:rows])
