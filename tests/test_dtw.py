"""Normalised symmetric2 DTW: exact against brute force and dtw-python, path and gradient."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fwmg import (
    FwmgError,
    InvalidTrajectoryError,
    dtw_distance,
    dtw_distance_and_gradient,
    dtw_path,
)


def brute_force_dtw(X: np.ndarray, Y: np.ndarray) -> float:
    """docs/design.md 2.5 literally, in pure Python: g(0,0) = c(0,0), symmetric2 steps, / (N + M)."""
    n, m = len(X), len(Y)
    g = [[math.inf] * m for _ in range(n)]
    for i in range(n):
        for j in range(m):
            c = math.sqrt(sum((float(a) - float(b)) ** 2 for a, b in zip(X[i], Y[j])))
            if i == 0 and j == 0:
                g[i][j] = c
                continue
            candidates = []
            if i > 0 and j > 0:
                candidates.append(g[i - 1][j - 1] + 2 * c)
            if i > 0:
                candidates.append(g[i - 1][j] + c)
            if j > 0:
                candidates.append(g[i][j - 1] + c)
            g[i][j] = min(candidates)
    return g[n - 1][m - 1] / (n + m)


def _pair(rng: np.random.Generator, n: int, m: int, dim: int = 3) -> tuple[np.ndarray, np.ndarray]:
    X = np.cumsum(rng.normal(size=(n, dim)), axis=0)
    Y = np.cumsum(rng.normal(size=(m, dim)), axis=0)
    return X, Y


@pytest.mark.parametrize(
    ("n", "m", "dim"), [(1, 1, 3), (1, 7, 3), (9, 1, 2), (23, 17, 3), (40, 55, 1)]
)
def test_matches_brute_force(n: int, m: int, dim: int) -> None:
    X, Y = _pair(np.random.default_rng(n * 100 + m), n, m, dim)
    assert dtw_distance(X, Y) == pytest.approx(brute_force_dtw(X, Y), abs=1e-9, rel=0)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 25),
    m=st.integers(1, 25),
    seed=st.integers(0, 2**32 - 1),
)
def test_matches_brute_force_property(n: int, m: int, seed: int) -> None:
    X, Y = _pair(np.random.default_rng(seed), n, m)
    assert abs(dtw_distance(X, Y) - brute_force_dtw(X, Y)) < 1e-9


def test_matches_dtw_python_normalized_distance() -> None:
    dtw_python = pytest.importorskip("dtw")
    rng = np.random.default_rng(7)
    for n, m in [(30, 30), (50, 80), (110, 97)]:
        X, Y = _pair(rng, n, m)
        reference = dtw_python.dtw(
            X, Y, dist_method="euclidean", step_pattern=dtw_python.symmetric2
        ).normalizedDistance
        assert dtw_distance(X, Y) == pytest.approx(reference, abs=1e-9, rel=0)


def test_zero_on_identical_series_and_positive_otherwise() -> None:
    X, Y = _pair(np.random.default_rng(1), 60, 60)
    assert dtw_distance(X, X) == 0.0
    assert dtw_distance(X, Y) > 0.0


def test_symmetric() -> None:
    X, Y = _pair(np.random.default_rng(2), 45, 70)
    assert dtw_distance(X, Y) == pytest.approx(dtw_distance(Y, X), abs=1e-12)


@pytest.mark.parametrize(("n", "m"), [(50, 50), (40, 90), (90, 40)])
def test_wide_band_equals_full(n: int, m: int) -> None:
    X, Y = _pair(np.random.default_rng(n + m), n, m)
    assert dtw_distance(X, Y, band=max(n, m)) == dtw_distance(X, Y)
    assert dtw_path(X, Y, band=max(n, m)).distance == dtw_distance(X, Y)


@pytest.mark.parametrize(("n", "m"), [(50, 50), (30, 100), (100, 30), (1, 20), (20, 1), (2, 40)])
def test_narrow_band_is_an_upper_bound_and_finite(n: int, m: int) -> None:
    X, Y = _pair(np.random.default_rng(5), n, m)
    full = dtw_distance(X, Y)
    for band in (0, 1, 3, 10):
        banded = dtw_distance(X, Y, band=band)
        assert np.isfinite(banded)
        assert banded >= full - 1e-12
        assert dtw_path(X, Y, band=band).distance == pytest.approx(banded, abs=1e-12)


def test_path_is_monotone_connected_and_reproduces_the_distance() -> None:
    X, Y = _pair(np.random.default_rng(11), 35, 48)
    result = dtw_path(X, Y)
    path = result.path
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (34, 47)
    steps = np.diff(path, axis=0)
    assert {tuple(s) for s in steps} <= {(1, 1), (1, 0), (0, 1)}
    assert np.all(result.weights[1:] == np.where(steps.sum(axis=1) == 2, 2.0, 1.0))
    assert result.weights[0] == 1.0
    costs = np.linalg.norm(X[path[:, 0]] - Y[path[:, 1]], axis=1)
    assert np.sum(result.weights * costs) / (35 + 48) == pytest.approx(result.distance, abs=1e-12)
    assert result.distance == pytest.approx(dtw_distance(X, Y), abs=1e-12)


def test_gradient_matches_finite_differences() -> None:
    X, Y = _pair(np.random.default_rng(13), 25, 30)
    value, grad = dtw_distance_and_gradient(X, Y)
    assert value == pytest.approx(dtw_distance(X, Y), abs=1e-12)
    eps = 1e-7
    numeric = np.zeros_like(Y)
    for j in range(Y.shape[0]):
        for a in range(3):
            Yp, Ym = Y.copy(), Y.copy()
            Yp[j, a] += eps
            Ym[j, a] -= eps
            numeric[j, a] = (dtw_distance(X, Yp) - dtw_distance(X, Ym)) / (2 * eps)
    np.testing.assert_allclose(grad, numeric, atol=1e-6)


@pytest.mark.parametrize(
    ("X", "Y", "message"),
    [
        (np.zeros((0, 3)), np.zeros((3, 3)), "N >= 1"),
        (np.zeros((3, 3)), np.zeros((3, 2)), "same point dimension"),
        (np.array([[0.0, np.nan, 0.0]]), np.zeros((3, 3)), "NaN or inf"),
        (np.zeros((2, 2, 3)), np.zeros((3, 3)), "shape"),
    ],
)
def test_bad_input_raises(X: np.ndarray, Y: np.ndarray, message: str) -> None:
    with pytest.raises(InvalidTrajectoryError, match=message):
        dtw_distance(X, Y)


@pytest.mark.parametrize("band", [-1.0, float("nan"), float("inf")])
def test_bad_band_raises(band: float) -> None:
    with pytest.raises(FwmgError, match="band"):
        dtw_distance(np.zeros((3, 3)), np.ones((3, 3)), band=band)


@pytest.mark.parametrize("seed", range(6))
def test_anti_diagonal_sweep_gives_the_row_sweeps_bits_and_paths(seed: int) -> None:
    # A band wider than both series is no band, but runs the row sweep: the exact distance's
    # anti-diagonal sweep must give the same bits, and on ties (integer points) the same path.
    rng = np.random.default_rng(seed)
    n, m = (int(v) for v in rng.integers(1, 60, size=2))
    for X, Y in [
        (rng.normal(size=(n, 3)), rng.normal(size=(m, 3))),
        (
            rng.integers(0, 3, size=(n, 2)).astype(float),
            rng.integers(0, 3, size=(m, 2)).astype(float),
        ),
    ]:
        wide = float(n + m)
        assert dtw_distance(X, Y) == dtw_distance(X, Y, band=wide)
        exact, banded = dtw_path(X, Y), dtw_path(X, Y, band=wide)
        np.testing.assert_array_equal(exact.path, banded.path)
        np.testing.assert_array_equal(exact.weights, banded.weights)
        value, grad = dtw_distance_and_gradient(X, Y)
        value_banded, grad_banded = dtw_distance_and_gradient(X, Y, band=wide)
        assert value == value_banded
        np.testing.assert_array_equal(grad, grad_banded)
