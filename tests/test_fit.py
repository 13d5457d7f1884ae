"""Fitting w: objective, analytic gradient, recovery of a known f2, determinism, bad input."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
import pytest
from numpy.polynomial import legendre
from scipy.optimize import minimize

from fwmg import (
    Demonstration,
    FitError,
    Frame,
    InvalidDemonstrationError,
    PairwiseObjective,
    dtw_distance,
    fit_relevance_weights,
    make_synthetic_demos,
    progress_grid,
    progress_index,
    rbf_basis,
    synthetic_f2,
    transform_trajectory,
)


@pytest.fixture(scope="module")
def demos() -> list[Demonstration]:
    return make_synthetic_demos(4, np.random.default_rng(42))


def test_objective_is_the_mean_dtw_over_ordered_pairs(demos: list[Demonstration]) -> None:
    w = np.random.default_rng(0).uniform(0, 0.3, size=10)
    expected = []
    for i, k in itertools.permutations(range(4), 2):
        d = progress_index(demos[k].positions)
        X_hat = transform_trajectory(
            demos[k].positions, demos[k].frames, demos[i].frames, rbf_basis(d) @ w
        )
        expected.append(dtw_distance(demos[i].positions, X_hat))
    objective = PairwiseObjective(demos)
    assert objective.n_pairs == 12
    assert objective.value(w) == pytest.approx(np.mean(expected), abs=1e-14)
    assert objective.value_and_gradient(w)[0] == pytest.approx(np.mean(expected), abs=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gradient_matches_finite_differences(demos: list[Demonstration], seed: int) -> None:
    objective = PairwiseObjective(demos[:3])
    w = np.random.default_rng(seed).uniform(-0.1, 0.3, size=10)
    _, grad = objective.value_and_gradient(w)
    eps = 1e-7
    numeric = np.array(
        [
            (objective.value(w + eps * e) - objective.value(w - eps * e)) / (2 * eps)
            for e in np.eye(10)
        ]
    )
    np.testing.assert_allclose(grad, numeric, rtol=1e-4, atol=1e-8)


def test_recovers_a_known_sigmoid(demos: list[Demonstration]) -> None:
    w, diagnostics = fit_relevance_weights(demos)
    grid = progress_grid(100)
    fitted = rbf_basis(grid) @ w
    assert np.max(np.abs(fitted - synthetic_f2(grid))) < 0.05
    assert diagnostics.objective < 1e-3  # reproduction (training) error, metres
    assert diagnostics.objective < diagnostics.initial_objective
    assert fitted.min() >= -1e-9 and fitted.max() <= 1 + 1e-9
    assert diagnostics.max_constraint_violation <= 1e-9
    assert diagnostics.success and diagnostics.iterations > 0 and diagnostics.time_s > 0
    assert diagnostics.n_pairs == 12
    assert diagnostics.objective == pytest.approx(PairwiseObjective(demos).value(w), abs=0)


def test_fit_is_deterministic(demos: list[Demonstration]) -> None:
    w1, d1 = fit_relevance_weights(demos[:2])
    w2, d2 = fit_relevance_weights(demos[:2])
    np.testing.assert_array_equal(w1, w2)
    assert d1.objective == d2.objective and d1.iterations == d2.iterations


def test_band_fit_agrees_with_the_exact_fit(demos: list[Demonstration]) -> None:
    w_exact, _ = fit_relevance_weights(demos[:2])
    w_band, d_band = fit_relevance_weights(demos[:2], band=20)
    grid = progress_grid(100)
    assert np.max(np.abs(rbf_basis(grid) @ (w_exact - w_band))) < 0.01
    assert d_band.objective < 1e-3


def _bumped(demos: list[Demonstration], seed: int) -> list[Demonstration]:
    """The demos with a seeded 2 cm bump each, so that no f2 reproduces them (optimum > 0)."""
    bumped = []
    for i, demo in enumerate(demos):
        s = np.linspace(0.0, 1.0, len(demo.positions))
        direction = np.random.default_rng([seed, i]).normal(size=3)
        bump = 0.02 * np.sin(np.pi * s)[:, None] * direction
        bumped.append(Demonstration(positions=demo.positions + bump, frames=demo.frames))
    return bumped


def _legendre_reference(demos: list[Demonstration], degree: int = 11) -> float:
    """Best objective over ``f2 = sum_j a_j P_j(2d - 1)`` (Legendre basis: condition number
    4.6 on the grid), SLSQP with finite-difference gradients, same constraints on the grid."""
    objective = PairwiseObjective(demos)
    vander = legendre.legvander(2 * progress_grid(100) - 1, degree)

    def f2_of(a: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        return lambda d: legendre.legvander(2 * d - 1, degree) @ a

    constraints = {
        "type": "ineq",
        "fun": lambda a: np.concatenate([vander @ a, 1 - vander @ a]),
        "jac": lambda a: np.vstack([vander, -vander]),
    }
    result = minimize(
        lambda a: objective.value_for(f2_of(a)),
        np.zeros(degree + 1),
        method="SLSQP",
        constraints=[constraints],
        options={"maxiter": 500, "ftol": 1e-12},
    )
    return objective.value_for(f2_of(result.x))


def test_q20_fit_reaches_the_well_conditioned_optimum() -> None:
    # At Q = 20, h = 5 the grid basis has condition number ~8e16; without truncating its
    # singular values SLSQP stopped after ~10 iterations at 3x the optimum (0.034 here).
    demos = _bumped(make_synthetic_demos(3, np.random.default_rng(0)), seed=0)
    w, diagnostics = fit_relevance_weights(demos, n_basis=20, spread=5.0)
    reference = _legendre_reference(demos)
    assert reference > 0.01  # the bumps make the optimum positive
    assert diagnostics.objective == pytest.approx(reference, rel=2e-3)
    assert diagnostics.basis_rank == 12 and diagnostics.success
    assert diagnostics.max_constraint_violation <= 1e-9
    fitted = rbf_basis(progress_grid(100), 20, 5.0) @ w
    assert fitted.min() >= -1e-9 and fitted.max() <= 1 + 1e-9


def test_q20_fit_recovers_the_known_sigmoid(demos: list[Demonstration]) -> None:
    w, diagnostics = fit_relevance_weights(demos, n_basis=20, spread=5.0)
    grid = progress_grid(100)
    assert np.max(np.abs(rbf_basis(grid, 20, 5.0) @ w - synthetic_f2(grid))) < 0.05
    assert diagnostics.objective < 1e-4


def test_truncation_leaves_the_paper_basis_unchanged(demos: list[Demonstration]) -> None:
    # Q = 10, h = 5: s_10 / s_1 = 1.5e-8 > rcond, so the whitening is the exact change of
    # variables it always was, to the last bit.
    w, diagnostics = fit_relevance_weights(demos[:2])
    w_full, diagnostics_full = fit_relevance_weights(demos[:2], rcond=0.0)
    np.testing.assert_array_equal(w, w_full)
    assert diagnostics.basis_rank == diagnostics_full.basis_rank == 10
    assert diagnostics.objective == diagnostics_full.objective


def test_truncated_w_is_the_minimum_norm_one(demos: list[Demonstration]) -> None:
    w, diagnostics = fit_relevance_weights(demos[:2], n_basis=20, spread=5.0)
    grid_basis = rbf_basis(progress_grid(100), 20, 5.0)
    Vt = np.linalg.svd(grid_basis)[2]
    assert diagnostics.basis_rank is not None and diagnostics.basis_rank < 20
    # w has no component along the dropped right singular vectors
    assert np.max(np.abs(Vt[diagnostics.basis_rank :] @ w)) < 1e-9 * np.linalg.norm(w)


def test_bad_input_raises(demos: list[Demonstration]) -> None:
    with pytest.raises(FitError, match="at least 2 demonstrations"):
        fit_relevance_weights(demos[:1])
    with pytest.raises(FitError, match="at least 2 demonstrations"):
        fit_relevance_weights([])
    three_frames = Demonstration(
        positions=demos[1].positions, frames=[*demos[1].frames, Frame.identity()]
    )
    with pytest.raises(InvalidDemonstrationError, match="same number of frames"):
        fit_relevance_weights([demos[0], three_frames])
    with pytest.raises(InvalidDemonstrationError, match=r"fwmg\.Demonstration"):
        fit_relevance_weights([demos[0], demos[1].positions])  # type: ignore[list-item]
    with pytest.raises(FitError, match="w0"):
        fit_relevance_weights(demos[:2], w0=np.zeros(3))
    for rcond in (-1e-3, 1.0, np.nan):
        with pytest.raises(FitError, match=r"rcond must be in \[0, 1\)"):
            fit_relevance_weights(demos[:2], rcond=rcond)
