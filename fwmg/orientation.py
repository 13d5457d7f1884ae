"""Orientations of generated trajectories (docs/design.md 2.7), unit quaternions in ``wxyz`` order.

Two ways to orient a generated path:

* ``"slerp"`` (the paper's): keep the reference's grasp orientation (its first orientation,
  expressed in frame 1 and mapped to the new frame 1) and slerp it, over the progress index,
  to the target-aligned orientation (the reference's final orientation expressed in frame 2,
  mapped to the new frame 2).
* ``"frame-weighted"``: apply the same rotations as the positions, ``R̂_t = Â1 T_t A1^T R_t``
  with ``T_t = exp(f2_t theta u)`` of step 3; ``f2 = 0`` keeps the orientations rigid with
  frame 1 and ``f2 = 1`` rigid with frame 2. With ``K`` frames, :func:`blended_orientations`.
* ``"learned"``: the same blend with relevances of its own, fitted on the demos' orientations
  (:class:`fwmg.LearnedOrientation`, :mod:`fwmg.orientation_fit`).

The slerp's schedule (the fraction of the turn done at each point) is the progress index in the
paper; :func:`authors_schedule` is the authors' released code's (hold, turn over 40-60 % of the
samples, hold), :func:`rotation_profile` a demo's own (the hand turns where the demonstrator's
did).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from fwmg.errors import FwmgError, InvalidTrajectoryError
from fwmg.frames import Frame
from fwmg.orientation_names import ORIENTATION_RULES as ORIENTATION_RULES  # re-exported
from fwmg.progress import progress_index
from fwmg.quaternion import continuous, wxyz_from_rotations
from fwmg.quaternion import quaternion_multiply as quaternion_multiply  # re-exported
from fwmg.quaternion import rotations_from_wxyz as rotations_from_wxyz  # re-exported
from fwmg.quaternion import rotations_to_wxyz as rotations_to_wxyz  # re-exported
from fwmg.reference import DEFAULT_ROTATION_WEIGHT, situation_distance
from fwmg.trajectory import MIN_PATH_LENGTH, Demonstration
from fwmg.transform import situation_change, situation_changes, weighted_rotations

if TYPE_CHECKING:
    from fwmg.orientation_fit import LearnedOrientation

OrientationMode = Literal["slerp", "frame-weighted", "learned"]
ORIENTATION_MODES: tuple[str, ...] = ("slerp", "frame-weighted", "learned")


def slerp_orientations(
    reference_orientations: ArrayLike,
    frames_demo: Sequence[Frame],
    frames_new: Sequence[Frame],
    progress: ArrayLike,
) -> NDArray[np.float64]:
    """The paper's orientation: slerp from the mapped grasp to the target-aligned orientation.

    Args:
        reference_orientations: The reference's orientations (T_ref, 4) ``wxyz``; only the
            first and the last are used.
        frames_demo: The reference's frames ``[frame 1, frame 2, ...]``.
        frames_new: The new situation's frames.
        progress: Progress values (T,) in [0, 1] at which to evaluate the slerp.

    Returns:
        Orientations (T, 4) ``wxyz``: ``Â1 A1^T R_0`` at ``d = 0`` and ``Â2 A2^T R_end`` at
        ``d = 1``.
    """
    q = np.asarray(reference_orientations, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 4 or q.shape[0] < 1:
        raise InvalidTrajectoryError(
            f"reference_orientations must have shape (T, 4) (wxyz), got {q.shape}."
        )
    d = np.asarray(progress, dtype=np.float64)
    if d.ndim != 1 or np.any(d < -1e-12) or np.any(d > 1 + 1e-12) or not np.all(np.isfinite(d)):
        raise InvalidTrajectoryError("progress must be a 1-D array of values in [0, 1].")
    q_ends = q[[0, -1]] / np.linalg.norm(q[[0, -1]], axis=1, keepdims=True)
    maps = np.stack([frames_new[0].A @ frames_demo[0].A.T, frames_new[1].A @ frames_demo[1].A.T])
    keys = quaternion_multiply(
        wxyz_from_rotations(Rotation.from_matrix(maps)), q_ends
    )  # Â1 A1^T R_0, Â2 A2^T R_end
    # scipy's Slerp formula, R_0 exp(d rotvec(R_0^-1 R_1)), in plain numpy: building a Slerp
    # object (or composing stacks with scipy) costs more than the whole position transform.
    relative = quaternion_multiply(keys[0] * np.array([1.0, -1.0, -1.0, -1.0]), keys[1])
    if relative[0] < 0:  # the shorter way round
        relative = -relative
    half_angle = np.arctan2(np.linalg.norm(relative[1:]), relative[0])
    axis_norm = np.linalg.norm(relative[1:])
    axis = relative[1:] / axis_norm if axis_norm > 0 else np.zeros(3)
    half = np.clip(d, 0.0, 1.0) * half_angle
    steps = np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * axis], axis=1)
    return continuous(quaternion_multiply(keys[0], steps))


def frame_weighted_orientations(
    orientations: ArrayLike,
    frames_demo: Sequence[Frame],
    frames_new: Sequence[Frame],
    f2_values: ArrayLike,
) -> NDArray[np.float64]:
    """Orientations moved like the positions: ``R̂_t = Â1 exp(f2_t theta u) A1^T R_t``.

    Args:
        orientations: The reference's orientations (T, 4) ``wxyz``.
        frames_demo: The reference's frames.
        frames_new: The new situation's frames.
        f2_values: Relevance of frame 2 at each point (T,).

    Returns:
        Orientations (T, 4) ``wxyz``.
    """
    q = np.asarray(orientations, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InvalidTrajectoryError(f"orientations must have shape (T, 4) (wxyz), got {q.shape}.")
    f2 = np.asarray(f2_values, dtype=np.float64)
    if f2.shape != (q.shape[0],):
        raise InvalidTrajectoryError(
            f"f2_values must have shape ({q.shape[0]},) like the orientations, got {f2.shape}."
        )
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    change = situation_change(frames_demo, frames_new)
    T = wxyz_from_rotations(weighted_rotations(change, f2))  # (T, 4)
    frame_rotations = wxyz_from_rotations(
        Rotation.from_matrix(np.stack([change.A1_new, change.A1_demo.T]))
    )
    moved = quaternion_multiply(T, quaternion_multiply(frame_rotations[1], q))
    return continuous(quaternion_multiply(frame_rotations[0], moved))


def blend_rotvecs(frames_demo: Sequence[Frame], frames_new: Sequence[Frame]) -> NDArray[np.float64]:
    """``theta_k u_k = rotvec(Âk' Ak'^T)`` of every frame ``k >= 2``, (K - 1, 3), frame-1 axes."""
    return np.stack([c.rotvec for c in situation_changes(frames_demo, frames_new)])


def blended_orientations(
    orientations: ArrayLike,
    frames_demo: Sequence[Frame],
    frames_new: Sequence[Frame],
    relevances: ArrayLike,
) -> NDArray[np.float64]:
    """Each frame's rigid prediction of the orientations, blended geodesically around frame 1's.

    ``R̂_t = Â1 exp(sum_{k>=2} g_k,t theta_k u_k) A1^T R_t`` with ``theta_k u_k`` of
    :func:`blend_rotvecs`: frame k's rigid prediction ``Âk Ak^T R_t`` is
    ``Â1 exp(theta_k u_k) A1^T R_t``, so the blend interpolates in the tangent space at frame
    1's prediction. Where ``g_k = 1`` (others 0) it is frame k's prediction exactly; with two
    frames it is the geodesic (slerp) between frame 1's and frame 2's predictions, i.e.
    :func:`frame_weighted_orientations` with ``f2 = g_2``.

    Args:
        orientations: The reference's orientations (T, 4) ``wxyz``.
        frames_demo: The reference's ``K`` frames.
        frames_new: The new situation's ``K`` frames.
        relevances: ``g_k,t`` of every frame, (T, K) (column 0, frame 1's, is implied).

    Returns:
        Orientations (T, 4) ``wxyz``, signs continuous.
    """
    q = np.asarray(orientations, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InvalidTrajectoryError(f"orientations must have shape (T, 4) (wxyz), got {q.shape}.")
    G = np.asarray(relevances, dtype=np.float64)
    if G.shape != (q.shape[0], len(frames_demo)):
        raise InvalidTrajectoryError(
            f"relevances must have shape ({q.shape[0]}, {len(frames_demo)}), got {G.shape}."
        )
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    omega = G[:, 1:] @ blend_rotvecs(frames_demo, frames_new)  # (T, 3)
    T = wxyz_from_rotations(Rotation.from_rotvec(omega))
    frame_rotations = wxyz_from_rotations(
        Rotation.from_matrix(np.stack([frames_new[0].A, frames_demo[0].A.T]))
    )
    moved = quaternion_multiply(T, quaternion_multiply(frame_rotations[1], q))
    return continuous(quaternion_multiply(frame_rotations[0], moved))


AUTHORS_TURN = (0.4, 0.6)
"""Fractions of the samples between which the authors' code slerps (holding before and after)."""


def authors_schedule(n: int, turn: tuple[float, float] = AUTHORS_TURN) -> NDArray[np.float64]:
    """The authors' slerp schedule (n,): 0 over the first ``turn[0]`` of the samples, linear
    to 1 at ``turn[1]`` of them, then 1 (by sample index ``i / (n - 1)``, not by progress)."""
    if n < 1:
        raise FwmgError(f"authors_schedule needs n >= 1 samples, got {n}.")
    lo, hi = turn
    if not 0.0 <= lo < hi <= 1.0:
        raise FwmgError(f"turn must satisfy 0 <= start < end <= 1, got {turn!r}.")
    u = np.linspace(0.0, 1.0, n) if n > 1 else np.ones(1)
    return np.clip((u - lo) / (hi - lo), 0.0, 1.0)


def rotation_profile(orientations: ArrayLike) -> NDArray[np.float64]:
    """Fraction (T,) of its total rotation a demo has turned at each point, in [0, 1].

    ``angle(R_0^T R_t) / angle(R_0^T R_end)``, made non-decreasing; a demo that does not turn
    (under 1 mrad) gives zeros.
    """
    R = rotations_from_wxyz(orientations)
    rel = (R[0].inv() * R).magnitude()
    total = float((R[0].inv() * R[len(R) - 1]).magnitude())
    if total < 1e-3:
        return np.zeros(len(R))
    return np.clip(np.maximum.accumulate(rel / total), 0.0, 1.0)


def check_orientation_mode(mode: str | None) -> None:
    """Raise unless ``mode`` is None or one of :data:`ORIENTATION_MODES`."""
    if mode is not None and mode not in ORIENTATION_MODES:
        raise FwmgError(
            f"unknown orientation mode {mode!r}; valid: {', '.join(ORIENTATION_MODES)} or None."
        )


SegmentOrientations = Callable[
    [Demonstration, Sequence[Frame], NDArray[np.float64], "LearnedOrientation | None"],
    NDArray[np.float64],
]
"""``(reference, frames, positions, learned) -> orientations (T, 4) wxyz`` of one segment."""


@dataclass(frozen=True)
class OrientationRule:
    """How a generated segment gets its orientations (:func:`orientation_rule`).

    Attributes:
        name: the rule's name (one of :data:`ORIENTATION_RULES`).
        segment: the segment's orientations from its reference segment demo (with
            orientations), the segment's two frames and its generated positions (T, 3);
            ``learned`` is the segment's fitted ``LearnedOrientation`` (rule ``learned`` only).
        keeps_method: keep the orientations the method generated; ``segment`` only where it
            generated none.
    """

    name: str
    segment: SegmentOrientations
    keeps_method: bool = False


def _progress(positions: NDArray[np.float64]) -> NDArray[np.float64]:
    return progress_index(positions) if len(positions) > 1 else np.zeros(len(positions))


def _slerp_rule(
    ref: Demonstration,
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    learned: LearnedOrientation | None = None,
) -> NDArray[np.float64]:
    assert ref.orientations is not None
    return slerp_orientations(
        ref.orientations, list(ref.frames), list(frames), _progress(positions)
    )


def _paced_slerp_rule(
    ref: Demonstration,
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    learned: LearnedOrientation | None = None,
) -> NDArray[np.float64]:
    assert ref.orientations is not None
    d = _progress(positions)
    profile = rotation_profile(ref.orientations)
    if profile[-1] > 0:
        d = np.interp(d, progress_index(ref.positions), profile)
    return slerp_orientations(ref.orientations, list(ref.frames), list(frames), d)


def _authors_rule(
    ref: Demonstration,
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    learned: LearnedOrientation | None = None,
) -> NDArray[np.float64]:
    assert ref.orientations is not None
    d = authors_schedule(len(positions))
    return slerp_orientations(ref.orientations, list(ref.frames), list(frames), d)


def _learned_rule(
    ref: Demonstration,
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    learned: LearnedOrientation | None = None,
) -> NDArray[np.float64]:
    assert ref.orientations is not None
    if learned is None:
        raise FwmgError("the orientation rule 'learned' needs the segment's LearnedOrientation.")
    return np.asarray(learned.orientations(ref, list(frames), _progress(positions)))


_RULES = {
    rule.name: rule
    for rule in (
        OrientationRule("paced-slerp", _paced_slerp_rule),
        OrientationRule("slerp", _slerp_rule),
        OrientationRule("authors", _authors_rule),
        OrientationRule("method", _slerp_rule, keeps_method=True),
        OrientationRule("learned", _learned_rule),
    )
}


def orientation_rule(name: str) -> OrientationRule:
    """The orientation rule called ``name`` (one of :data:`ORIENTATION_RULES`).

    Raises:
        FwmgError: an unknown name (the message lists the valid ones).
    """
    if name not in _RULES:
        raise FwmgError(
            f"unknown orientation rule {name!r}; valid rules: {', '.join(ORIENTATION_RULES)}."
        )
    return _RULES[name]


def nearest_demo_slerp(
    demos: Sequence[Demonstration],
    frames: Sequence[Frame],
    positions: NDArray[np.float64],
    s: NDArray[np.float64],
) -> NDArray[np.float64] | None:
    """The paper's orientation rule for a method that generates positions only: the grasp
    orientation of the demo nearest to the new situation ``frames``
    (:func:`fwmg.reference.situation_distance`), slerped over the generated path's progress
    index (``s`` where the path is shorter than ``MIN_PATH_LENGTH``), (N, 4) ``wxyz``; None when
    a demo has no orientations."""
    if any(d.orientations is None for d in demos):
        return None
    frames = list(frames)
    reference = min(
        demos, key=lambda d: situation_distance(d.frames, frames, DEFAULT_ROTATION_WEIGHT)
    )
    length = float(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())
    progress = progress_index(positions) if length > MIN_PATH_LENGTH else s
    assert reference.orientations is not None
    return slerp_orientations(reference.orientations, reference.frames, frames, progress)
