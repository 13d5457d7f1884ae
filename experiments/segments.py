"""The protocol's segments, split at the gripper events: reach-and-grasp (frames start,
source), transport-and-place (frames source, target) and the withdrawal after the release
(the target frame alone).

The paper's J_DTW is computed on the transport segment. Execution fits all three
(:data:`EXECUTION_SEGMENT_FRAMES`); the ``paper`` plan rules execute the first two and the
trial's fixed retreat, the ``shared`` ones all three (``experiments.plan_rules``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

import fwmg
from fwmg import Demonstration, Trajectory
from fwmg.trajectory import gripper_closed

SEGMENT_FRAMES: list[tuple[int, int]] = [(0, 1), (1, 2)]
"""Frames of the paper's segments: reach-and-grasp (start, source), transport-and-place
(source, target)."""

EXECUTION_SEGMENT_FRAMES: list[tuple[int, int]] = [*SEGMENT_FRAMES, (2, 2)]
"""Frames of the segments fitted for execution: the paper's two and the withdrawal (target,
target), the demos' motion after the release."""

TRANSPORT = 1
"""Index of the transport-and-place segment (the paper's J_DTW is computed on it)."""

WITHDRAWAL = 2
"""Index of the withdrawal segment in :data:`EXECUTION_SEGMENT_FRAMES`."""


def segments(demo: Demonstration) -> list[Demonstration]:
    """The reach, transport and withdrawal segments of a 3-frame demo (split at its gripper
    events; the first two are the paper's, whatever follows the release is the third)."""
    return list(fwmg.split_at_gripper_events(demo, EXECUTION_SEGMENT_FRAMES))


def transport_segment(demo: Demonstration) -> Demonstration:
    """The transport-and-place segment (frames source, target) of a 3-frame demo."""
    return list(fwmg.split_at_gripper_events(demo, SEGMENT_FRAMES))[TRANSPORT]


def segment_slices(gripper: NDArray[np.float64] | None, n: int, count: int = 2) -> list[slice]:
    """Point ranges of the segments of a generated motion, by its gripper command.

    ``count`` 2: reach (open before the first close) and transport (from the first close to
    the end). ``count`` 3: reach, transport from the first close up to and including the
    release point (the first open point after it), withdrawal from the release point on (the
    two share it: the withdrawal's value is the one kept).
    """
    if gripper is None:
        return [slice(0, 0), slice(0, n)] + [slice(n, n)] * (count - 2)
    closed = gripper_closed(gripper)
    where = np.flatnonzero(closed)
    first = int(where[0]) if where.size else n
    if count == 2:
        return [slice(0, first), slice(first, n)]
    reopened = np.flatnonzero(~closed[first:])
    release = first + int(reopened[0]) if reopened.size else n
    return [slice(0, first), slice(first, min(release + 1, n)), slice(min(release, n), n)]


def transport_part(traj: Trajectory, withdrawal: bool = False) -> NDArray[np.float64]:
    """Positions of the transport segment of a generated motion: from the grasp point on, or
    with ``withdrawal`` (a plan that has one) up to the release point."""
    count = 3 if withdrawal else 2
    return traj.positions[segment_slices(traj.gripper, len(traj), count)[TRANSPORT]]
