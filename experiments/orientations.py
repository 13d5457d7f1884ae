"""Orientations of a generated motion, by the plan's orientation rule
(:data:`~experiments.plan_options.ORIENTATION_RULES`), per segment from one reference demo.

Methods that give positions only get their orientations here; the rule ``method`` keeps what
the method generated.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fwmg
from experiments.plan_options import DEFAULT_ORIENTATION, ORIENTATION_RULES
from experiments.segments import SEGMENT_FRAMES, TRANSPORT, segment_slices, segments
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


def segment_orientations(
    ref: Demonstration,
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    rule: str,
    learned: Any = None,
) -> NDArray[np.float64]:
    """Orientations (T, 4) wxyz for a generated segment from its reference segment demo.

    Every rule slerps from ``Â1 A1^T R_0`` to ``Â2 A2^T R_end`` (``fwmg.slerp_orientations``);
    they differ in the schedule: ``slerp`` at the generated path's progress index ``d``,
    ``paced-slerp`` at ``alpha(d)``, the reference's rotation profile at the same progress (the
    hand turns when, along the path, the demonstrator turned, e.g. not during a straight
    insertion), ``authors`` by sample index (``fwmg.authors_schedule``: hold, turn over 40-60 %
    of the samples, hold). ``learned`` (the segment's ``fwmg.LearnedOrientation``, required for
    that rule) blends the frames' rigid predictions of the reference's orientation at the same
    progress ``d`` with its fitted relevances.
    """
    from fwmg.orientation import authors_schedule, rotation_profile

    assert ref.orientations is not None
    d = fwmg.progress_index(positions) if len(positions) > 1 else np.zeros(len(positions))
    if rule == "learned":
        return np.asarray(learned.orientations(ref, list(frames), d))
    if rule == "paced-slerp":
        profile = rotation_profile(ref.orientations)
        if profile[-1] > 0:
            d = np.interp(d, fwmg.progress_index(ref.positions), profile)
    elif rule == "authors":
        d = authors_schedule(len(positions))
    return fwmg.slerp_orientations(ref.orientations, list(ref.frames), list(frames), d)


def with_orientations(
    traj: Trajectory,
    frames: Sequence[Frame],
    demos: Sequence[Demonstration],
    rule: str = DEFAULT_ORIENTATION,
    reference: int | None = None,
    learned: Sequence[Any] | None = None,
) -> Trajectory:
    """``traj`` with orientations by ``rule`` (:data:`ORIENTATION_RULES`), per segment from one
    reference demo: ``reference``, or by default the training demo nearest to the new
    situation in the transport frames (:func:`orientation_reference_order`).

    Args:
        traj: a full generated motion (both segments, gripper set).
        frames: the situation's [start, source, target] frames.
        demos: the 3-frame training demos (with orientations).
        rule: ``paced-slerp``, ``slerp`` or ``method``.
        reference: index of the demo to take the orientations from (the transport segment's
            reference), or None.
        learned: one ``fwmg.LearnedOrientation`` per segment (rule ``learned`` only).
    """
    if rule not in ORIENTATION_RULES:
        raise ValueError(
            f"unknown orientation rule {rule!r}; valid rules: {', '.join(ORIENTATION_RULES)}."
        )
    if rule == "method" and traj.orientations is not None:
        return traj
    n = len(traj)
    Q = np.zeros((n, 4))
    split = [segments(d) for d in demos]
    # One reference for both segments: the grasp orientation relative to a symmetric container
    # differs between demos, so mixing references would make the hand turn at the grasp.
    a, b = SEGMENT_FRAMES[TRANSPORT]
    ref = reference
    if ref is None:
        ref = orientation_reference_order([s[TRANSPORT] for s in split], [frames[a], frames[b]])[0]
    for k, part in enumerate(segment_slices(traj.gripper, n)):
        if part.stop - part.start == 0:
            continue
        a, b = SEGMENT_FRAMES[k]
        Q[part] = segment_orientations(
            split[ref][k],
            [frames[a], frames[b]],
            traj.positions[part],
            rule,
            None if learned is None else learned[k],
        )
    return Trajectory(
        positions=traj.positions,
        orientations=Q,
        gripper=traj.gripper,
        time=traj.time,
        progress=traj.progress,
    )
