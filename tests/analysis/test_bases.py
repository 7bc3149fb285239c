"""The n-rotor bases: physically derived rows, E at n = 6, degeneracy at n = 4."""

from __future__ import annotations

import numpy as np
import pytest

from studio.allocation import allocation
from studio.analysis.bases import (
    BASIS_ROWS,
    hexrotor_E,
    is_orthonormal,
    nrotor_basis,
    row_norms,
)
from studio.design import load, with_changes


def test_hexrotor_basis_equals_spec_notes_E() -> None:
    np.testing.assert_allclose(nrotor_basis(6), hexrotor_E(), rtol=0, atol=1e-15)


def test_rows_are_unit_norm_and_named() -> None:
    assert BASIS_ROWS == ("forward", "lateral", "throttle", "roll", "pitch", "yaw")
    for n in (4, 6, 8, 10, 12):
        e = nrotor_basis(n)
        assert e.shape == (6, n)
        np.testing.assert_allclose(np.linalg.norm(e, axis=1), 1.0, atol=1e-15)


@pytest.mark.parametrize("n", [6, 8, 10, 12])
def test_rows_orthonormal_for_six_or_more(n: int) -> None:
    e = nrotor_basis(n)
    np.testing.assert_allclose(e @ e.T, np.eye(6), atol=1e-14)
    assert is_orthonormal(n)


def test_quadrotor_forward_parallel_to_pitch() -> None:
    e = nrotor_basis(4)
    assert abs(abs(e[0] @ e[4]) - 1.0) < 1e-14  # forward ∥ pitch
    assert abs(abs(e[1] @ e[3]) - 1.0) < 1e-14  # lateral ∥ roll
    assert np.linalg.matrix_rank(e) == 4
    assert not is_orthonormal(4)


def test_row_norms_generalise_eq_3_30_factors() -> None:
    np.testing.assert_allclose(row_norms(6), np.sqrt([3, 3, 6, 3, 3, 6]), atol=1e-14)
    for n in (4, 8, 10, 12):
        np.testing.assert_allclose(row_norms(n), np.sqrt([n / 2, n / 2, n, n / 2, n / 2, n]),
                                   atol=1e-13)


def test_arrays_are_read_only() -> None:
    for arr in (nrotor_basis(6), hexrotor_E()):
        with pytest.raises(ValueError):
            arr[0, 0] = 1.0


@pytest.mark.parametrize("n", [6, 8, 10, 12])
def test_rows_of_tilted_allocation_are_proportional_to_basis(n: int) -> None:
    design = with_changes(load("prototype"), "airframe", rotor_count=n)
    a = allocation(design).matrix
    e = nrotor_basis(n)
    for k in range(6):
        row = a[k] / np.linalg.norm(a[k])
        assert abs(abs(row @ e[k]) - 1.0) < 1e-12, BASIS_ROWS[k]


def test_bad_rotor_count_is_rejected() -> None:
    for n in (3, 5, 2):
        with pytest.raises(ValueError, match="even integer"):
            nrotor_basis(n)
