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


def segment_frames_for(n_frames: int) -> list[tuple[int, ...]]:
    """The segments' frame indices for demos with ``n_frames`` frames: :data:`SEGMENT_FRAMES`
    for [start, source, target]; every further frame (a task's obstacle, frame index 3) is a
    frame of the transport segment, which it shapes: ``[(0, 1), (1, 2, 3)]``."""
    if n_frames <= 3:
        return list(SEGMENT_FRAMES)
    reach, transport = SEGMENT_FRAMES
    return [reach, (*transport, *range(3, n_frames))]


def segments(demo: Demonstration) -> list[Demonstration]:
    """The reach and transport segments of a demo (split at its gripper events; frames
    :func:`segment_frames_for` its frame count)."""
    return list(fwmg.split_at_gripper_events(demo, segment_frames_for(demo.n_frames)))


def transport_segment(demo: Demonstration) -> Demonstration:
    """The transport-and-place segment (frames source, target, and any further frames) of a
    demo."""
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
