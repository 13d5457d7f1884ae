"""Progress index (eq. 1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from fwmg import InvalidTrajectoryError, progress_index


def test_values_on_a_known_polyline() -> None:
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 3, 0], [1, 3, 0], [1, 3, 4]], dtype=float)
    np.testing.assert_allclose(progress_index(X), [0, 1 / 8, 4 / 8, 4 / 8, 1], atol=1e-15)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 60))
def test_monotone_endpoints_and_rigid_invariance(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    d = progress_index(X)
    assert d[0] == 0.0 and d[-1] == 1.0
    assert np.all(np.diff(d) >= 0)
    R = Rotation.random(random_state=seed % 2**31).as_matrix()
    np.testing.assert_allclose(progress_index(X @ R.T + rng.normal(size=3)), d, atol=1e-12)


@pytest.mark.parametrize(
    ("X", "message"),
    [
        (np.zeros((1, 3)), "at least 2 points"),
        (np.ones((5, 3)), "zero-length"),
        (np.zeros((5, 2)), r"shape \(T, 3\)"),
        (np.array([[0, 0, 0], [np.inf, 0, 0]]), "NaN or inf"),
        (np.array([[0, 0, 0], [np.nan, 0, 0]]), "NaN or inf"),
    ],
)
def test_bad_input_raises(X: np.ndarray, message: str) -> None:
    with pytest.raises(InvalidTrajectoryError, match=message):
        progress_index(X)
