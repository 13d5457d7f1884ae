"""Four-step frame-weighted transformation: identity, rigid limits, invariance, Jacobian."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from fwmg import (
    Frame,
    InvalidDemonstrationError,
    InvalidTrajectoryError,
    situation_change,
    transform_trajectory,
)
from fwmg.transform import transform_local


def random_frame(rng: np.random.Generator, scale: float = 1.0) -> Frame:
    return Frame(Rotation.random(random_state=rng).as_matrix(), rng.normal(scale=scale, size=3))


def random_case(seed: int, T: int = 40) -> tuple[np.ndarray, list[Frame], list[Frame], np.ndarray]:
    rng = np.random.default_rng(seed)
    X = np.cumsum(rng.normal(scale=0.05, size=(T, 3)), axis=0) + rng.normal(size=3)
    frames_demo = [random_frame(rng), random_frame(rng)]
    frames_new = [random_frame(rng), random_frame(rng)]
    f2 = rng.uniform(-0.2, 1.2, size=T)
    return X, frames_demo, frames_new, f2


seeds = st.integers(0, 2**32 - 1)


@settings(max_examples=50, deadline=None)
@given(seed=seeds)
def test_identity_situation_returns_the_reference(seed: int) -> None:
    X, frames, _, f2 = random_case(seed)
    np.testing.assert_allclose(transform_trajectory(X, frames, frames, f2), X, atol=1e-12, rtol=0)


@settings(max_examples=50, deadline=None)
@given(seed=seeds)
def test_f2_zero_moves_rigidly_with_frame_1(seed: int) -> None:
    X, frames_demo, frames_new, _ = random_case(seed)
    out = transform_trajectory(X, frames_demo, frames_new, np.zeros(len(X)))
    np.testing.assert_allclose(frames_new[0].to_local(out), frames_demo[0].to_local(X), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(seed=seeds)
def test_f2_one_moves_rigidly_with_frame_2(seed: int) -> None:
    X, frames_demo, frames_new, _ = random_case(seed)
    out = transform_trajectory(X, frames_demo, frames_new, np.ones(len(X)))
    np.testing.assert_allclose(frames_new[1].to_local(out), frames_demo[1].to_local(X), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(seed=seeds)
def test_invariant_to_a_global_rigid_transform(seed: int) -> None:
    X, frames_demo, frames_new, f2 = random_case(seed)
    G = random_frame(np.random.default_rng(seed + 1))
    out = transform_trajectory(X, frames_demo, frames_new, f2)
    moved = transform_trajectory(
        G.to_world(X), [G.compose(f) for f in frames_demo], [G.compose(f) for f in frames_new], f2
    )
    np.testing.assert_allclose(moved, G.to_world(out), atol=1e-11)
    # Moving only the demonstration (path and its frames) changes nothing.
    demo_moved = transform_trajectory(
        G.to_world(X), [G.compose(f) for f in frames_demo], frames_new, f2
    )
    np.testing.assert_allclose(demo_moved, out, atol=1e-11)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, f=st.floats(-0.5, 1.5))
def test_constant_f2_is_a_rigid_motion(seed: int, f: float) -> None:
    """For any constant f2 every pairwise distance of the path is preserved."""
    X, frames_demo, frames_new, _ = random_case(seed, T=15)
    out = transform_trajectory(X, frames_demo, frames_new, np.full(len(X), f))
    dist = lambda P: np.linalg.norm(P[:, None] - P[None, :], axis=-1)  # noqa: E731
    np.testing.assert_allclose(dist(out), dist(X), atol=1e-11)


def test_matches_the_step_by_step_definition() -> None:
    X, (F1, F2), (G1, G2), f2 = random_case(3)
    A1, b1, A2, b2 = F1.A, F1.b, F2.A, F2.b
    B1, c1, B2, c2 = G1.A, G1.b, G2.A, G2.b
    b2p, A2p = A1.T @ (b2 - b1), A1.T @ A2
    c2p, B2p = B1.T @ (c2 - c1), B1.T @ B2
    expected = []
    for x, f in zip(X, f2):
        xp = A1.T @ (x - b1)
        xt = xp + f * (c2p - b2p)
        T = Rotation.from_rotvec(f * Rotation.from_matrix(B2p @ A2p.T).as_rotvec()).as_matrix()
        expected.append(B1 @ (T @ (xt - c2p) + c2p) + c1)
    np.testing.assert_allclose(
        transform_trajectory(X, [F1, F2], [G1, G2], f2), expected, atol=1e-12
    )


def test_jacobian_matches_finite_differences() -> None:
    X, frames_demo, frames_new, f2 = random_case(5)
    change = situation_change(frames_demo, frames_new)
    X_local = frames_demo[0].to_local(X)
    _, jac = transform_local(X_local, change, f2, with_jacobian=True)
    assert jac is not None
    eps = 1e-6
    plus, _ = transform_local(X_local, change, f2 + eps)
    minus, _ = transform_local(X_local, change, f2 - eps)
    np.testing.assert_allclose(jac, (plus - minus) / (2 * eps), atol=1e-8)


def test_bad_input_raises() -> None:
    X, frames_demo, frames_new, f2 = random_case(0)
    with pytest.raises(InvalidTrajectoryError, match="f2_values must have shape"):
        transform_trajectory(X, frames_demo, frames_new, f2[:-1])
    with pytest.raises(InvalidTrajectoryError, match="NaN or inf"):
        transform_trajectory(X, frames_demo, frames_new, np.full(len(X), np.nan))
    with pytest.raises(InvalidTrajectoryError, match="NaN or inf"):
        transform_trajectory(np.full_like(X, np.inf), frames_demo, frames_new, f2)
    with pytest.raises(InvalidTrajectoryError, match=r"\(T, 3\)"):
        transform_trajectory(X[:, :2], frames_demo, frames_new, f2)
    with pytest.raises(InvalidTrajectoryError, match="at least 2 points"):
        transform_trajectory(X[:1], frames_demo, frames_new, f2[:1])
    with pytest.raises(InvalidDemonstrationError, match="needs 2 frames"):
        transform_trajectory(X, frames_demo[:1], frames_new, f2)
    with pytest.raises(InvalidDemonstrationError, match=r"fwmg\.Frame"):
        transform_trajectory(X, [np.eye(4), frames_demo[1]], frames_new, f2)  # type: ignore[list-item]
