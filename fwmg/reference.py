"""Situations and the reference demonstration: checking a situation's frames, the distance
between two situations (frame-k poses seen from frame 1) and the rules that choose which
training demo a method transforms (:data:`REFERENCE_RULES`).

The frame-weighted generator (:mod:`fwmg.generator`) picks its reference with these; the
TP-GMM and DMP baselines use the same distance.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from fwmg.errors import FwmgError, InvalidDemonstrationError
from fwmg.frames import Frame

DEFAULT_ROTATION_WEIGHT = 0.1
"""Metres per radian when comparing frame-2 poses for reference selection (10 deg ~ 1.7 cm)."""

REFERENCE_RULES = ("nearest", "first")
"""Named rules choosing the reference demo (an int index is a rule too): ``nearest``, the
training demo whose situation is nearest (:func:`situation_distance`); ``first``, demo 0 (what
the authors' released code does)."""

ReferenceRule = str | int


def check_reference_rule(rule: object, n_demos: int | None = None) -> ReferenceRule:
    """``rule`` if it is a name of :data:`REFERENCE_RULES` or a demo index (< ``n_demos``).

    Raises:
        FwmgError: anything else (the message lists the valid rules).
    """
    if isinstance(rule, str) and rule in REFERENCE_RULES:
        return rule
    if isinstance(rule, (int, np.integer)) and not isinstance(rule, bool) and rule >= 0:
        if n_demos is None or rule < n_demos:
            return int(rule)
    valid = ", ".join(REFERENCE_RULES)
    upto = "" if n_demos is None else f" below {n_demos}"
    raise FwmgError(f"unknown reference rule {rule!r}; valid: {valid} or a demo index{upto}.")


def check_frames(frames: Sequence[Frame], n_frames: int = 2) -> list[Frame]:
    """Return ``frames`` as a list after checking it holds ``n_frames`` ``Frame`` objects."""
    frames = list(frames)
    if len(frames) != n_frames:
        names = ", ".join(f"frame {k + 1}" for k in range(n_frames))
        raise InvalidDemonstrationError(
            f"a situation for this model needs {n_frames} frames [{names}], got {len(frames)}."
        )
    for i, frame in enumerate(frames):
        if not isinstance(frame, Frame):
            raise InvalidDemonstrationError(
                f"frames[{i}] is {type(frame).__name__}; frames must be fwmg.Frame objects."
            )
    return frames


def situation_distance(
    frames_a: Sequence[Frame], frames_b: Sequence[Frame], rotation_weight: float
) -> float:
    """Distance between two situations: their frame-k poses seen from frame 1, k >= 2.

    ``sum_k |bk'_a - bk'_b| + rotation_weight * angle(Ak'_a^T Ak'_b)`` with
    ``X' = frame 1^-1 X`` (metres + metres-per-radian times radians); with two frames, frame
    2's term alone. Frame 1's own pose does not matter: the method is exactly equivariant to it.
    """
    return sum(
        pose_distance(A_a, b_a, A_b, b_b, rotation_weight)
        for (A_a, b_a), (A_b, b_b) in zip(frames_in_frame1(frames_a), frames_in_frame1(frames_b))
    )


Pose = tuple[NDArray[np.float64], NDArray[np.float64]]


def frames_in_frame1(frames: Sequence[Frame]) -> list[Pose]:
    """``(Ak', bk')`` of every frame ``k >= 2`` in frame-1 coordinates."""
    A1, b1 = frames[0].A, frames[0].b
    return [(A1.T @ f.A, A1.T @ (f.b - b1)) for f in frames[1:]]


def pose_distance(
    A_a: NDArray[np.float64],
    b_a: NDArray[np.float64],
    A_b: NDArray[np.float64],
    b_b: NDArray[np.float64],
    rotation_weight: float,
) -> float:
    cos_angle = 0.5 * (float(np.trace(A_a.T @ A_b)) - 1.0)
    angle = float(np.arccos(np.clip(cos_angle, -1.0, 1.0)))
    return float(np.linalg.norm(b_a - b_b)) + rotation_weight * angle


def reference_distances(
    demo_frames: Sequence[list[Pose]], new_frames: list[Pose], rotation_weight: float
) -> NDArray[np.float64]:
    """Distance (M,) from a new situation to each training demo's, both as the poses of their
    frames in frame 1 (:func:`frames_in_frame1`): the sum over frames of :func:`pose_distance`."""
    return np.array(
        [
            sum(
                pose_distance(A, b, A_new, b_new, rotation_weight)
                for (A, b), (A_new, b_new) in zip(local, new_frames)
            )
            for local in demo_frames
        ]
    )


def reference_order(distances: NDArray[np.float64], rule: object) -> list[int]:
    """Every demo index, the reference ``rule``'s choice first (``nearest``: the smallest of
    ``distances``, ties to the lowest index; ``first``: 0; an index: itself), then the others
    nearest first."""
    order = [int(i) for i in np.argsort(distances, kind="stable")]
    checked = check_reference_rule(rule, len(distances))
    preferred = order[0] if checked == "nearest" else 0 if checked == "first" else int(checked)
    return [preferred, *(i for i in order if i != preferred)]


def check_reference_index(reference: object, n_demos: int) -> int:
    """``reference`` as a demo index in ``0..n_demos - 1``; :class:`fwmg.FwmgError` otherwise."""
    n = n_demos
    if isinstance(reference, bool) or not isinstance(reference, (int, np.integer)):
        raise FwmgError(f"reference must be None or a demo index in 0..{n - 1}, got {reference!r}.")
    if not 0 <= int(reference) < n:
        raise FwmgError(f"reference {reference} is out of range; valid demo indices: 0..{n - 1}.")
    return int(reference)
