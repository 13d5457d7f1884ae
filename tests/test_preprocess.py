"""Preprocessing: the authors' 4 mm filter and arc-length resampling."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fwmg import (
    Demonstration,
    Frame,
    FwmgError,
    drop_close_points,
    progress_index,
    resample_arc_length,
)
from fwmg.quaternion import rotations_from_wxyz, rotations_to_wxyz

FRAMES = [Frame.identity(), Frame(np.eye(3), [1.0, 0.0, 0.0])]


def test_drops_points_within_4mm_of_the_last_kept_one() -> None:
    x = np.array([0.0, 0.001, 0.002, 0.0045, 0.006, 0.0085, 0.0089, 0.009])
    demo = Demonstration(positions=np.c_[x, np.zeros((8, 2))], frames=FRAMES, time=np.arange(8.0))
    kept = drop_close_points(demo)
    np.testing.assert_allclose(kept.positions[:, 0], [0.0, 0.0045, 0.0085, 0.009])
    np.testing.assert_allclose(kept.time, [0, 3, 5, 7])  # per-point arrays follow
    steps = np.linalg.norm(np.diff(kept.positions[:-1], axis=0), axis=1)
    assert np.all(steps >= 0.004)
    assert drop_close_points(demo, min_distance=0.0).positions.shape == (8, 3)


def test_keeps_gripper_events_and_endpoints() -> None:
    n = 50
    X = np.c_[np.linspace(0, 0.05, n), np.zeros((n, 2))]  # 1 mm steps
    gripper = np.r_[np.zeros(17), np.ones(33)]
    kept = drop_close_points(Demonstration(positions=X, frames=FRAMES, gripper=gripper))
    assert kept.gripper is not None
    assert np.any(np.all(kept.positions == X[17], axis=1))  # the close event survives
    assert kept.gripper[0] == 0 and kept.gripper[-1] == 1
    np.testing.assert_array_equal(kept.positions[[0, -1]], X[[0, -1]])


def test_resample_is_even_in_arc_length_and_keeps_the_path() -> None:
    t = np.linspace(0, 1, 40) ** 2  # uneven sampling of a straight line and a turn
    X = np.c_[t, t**2, np.zeros(40)]
    q = rotations_to_wxyz(Rotation.from_rotvec(np.c_[np.zeros(40), np.zeros(40), t]))
    gripper = (t > 0.5).astype(float)
    demo = Demonstration(positions=X, frames=FRAMES, orientations=q, gripper=gripper, time=t)
    out = resample_arc_length(demo, 200)
    steps = np.linalg.norm(np.diff(out.positions, axis=0), axis=1)
    assert steps.max() / steps.min() < 1.05
    np.testing.assert_allclose(progress_index(out.positions), np.linspace(0, 1, 200), atol=0.01)
    np.testing.assert_array_equal(out.positions[[0, -1]], X[[0, -1]])
    assert set(np.unique(out.gripper)) == {0.0, 1.0} and np.all(np.diff(out.gripper) >= 0)
    angles = rotations_from_wxyz(out.orientations).as_rotvec()[:, 2]
    assert np.all(np.diff(angles) >= -1e-12) and angles[-1] == pytest.approx(1.0)
    with pytest.raises(FwmgError, match="n_points"):
        resample_arc_length(demo, 1)
    with pytest.raises(FwmgError, match="min_distance"):
        drop_close_points(demo, min_distance=-1.0)
