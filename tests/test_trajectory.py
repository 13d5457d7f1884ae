"""Demonstration and Trajectory validation."""

from __future__ import annotations

import numpy as np
import pytest

from fwmg import (
    Demonstration,
    Frame,
    InvalidDemonstrationError,
    InvalidTrajectoryError,
    Trajectory,
)
from fwmg.trajectory import check_same_frame_count

FRAMES = [Frame.identity(), Frame(np.eye(3), [1.0, 0.0, 0.0])]
X = np.linspace([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], 10)


@pytest.mark.parametrize(
    ("positions", "error", "message"),
    [
        (np.array([[0.0, 0.0, 0.0]]), InvalidTrajectoryError, "at least 2 points"),
        (np.zeros((4, 3)), InvalidTrajectoryError, "zero-length"),
        (np.zeros((4, 2)), InvalidTrajectoryError, r"shape \(T, 3\)"),
        (np.zeros((4, 3, 1)), InvalidTrajectoryError, r"shape \(T, 3\)"),
        (
            np.where(np.arange(30).reshape(10, 3) == 4, np.nan, X),
            InvalidTrajectoryError,
            "NaN or inf",
        ),
        (
            np.where(np.arange(30).reshape(10, 3) == 4, np.inf, X),
            InvalidTrajectoryError,
            "NaN or inf",
        ),
    ],
)
def test_bad_positions_raise(positions: np.ndarray, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        Demonstration(positions=positions, frames=FRAMES)


def test_bad_per_point_arrays_raise() -> None:
    with pytest.raises(InvalidTrajectoryError, match=r"orientations .* shape"):
        Demonstration(positions=X, frames=FRAMES, orientations=np.ones((9, 4)))
    with pytest.raises(InvalidTrajectoryError, match="gripper must have shape"):
        Demonstration(positions=X, frames=FRAMES, gripper=np.zeros(3))
    with pytest.raises(InvalidTrajectoryError, match="non-decreasing"):
        Demonstration(positions=X, frames=FRAMES, time=np.arange(10)[::-1])
    with pytest.raises(InvalidDemonstrationError, match="at least 2 task frames"):
        Demonstration(positions=X, frames=FRAMES[:1])
    with pytest.raises(InvalidDemonstrationError, match=r"fwmg\.Frame"):
        Demonstration(positions=X, frames=[FRAMES[0], np.eye(4)])  # type: ignore[list-item]


def test_different_frame_counts_raise() -> None:
    a = Demonstration(positions=X, frames=FRAMES)
    b = Demonstration(positions=X, frames=[*FRAMES, Frame.identity()])
    assert check_same_frame_count([a, a]) == 2
    with pytest.raises(InvalidDemonstrationError, match="same number of frames"):
        check_same_frame_count([a, b])


def test_values_are_read_only_and_trajectory_becomes_a_demonstration() -> None:
    traj = Trajectory(positions=X, gripper=np.zeros(10))
    with pytest.raises(ValueError, match="read-only"):
        traj.positions[0, 0] = 1.0
    demo = traj.to_demonstration(FRAMES, metadata={"generated": True})
    assert isinstance(demo, Demonstration)
    np.testing.assert_array_equal(demo.positions, X)
    assert demo.metadata == {"generated": True} and demo.n_frames == 2
