"""The protocol's segments, split at the gripper events: reach-and-grasp (frames start,
source), transport-and-place (frames source, target) and the withdrawal after the release
(the target frame alone).

The paper's J_DTW is computed on the transport segment. Execution fits all three
(:data:`EXECUTION_SEGMENT_FRAMES`); the ``paper`` plan rules execute the first two and the
trial's fixed retreat, the ``shared`` ones all three (``experiments.plan_rules``).
"""

from __future__ import annotations

from collections.abc import Sequence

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


def segment_frames_for(n_frames: int) -> list[tuple[int, ...]]:
    """The paper's segments' frame indices for demos with ``n_frames`` frames:
    :data:`SEGMENT_FRAMES` for [start, source, target]; every further frame (a task's
    obstacle, frame index 3) is a frame of the transport segment, which it shapes:
    ``[(0, 1), (1, 2, 3)]``."""
    if n_frames <= 3:
        return list(SEGMENT_FRAMES)
    reach, transport = SEGMENT_FRAMES
    return [reach, (*transport, *range(3, n_frames))]


def execution_segment_frames_for(n_frames: int, withdrawal: bool = True) -> list[tuple[int, ...]]:
    """The execution segments' frame indices for demos with ``n_frames`` frames:
    :func:`segment_frames_for` and, with ``withdrawal``, the withdrawal (target, target), i.e.
    :data:`EXECUTION_SEGMENT_FRAMES` for 3 frames. Demos that never release the object (a
    pour, :func:`has_release`) have no withdrawal segment."""
    paper = segment_frames_for(n_frames)
    return [*paper, EXECUTION_SEGMENT_FRAMES[WITHDRAWAL]] if withdrawal else paper


def has_release(demo: Demonstration) -> bool:
    """The demo opens the gripper again after closing it (a pick-and-place, not a pour): it
    has a withdrawal segment."""
    return demo.gripper is not None and len(fwmg.gripper_events(demo.gripper)) >= 2


def demo_segment_frames(demos: Sequence[Demonstration]) -> list[tuple[int, ...]]:
    """:func:`execution_segment_frames_for` the demos (their frame count; a withdrawal when
    every one of them releases the object)."""
    return execution_segment_frames_for(demos[0].n_frames, all(has_release(d) for d in demos))


def segments(demo: Demonstration) -> list[Demonstration]:
    """The reach, transport and withdrawal segments of a demo (split at its gripper events;
    the first two are the paper's, whatever follows the release is the third; frames
    :func:`demo_segment_frames`: no withdrawal for a demo that never releases)."""
    return list(fwmg.split_at_gripper_events(demo, demo_segment_frames([demo])))


def transport_segment(demo: Demonstration) -> Demonstration:
    """The transport-and-place segment (frames source, target, and any further frames) of a
    demo."""
    return list(fwmg.split_at_gripper_events(demo, segment_frames_for(demo.n_frames)))[TRANSPORT]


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
