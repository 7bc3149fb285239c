"""The batch engine agrees with the per-design metrics, and its A with the per-design A."""

from __future__ import annotations

import math

import numpy as np
import pytest

from studio.allocation import allocation
from studio.analysis.metrics import METRIC_NAMES, design_metrics
from studio.design import load, with_changes
from studio.geometry import rotor_geometry
from studio.sweep.batch import Candidates, design_of, evaluate, matrices, per_rotor_of, symmetric

PROTO = load("prototype")
NO_ARM = with_changes(PROTO, manipulator=None, name="no-arm")
OFFSET = with_changes(NO_ARM, "body", cog_offset_m=(0.03, -0.02, 0.0))


def _random_symmetric(rng: np.random.Generator, size: int) -> Candidates:
    return symmetric(rng.choice([4, 6, 8, 10, 12], size), rng.uniform(0.0, 89.5, size),
                     rng.uniform(0.4, 1.2, size), rng.choice([-1, 1], size),
                     rng.choice([-1, 1], size))


def _random_per_rotor(rng: np.random.Generator, n: int, size: int) -> Candidates:
    c = per_rotor_of(symmetric(n, rng.uniform(5.0, 60.0, size), rng.uniform(0.4, 1.2, size),
                               rng.choice([-1, 1], size), rng.choice([-1, 1], size)))
    assert c.alpha_deg is not None and c.beta_deg is not None
    return Candidates(rotor_count=c.rotor_count, cross_span_m=c.cross_span_m, spin_q1=c.spin_q1,
                      tilt_deg=c.tilt_deg, alpha_sign=c.alpha_sign,
                      alpha_deg=c.alpha_deg + rng.normal(0.0, 25.0, c.alpha_deg.shape),
                      beta_deg=np.clip(c.beta_deg + rng.normal(0.0, 15.0, c.beta_deg.shape),
                                       0.0, 89.0))


def _assert_agree(base, cands: Candidates, payload: float | None = None) -> None:
    out = evaluate(base, cands, payload_kg=payload)
    for i in range(len(cands)):
        ref = design_metrics(design_of(base, cands, i), payload_kg=payload).values
        for name in METRIC_NAMES:
            a, b = float(out[name][i]), ref[name]
            if math.isnan(b):
                assert math.isnan(a), (name, i, a, b)
            else:
                assert a == pytest.approx(b, rel=1e-9, abs=1e-9), (name, i, a, b)


def test_vectorised_allocation_equals_the_per_design_one() -> None:
    rng = np.random.default_rng(3)
    for cands in (_random_symmetric(rng, 30), _random_per_rotor(rng, 8, 10)):
        for n in np.unique(cands.rotor_count):
            part = cands.take(np.flatnonzero(cands.rotor_count == n))
            a = matrices(NO_ARM, part)
            for i in range(len(part)):
                d = design_of(NO_ARM, part, i)
                np.testing.assert_allclose(a[i], allocation(d).matrix, rtol=0, atol=1e-15)
                np.testing.assert_allclose(
                    matrices(NO_ARM, part.take(slice(i, i + 1)))[0], a[i], rtol=0, atol=0)
                assert rotor_geometry(d).rotor_count == n


def test_symmetric_batch_matches_design_metrics() -> None:
    _assert_agree(NO_ARM, _random_symmetric(np.random.default_rng(0), 40))


def test_per_rotor_batch_matches_design_metrics_with_cog_offset_and_payload() -> None:
    rng = np.random.default_rng(1)
    for n in (6, 8, 12):
        _assert_agree(OFFSET, _random_per_rotor(rng, n, 6), payload=0.4)


def test_arm_workspace_fraction_matches() -> None:
    _assert_agree(PROTO, _random_symmetric(np.random.default_rng(2), 5), payload=0.2)


def test_per_rotor_form_of_a_symmetric_design_is_the_same_airframe() -> None:
    c = symmetric([6, 6], [30.0, 55.0], [0.7024, 0.9], [1, -1], [-1, 1])
    a_sym = evaluate(NO_ARM, c)
    a_per = evaluate(NO_ARM, per_rotor_of(c))
    for name in METRIC_NAMES:
        np.testing.assert_allclose(a_per[name], a_sym[name], rtol=1e-9, atol=1e-9,
                                   equal_nan=True)


def test_slow_metrics_are_skipped_unless_asked() -> None:
    c = symmetric(6, 30.0, 0.7, 1, -1)
    out = evaluate(PROTO, c, slow=set())
    assert math.isnan(out["hover_force_set_volume_n3"][0])
    assert math.isnan(out["workspace_hover_feasible_fraction"][0])
    assert math.isfinite(out["lateral_force_at_hover_n"][0])


def test_class_rotations_are_the_conventions_rotations_of_table_2_1() -> None:
    from studio.conventions import rot_x, rot_y, rot_z
    from studio.geometry import class_rotations

    table = {
        "J": lambda g, a, b: rot_z(g), "K1": lambda g, a, b: rot_z(g) @ rot_x(a),
        "K2": lambda g, a, b: rot_z(g) @ rot_y(a),
        "Q1": lambda g, a, b: rot_z(g) @ rot_x(a) @ rot_y(b),
        "Q2": lambda g, a, b: rot_z(g) @ rot_x(a) @ rot_z(b),
        "Q3": lambda g, a, b: rot_z(g) @ rot_y(a) @ rot_x(b),
        "Q4": lambda g, a, b: rot_z(g) @ rot_y(a) @ rot_z(b),
        "S1": lambda g, a, b: rot_z(g + a) @ rot_y(b),
        "S2": lambda g, a, b: rot_z(g + a) @ rot_x(b),
    }
    rng = np.random.default_rng(4)
    g, a, b = rng.uniform(-4, 4, (3, 2, 5))
    for name, ref in table.items():
        out = class_rotations(name, g, a, b)
        assert out.shape == (2, 5, 3, 3)
        for i in range(2):
            for j in range(5):
                np.testing.assert_allclose(out[i, j], ref(g[i, j], a[i, j], b[i, j]),
                                           rtol=0, atol=1e-15)


def test_pinv_from_svd_is_numpy_pinv() -> None:
    from studio.allocation import pinv_from_svd

    rng = np.random.default_rng(6)
    for n in (4, 6, 8, 12):
        a = matrices(NO_ARM, symmetric(n, rng.uniform(0, 89, 20), rng.uniform(0.4, 1.2, 20), 1,
                                       -1))
        u, s, vt = np.linalg.svd(a)
        ref = np.linalg.pinv(a, rcond=1e-9)
        np.testing.assert_allclose(pinv_from_svd(u, s, vt), ref, rtol=1e-12,
                                   atol=1e-12 * np.abs(ref).max())
