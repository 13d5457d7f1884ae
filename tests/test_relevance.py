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


DENSE = np.linspace(0.0, 1.0, 100_001)
"""A thousand times finer than the fit's constraint grid."""


def test_bound_relevances_moves_rows_into_the_simplex_and_keeps_those_inside() -> None:
    from fwmg.relevance import bound_relevances

    inside = np.array([[0.3, 0.7], [1.0, 0.0], [0.2, 0.5]])[:, :2]
    assert bound_relevances(inside) is inside
    F = np.array([[1.0 + 1e-5, -1e-5, 0.0], [-0.5, 0.9, 0.6], [0.1, 0.2, 0.7]])
    B = bound_relevances(F)
    np.testing.assert_allclose(B, [[1.0, 0.0, 0.0], [0.0, 0.6, 0.4], [0.1, 0.2, 0.7]])
    assert B.min() >= 0.0 and B.max() <= 1.0
    np.testing.assert_allclose(B.sum(axis=1), 1.0, rtol=0, atol=1e-15)


def test_fitted_relevances_stay_in_0_1_between_the_grid_points() -> None:
    from fwmg import FrameWeightedGenerator, make_synthetic_demos, make_synthetic_frame_demos

    two = FrameWeightedGenerator().fit(make_synthetic_demos(2, np.random.default_rng(3)))
    # A step from 0 to 1 at d = 0.5 held on the grid, as an active constraint does: the sum of
    # Gaussians overshoots both ways between the grid points.
    grid = progress_grid(100)
    two.w = np.linalg.lstsq(rbf_basis(grid), (grid > 0.5).astype(float), rcond=None)[0]
    raw = rbf_basis(DENSE, two.n_basis, two.spread) @ np.asarray(two.w)
    assert raw.min() < 0.0 and raw.max() > 1.0
    f2 = two.f2_relevance(DENSE)
    assert f2.min() >= 0.0 and f2.max() <= 1.0
    F2 = two.relevance(DENSE)
    assert F2.min() >= 0.0 and F2.max() <= 1.0
    # Where the raw sum of Gaussians is inside, the bound changes nothing.
    inside = (raw >= 0.0) & (raw <= 1.0)
    np.testing.assert_array_equal(f2[inside], raw[inside])
    three = FrameWeightedGenerator().fit(
        make_synthetic_frame_demos(2, np.random.default_rng(0), n_frames=3)
    )
    F = three.relevance(DENSE)
    assert F.shape == (DENSE.size, 3) and F.min() >= 0.0 and F.max() <= 1.0
    np.testing.assert_allclose(F.sum(axis=1), 1.0, rtol=0, atol=1e-12)
