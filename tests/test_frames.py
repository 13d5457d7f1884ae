"""Task frames: validation and the group operations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from fwmg import Frame, InvalidFrameError


def random_frame(seed: int) -> Frame:
    rng = np.random.default_rng(seed)
    return Frame(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3))


seeds = st.integers(0, 2**32 - 1)


@settings(max_examples=40, deadline=None)
@given(a=seeds, b=seeds, c=seeds)
def test_group_axioms(a: int, b: int, c: int) -> None:
    F, G, H = random_frame(a), random_frame(b), random_frame(c)
    assert F.compose(G).compose(H).allclose(F.compose(G.compose(H)), atol=1e-12)
    assert F.compose(F.inverse()).allclose(Frame.identity(), atol=1e-12)
    assert F.compose(Frame.identity()).allclose(F, atol=1e-15)
    assert G.relative_to(F).allclose(F.inverse().compose(G), atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=seeds)
def test_pose_and_matrix_round_trips(seed: int) -> None:
    F = random_frame(seed)
    assert Frame.from_pose(F.b, F.quat_wxyz).allclose(F, atol=1e-12)
    assert Frame.from_matrix(F.as_matrix()).allclose(F, atol=0)
    assert Frame.from_dict(F.to_dict()).allclose(F, atol=0)
    points = np.random.default_rng(seed).normal(size=(5, 3))
    np.testing.assert_allclose(F.to_local(F.to_world(points)), points, atol=1e-12)


def test_quaternion_is_wxyz() -> None:
    F = Frame(Rotation.from_euler("z", 90, degrees=True).as_matrix(), np.zeros(3))
    np.testing.assert_allclose(F.quat_wxyz, [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-12)


@pytest.mark.parametrize(
    ("A", "b", "message"),
    [
        (np.diag([1.0, 1.0, 1.1]), np.zeros(3), "not orthonormal"),
        (np.diag([1.0, 1.0, -1.0]), np.zeros(3), "determinant"),
        (np.eye(2), np.zeros(3), r"shape \(3, 3\)"),
        (np.eye(3), np.zeros(2), r"shape \(3,\)"),
        (np.full((3, 3), np.nan), np.zeros(3), "NaN"),
        (np.eye(3), [0.0, np.inf, 0.0], "NaN or inf"),
    ],
)
def test_bad_frames_raise(A: np.ndarray, b: np.ndarray, message: str) -> None:
    with pytest.raises(InvalidFrameError, match=message):
        Frame(A, b)
