"""RBF relevance basis: the authors' unnormalised definition."""

from __future__ import annotations

import numpy as np
import pytest

from fwmg import FwmgError, basis_centres, progress_grid, rbf_basis


def test_definition() -> None:
    d = np.array([0.0, 0.3, 1.0])
    Phi = rbf_basis(d, n_basis=10, spread=5.0)
    c = np.linspace(0, 1, 10)
    assert Phi.shape == (3, 10)
    np.testing.assert_allclose(Phi, np.exp(-5.0 * (d[:, None] - c[None, :]) ** 2), rtol=1e-15)
    assert Phi[0, 0] == 1.0 and Phi[2, 9] == 1.0
    assert not np.allclose(Phi.sum(axis=1), 1.0)  # not normalised


def test_parameters_and_grid() -> None:
    np.testing.assert_allclose(basis_centres(4), [0, 1 / 3, 2 / 3, 1])
    assert rbf_basis(0.5, n_basis=3, spread=2.0).shape == (1, 3)
    grid = progress_grid(100)
    assert grid.shape == (100,) and grid[0] == 0.0 and grid[-1] == 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"d": [0.1], "n_basis": 0}, "n_basis"),
        ({"d": [0.1], "spread": -1.0}, "spread"),
        ({"d": [np.nan]}, "NaN"),
        ({"d": [[0.1, 0.2]]}, "1-D"),
    ],
)
def test_bad_input_raises(kwargs: dict, message: str) -> None:
    with pytest.raises(FwmgError, match=message):
        rbf_basis(**kwargs)
