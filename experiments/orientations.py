"""Orientations of a generated motion: which reference demo each segment's orientation rule
(``fwmg.orientation_rule``, :data:`fwmg.ORIENTATION_RULES`) takes them from.

Methods that give positions only get their orientations here; the rule ``method`` keeps what
the method generated.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fwmg
from experiments.plan_options import DEFAULT_ORIENTATION
from experiments.segments import (
    EXECUTION_SEGMENT_FRAMES,
    TRANSPORT,
    execution_segment_frames_for,
    segment_slices,
)
from fwmg import Demonstration, Frame, Trajectory


def orientation_reference_order(
    demos: Sequence[Demonstration], frames: Sequence[Frame]
) -> list[int]:
    """Demo indices by how near their frame 2, seen from their frame 1, is to the new
    situation's (nearest first, ties by index). ``frames`` and each demo's frames are the two
    frames of one segment."""

    def rel(fs: Sequence[Frame]) -> NDArray[np.float64]:
        return fs[0].A.T @ (fs[1].b - fs[0].b)

    target = rel(frames)
    distances = [float(np.linalg.norm(rel(d.frames) - target)) for d in demos]
    return [int(i) for i in np.argsort(distances, kind="stable")]


def held_after(demo: Demonstration, time: float | None) -> Demonstration:
    """``demo`` with its orientation at ``time`` (its first point at or after it) kept to the
    end: an insertion's orientation from the object's entry into the target (the shared plan
    rules, ``envs.registry.TaskSpec.place_holds_orientation``). Unchanged without a time, time
    stamps or orientations, or when ``time`` is after its last point."""
    if time is None or demo.time is None or demo.orientations is None:
        return demo
    k = int(np.searchsorted(demo.time, time, side="left"))
    if k >= len(demo):
        return demo
    held = np.array(demo.orientations, dtype=np.float64)
    held[k:] = held[k]
    return dataclasses.replace(demo, orientations=held)


def with_orientations(
    traj: Trajectory,
    frames: Sequence[Frame],
    demo_segments: Sequence[Sequence[Demonstration]],
    rule: str = DEFAULT_ORIENTATION,
    reference: int | None = None,
    learned: Sequence[Any] | None = None,
    withdrawal: bool = False,
) -> Trajectory:
    """``traj`` with orientations by ``rule`` (:data:`fwmg.ORIENTATION_RULES`), per segment from one
    reference demo: ``reference``, or by default the training demo nearest to the new
    situation in the transport frames (:func:`orientation_reference_order`).

    Args:
        traj: a full generated motion (both segments, gripper set).
        frames: the situation's [start, source, target] frames.
        demo_segments: the segments (reach, transport) of each 3-frame training demo (with
            orientations), e.g. ``FittedMotion.demo_segments()``.
        rule: one of :data:`fwmg.ORIENTATION_RULES`.
        reference: index of the demo to take the orientations from (the transport segment's
            reference), or None.
        learned: one ``fwmg.LearnedOrientation`` per paper segment (rule ``learned`` only;
            the withdrawal, in one frame, gets the ``slerp`` rule's).
        withdrawal: ``traj`` goes on after the release with a withdrawal segment (frames
            target, target), oriented from the same reference's.
    """
    orient = fwmg.orientation_rule(rule)
    if orient.keeps_method and traj.orientations is not None:
        return traj
    n = len(traj)
    Q = np.zeros((n, 4))
    split = demo_segments
    # One reference for both segments: the grasp orientation relative to a symmetric container
    # differs between demos, so mixing references would make the hand turn at the grasp.
    a, b = EXECUTION_SEGMENT_FRAMES[TRANSPORT]
    ref = reference
    if ref is None:
        ref = orientation_reference_order([s[TRANSPORT] for s in split], [frames[a], frames[b]])[0]
    for k, part in enumerate(segment_slices(traj.gripper, n, 3 if withdrawal else 2)):
        if part.stop - part.start == 0:
            continue
        indices = execution_segment_frames_for(len(frames))[k]
        fitted = None if learned is None or k >= len(learned) else learned[k]
        segment = orient.segment
        if orient.name == "learned" and fitted is None:
            segment = fwmg.orientation_rule("slerp").segment
        Q[part] = segment(split[ref][k], [frames[i] for i in indices], traj.positions[part], fitted)
    return Trajectory(
        positions=traj.positions,
        orientations=Q,
        gripper=traj.gripper,
        time=traj.time,
        progress=traj.progress,
    )
