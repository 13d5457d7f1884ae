"""Preprocessing of demonstrations before fitting.

* :func:`drop_close_points`: the authors' filter. Walking along the demo, a point is kept
  only if it lies at least ``min_distance`` (default 4 mm) from the previously kept point;
  the first and the last point are always kept, and so is every point where the gripper
  command changes (so segmentation at gripper events still finds them). This removes the
  standstill at the start and end of recorded motions, where the progress index would not
  advance.
* :func:`resample_arc_length` (optional): ``n_points`` points evenly spaced in arc length,
  positions linearly interpolated, orientations slerped, time linearly interpolated and the
  gripper command taken from the preceding original point (a step function stays a step).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from fwmg.errors import FwmgError
from fwmg.progress import progress_index
from fwmg.quaternion import rotations_from_wxyz, rotations_to_wxyz
from fwmg.trajectory import Demonstration

DEFAULT_MIN_DISTANCE = 0.004
"""Metres; the authors drop points closer than 4 mm to the previous kept one."""


def close_point_mask(
    positions: NDArray[np.float64],
    min_distance: float = DEFAULT_MIN_DISTANCE,
    gripper: NDArray[np.float64] | None = None,
) -> NDArray[np.bool_]:
    """Which points :func:`drop_close_points` keeps, (T,) bool."""
    if not np.isfinite(min_distance) or min_distance < 0:
        raise FwmgError(f"min_distance must be a finite distance >= 0 (m), got {min_distance!r}.")
    n = positions.shape[0]
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[n - 1] = True
    last = positions[0]
    last_gripper = None if gripper is None else gripper[0]
    for t in range(1, n - 1):
        gripper_changed = gripper is not None and gripper[t] != last_gripper
        if gripper_changed or np.linalg.norm(positions[t] - last) >= min_distance:
            keep[t] = True
            last = positions[t]
            if gripper is not None:
                last_gripper = gripper[t]
    return keep


def _select(demo: Demonstration, index: NDArray[np.intp]) -> Demonstration:
    def take(values: NDArray[np.float64] | None) -> NDArray[np.float64] | None:
        return None if values is None else values[index]

    return Demonstration(
        positions=demo.positions[index],
        frames=demo.frames,
        orientations=take(demo.orientations),
        gripper=take(demo.gripper),
        time=take(demo.time),
        metadata=demo.metadata,
    )


def drop_close_points(
    demo: Demonstration, min_distance: float = DEFAULT_MIN_DISTANCE
) -> Demonstration:
    """The demo without points closer than ``min_distance`` to the previous kept point.

    Args:
        demo: Any demonstration.
        min_distance: Metres (default 4 mm, the authors' value).

    Returns:
        A new Demonstration with the kept points of every per-point array.
    """
    keep = close_point_mask(demo.positions, min_distance, demo.gripper)
    return _select(demo, np.flatnonzero(keep))


def resample_arc_length(demo: Demonstration, n_points: int) -> Demonstration:
    """The demo resampled to ``n_points`` points evenly spaced in arc length.

    Raises:
        FwmgError: ``n_points < 2``.
    """
    if n_points < 2:
        raise FwmgError(f"n_points must be >= 2, got {n_points}.")
    d = progress_index(demo.positions)
    keep = np.concatenate([[True], np.diff(d) > 0])  # drop zero-length steps for interpolation
    d_k = d[keep]
    target = np.linspace(0.0, 1.0, n_points)
    positions = np.stack(
        [np.interp(target, d_k, demo.positions[keep, a]) for a in range(3)], axis=1
    )
    orientations = None
    if demo.orientations is not None:
        rotations = rotations_from_wxyz(demo.orientations[keep])
        segment = np.clip(np.searchsorted(d_k, target, side="right") - 1, 0, len(d_k) - 2)
        alpha = (target - d_k[segment]) / (d_k[segment + 1] - d_k[segment])
        delta = (rotations[segment].inv() * rotations[segment + 1]).as_rotvec()
        interpolated = rotations[segment] * Rotation.from_rotvec(alpha[:, None] * delta)
        orientations = rotations_to_wxyz(interpolated)
    time = None if demo.time is None else np.interp(target, d_k, demo.time[keep])
    gripper = None
    if demo.gripper is not None:
        previous = np.clip(np.searchsorted(d_k, target, side="right") - 1, 0, len(d_k) - 1)
        gripper = demo.gripper[keep][previous]
    return Demonstration(
        positions=positions,
        frames=demo.frames,
        orientations=orientations,
        gripper=gripper,
        time=time,
        metadata=demo.metadata,
    )
