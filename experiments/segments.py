"""The protocol's two segments: reach-and-grasp (frames start, source) and transport-and-place
(frames source, target), split at the gripper events.

The paper's J_DTW is computed on the transport segment; execution runs both.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

import fwmg
from fwmg import Demonstration, Trajectory
from fwmg.trajectory import gripper_closed

SEGMENT_FRAMES: list[tuple[int, int]] = [(0, 1), (1, 2)]
"""Frames of the segments: reach-and-grasp (start, source), transport-and-place (source, target)."""

TRANSPORT = 1
"""Index of the transport-and-place segment (the paper's J_DTW is computed on it)."""


def segments(demo: Demonstration) -> list[Demonstration]:
    """The reach and transport segments of a 3-frame demo (split at its gripper events)."""
    return list(fwmg.split_at_gripper_events(demo, SEGMENT_FRAMES))


def transport_segment(demo: Demonstration) -> Demonstration:
    """The transport-and-place segment (frames source, target) of a 3-frame demo."""
    return segments(demo)[TRANSPORT]


def segment_slices(gripper: NDArray[np.float64] | None, n: int) -> list[slice]:
    """Point ranges of the reach (gripper open before the first close) and transport parts."""
    if gripper is None:
        return [slice(0, 0), slice(0, n)]
    closed = np.flatnonzero(gripper_closed(gripper))
    first = int(closed[0]) if closed.size else n
    return [slice(0, first), slice(first, n)]


def transport_part(traj: Trajectory) -> NDArray[np.float64]:
    """Positions of the transport segment of a generated motion (from the grasp point on)."""
    return traj.positions[segment_slices(traj.gripper, len(traj))[TRANSPORT]]
