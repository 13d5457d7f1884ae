"""Frame-weighted transformation of a reference trajectory into a new situation (sect. 2.1).

With the demo's frames ``(A_j, b_j)`` and the new frames ``(Â_j, b̂_j)``, ``j = 1, 2``:

1. To frame 1: ``b2' = A1^T (b2 - b1)``, ``A2' = A1^T A2`` (same for the new frames) and
   ``x'_t = A1^T (x_t - b1)``.
2. Weighted translation: ``x~_t = x'_t + f2_t (b̂2' - b2')``.
3. Weighted rotation about the new frame 2: ``theta u = rotvec(Â2' A2'^T)``,
   ``T_t = exp(f2_t theta u)``, ``x^_t = T_t (x~_t - b̂2') + b̂2'``.
4. Back to the world: ``x̂_t = Â1 x^_t + b̂1``.

``f2 = 0`` moves the path rigidly with frame 1 and ``f2 = 1`` rigidly with frame 2.
Everything is vectorised over ``t``.

**K >= 2 frames** (beyond the paper; ``docs/multi_frame.md``). Frame 1 is the base: every
other frame ``k = 2..K`` has a relevance ``f_k`` (with ``f_1 = 1 - sum_{k>=2} f_k``) and its
own pair of steps 2-3 in frame-1 coordinates, the *partial motion*

    P_k(x'_t) = exp(f_k,t theta_k u_k) (x'_t + f_k,t (b̂k' - bk') - b̂k') + b̂k',

with ``theta_k u_k = rotvec(Âk' Ak'^T)``. The displacements of the partial motions add up:

    x^_t = x'_t + sum_{k>=2} (P_k(x'_t) - x'_t),     x̂_t = Â1 x^_t + b̂1.

``P_k`` is the identity where ``f_k = 0``, so where ``f_k = 1`` (all others 0) the path moves
rigidly with frame k; at ``K = 2`` the sum has the single term ``P_2``: the paper's steps,
computed by the same operations (bit for bit).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from fwmg.errors import InvalidDemonstrationError, InvalidTrajectoryError
from fwmg.frames import Frame
from fwmg.trajectory import _as_positions


class SituationChange(NamedTuple):
    """What steps 2-4 need from a pair (demo frames, new frames), all precomputed.

    Attributes:
        A1_demo: Demo frame-1 rotation ``A1``, (3, 3).
        b1_demo: Demo frame-1 origin ``b1``, (3,).
        A1_new: New frame-1 rotation ``Â1``, (3, 3).
        b1_new: New frame-1 origin ``b̂1``, (3,).
        translation: ``b̂2' - b2'`` in frame-1 coordinates, (3,).
        b2_new_local: ``b̂2'``, the new frame-2 origin in frame-1 coordinates, (3,).
        rotvec: ``theta u = rotvec(Â2' A2'^T)`` in frame-1 coordinates, (3,).
    """

    A1_demo: NDArray[np.float64]
    b1_demo: NDArray[np.float64]
    A1_new: NDArray[np.float64]
    b1_new: NDArray[np.float64]
    translation: NDArray[np.float64]
    b2_new_local: NDArray[np.float64]
    rotvec: NDArray[np.float64]


def _check_frames(frames: Sequence[Frame], what: str) -> None:
    if len(frames) < 2:
        raise InvalidDemonstrationError(
            f"{what} needs 2 frames (frame 1, frame 2), got {len(frames)}."
        )
    for i, f in enumerate(frames[:2]):
        if not isinstance(f, Frame):
            raise InvalidDemonstrationError(
                f"{what}[{i}] is {type(f).__name__}; frames must be fwmg.Frame objects."
            )


def situation_change(frames_demo: Sequence[Frame], frames_new: Sequence[Frame]) -> SituationChange:
    """Precompute the quantities of steps 1-4 for the first two frames of each situation.

    Args:
        frames_demo: The reference demo's frames ``[frame 1, frame 2, ...]``.
        frames_new: The new situation's frames, same convention.

    Returns:
        The :class:`SituationChange` of the pair.
    """
    _check_frames(frames_demo, "frames_demo")
    _check_frames(frames_new, "frames_new")
    # Plain matrix algebra: the frames are already validated rotations.
    A1, b1 = frames_demo[0].A, frames_demo[0].b
    A1_new, b1_new = frames_new[0].A, frames_new[0].b
    A2_local, b2_local = A1.T @ frames_demo[1].A, A1.T @ (frames_demo[1].b - b1)
    A2_new_local = A1_new.T @ frames_new[1].A
    b2_new_local = A1_new.T @ (frames_new[1].b - b1_new)
    rotvec = Rotation.from_matrix(A2_new_local @ A2_local.T).as_rotvec()
    return SituationChange(
        A1_demo=np.asarray(A1),
        b1_demo=np.asarray(b1),
        A1_new=np.asarray(A1_new),
        b1_new=np.asarray(b1_new),
        translation=np.asarray(b2_new_local - b2_local),
        b2_new_local=np.asarray(b2_new_local),
        rotvec=np.asarray(rotvec, dtype=np.float64),
    )


def situation_changes(
    frames_demo: Sequence[Frame], frames_new: Sequence[Frame]
) -> list[SituationChange]:
    """One :class:`SituationChange` per frame ``k = 2..K``: of the pair (frame 1, frame k).

    Args:
        frames_demo: The reference demo's ``K >= 2`` frames, frame 1 first.
        frames_new: The new situation's frames, same number and order.

    Returns:
        ``K - 1`` changes; the first is :func:`situation_change` of the first two frames.

    Raises:
        InvalidDemonstrationError: fewer than 2 frames, different numbers, or not ``Frame``.
    """
    _check_frames(frames_demo, "frames_demo")
    _check_frames(frames_new, "frames_new")
    if len(frames_demo) != len(frames_new):
        raise InvalidDemonstrationError(
            f"the demo has {len(frames_demo)} frames and the new situation {len(frames_new)}; "
            "they must have the same frames in the same order."
        )
    return [
        situation_change([frames_demo[0], frames_demo[k]], [frames_new[0], frames_new[k]])
        for k in range(1, len(frames_demo))
    ]


def weighted_rotations(change: SituationChange, f2_values: NDArray[np.float64]) -> Rotation:
    """The rotations ``T_t = exp(f2_t theta u)`` of step 3, a stack of ``len(f2_values)``."""
    return Rotation.from_rotvec(f2_values[:, None] * change.rotvec[None, :])


def _cross(u: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``u x v_t`` for one vector ``u`` (3,) and a stack ``V`` (T, 3)."""
    out = np.empty((V.shape[0], 3))  # filled column by column: np.stack costs more here
    out[:, 0] = u[1] * V[:, 2] - u[2] * V[:, 1]
    out[:, 1] = u[2] * V[:, 0] - u[0] * V[:, 2]
    out[:, 2] = u[0] * V[:, 1] - u[1] * V[:, 0]
    return out


RotationTerms = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None
"""``(u, cos(f_t theta), sin(f_t theta))`` ((3,), (T, 1), (T, 1)) of ``exp(f_t theta u)``;
None for a zero rotation. Computed once per frame and shared by the motion and its derivative."""


def _rotation_terms(rotvec: NDArray[np.float64], f2: NDArray[np.float64]) -> RotationTerms:
    theta = float(np.linalg.norm(rotvec))
    if theta < 1e-15:
        return None
    phi = f2 * theta
    return rotvec / theta, np.cos(phi)[:, None], np.sin(phi)[:, None]


def _rotate(terms: RotationTerms, n: int, V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``exp(f2_t rotvec) v_t`` by Rodrigues' formula, (T, 3); ``V`` (T, 3) or (3,).

    Same as ``weighted_rotations(change, f2).apply(V)`` to rounding, without scipy's
    per-call overhead (this is the fit's inner loop).
    """
    V = np.broadcast_to(V, (n, 3))
    if terms is None:
        return np.array(V)
    u, cos, sin = terms
    along = (V @ u)[:, None] * u[None, :]
    return np.asarray(V * cos + _cross(u, V) * sin + along * (1.0 - cos))


def _partial_motion(
    X_local: NDArray[np.float64], change: SituationChange, f: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], RotationTerms]:
    """``P_k(x'_t)`` (T, 3) in frame-1 coordinates, ``T_t (x~_t - b̂k')`` (T, 3) and ``T_t``'s
    terms."""
    x_tilde = X_local + f[:, None] * change.translation[None, :]  # (T, 3)
    terms = _rotation_terms(change.rotvec, f)
    rotated = _rotate(terms, f.shape[0], x_tilde - change.b2_new_local)  # T_t (x~ - b̂2')
    return rotated + change.b2_new_local, rotated, terms


def _partial_motion_derivative(
    change: SituationChange, terms: RotationTerms, rotated: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``d P_k(x'_t) / d f_k,t`` (T, 3) in frame-1 coordinates."""
    return _cross(change.rotvec, rotated) + _rotate(terms, rotated.shape[0], change.translation)


def transform_local(
    X_local: NDArray[np.float64],
    change: SituationChange,
    f2_values: NDArray[np.float64],
    with_jacobian: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Steps 2-4 for a path already expressed in the demo's frame 1 (no input checks).

    Args:
        X_local: ``x'_t``, (T, 3), the reference in its frame-1 coordinates.
        change: The precomputed :class:`SituationChange`.
        f2_values: ``f2_t``, (T,).
        with_jacobian: Also return ``d x̂_t / d f2_t``.

    Returns:
        ``x̂``, (T, 3) world positions, and, if asked, ``d x̂_t / d f2_t``, (T, 3):
        ``Â1 ([theta u]_x T_t (x~_t - b̂2') + T_t (b̂2' - b2'))``, using
        ``d/df exp(f theta u) = [theta u]_x exp(f theta u)``.
    """
    x_hat_local, rotated, terms = _partial_motion(X_local, change, f2_values)
    world = x_hat_local @ change.A1_new.T + change.b1_new
    if not with_jacobian:
        return world, None
    d_local = _partial_motion_derivative(change, terms, rotated)
    return world, d_local @ change.A1_new.T


def transform_local_frames(
    X_local: NDArray[np.float64],
    changes: Sequence[SituationChange],
    relevances: NDArray[np.float64],
    with_jacobian: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """The K-frame transform (module docstring) of a path in frame-1 coordinates.

    ``x̂_t = Â1 (x'_t + sum_{k>=2} (P_k(x'_t) - x'_t)) + b̂1``, summed starting from ``P_2`` so
    that ``K = 2`` performs exactly the operations of :func:`transform_local`.

    Args:
        X_local: ``x'_t``, (T, 3), the reference in its frame-1 coordinates.
        changes: The ``K - 1`` changes of :func:`situation_changes`.
        relevances: ``f_k,t`` of frames ``2..K``, (T, K - 1) (frame 1's is implied).
        with_jacobian: Also return ``d x̂_t / d f_k,t``.

    Returns:
        ``x̂``, (T, 3) world positions, and, if asked, the Jacobian (K - 1, T, 3): ``[k-2, t]``
        is ``Â1 d P_k(x'_t) / d f_k,t`` (each frame's partial motion depends only on its own
        relevance, so the Jacobian is block-diagonal in ``k``).
    """
    moved, rotated, terms = _partial_motion(X_local, changes[0], relevances[:, 0])
    partials = [(rotated, terms)]
    for j in range(1, len(changes)):
        moved_j, rotated_j, terms_j = _partial_motion(X_local, changes[j], relevances[:, j])
        moved = moved + (moved_j - X_local)
        partials.append((rotated_j, terms_j))
    A1_new = changes[0].A1_new
    world = moved @ A1_new.T + changes[0].b1_new
    if not with_jacobian:
        return world, None
    blocks = [
        _partial_motion_derivative(change, partials[j][1], partials[j][0]) @ A1_new.T
        for j, change in enumerate(changes)
    ]
    return world, blocks[0][None] if len(blocks) == 1 else np.stack(blocks)


def transform_trajectory(
    X: ArrayLike,
    frames_demo: Sequence[Frame],
    frames_new: Sequence[Frame],
    f2_values: ArrayLike,
) -> NDArray[np.float64]:
    """Transform a reference path into a new situation with frame-2 weights (steps 1-4).

    Args:
        X: Reference positions, (T, 3), world frame.
        frames_demo: The reference's frames ``[frame 1, frame 2, ...]`` (only the first two
            are used).
        frames_new: The new situation's frames, same order.
        f2_values: Relevance weight of frame 2 at every point, (T,), usually
            ``f2(progress_index(X))``. Values outside [0, 1] extrapolate.

    Returns:
        The transformed positions ``x̂``, (T, 3), world frame.

    Raises:
        InvalidTrajectoryError: bad shapes or non-finite values in ``X`` or ``f2_values``.
        InvalidDemonstrationError: fewer than 2 frames, or frames that are not ``Frame``.
    """
    positions = _as_positions(X, "reference positions X")
    f2 = np.asarray(f2_values, dtype=np.float64)
    if f2.shape != (positions.shape[0],):
        raise InvalidTrajectoryError(
            f"f2_values must have shape ({positions.shape[0]},) like X's points, got {f2.shape}."
        )
    if not np.all(np.isfinite(f2)):
        raise InvalidTrajectoryError("f2_values contain NaN or inf; they must be finite.")
    change = situation_change(frames_demo, frames_new)
    X_local = (positions - change.b1_demo) @ change.A1_demo
    world, _ = transform_local(X_local, change, f2)
    return world


def transform_trajectory_frames(
    X: ArrayLike,
    frames_demo: Sequence[Frame],
    frames_new: Sequence[Frame],
    relevances: ArrayLike,
) -> NDArray[np.float64]:
    """Transform a reference path into a new situation with K frames (module docstring).

    Args:
        X: Reference positions, (T, 3), world frame.
        frames_demo: The reference's ``K >= 2`` frames, frame 1 (the base) first.
        frames_new: The new situation's ``K`` frames, same order.
        relevances: ``f_k(d_t)`` of every frame, (T, K), rows a partition of unity (column 0,
            frame 1's, is implied by the others and not read). Values outside [0, 1]
            extrapolate.

    Returns:
        The transformed positions ``x̂``, (T, 3), world frame. With ``K = 2`` and
        ``relevances[:, 1] = f2`` it equals :func:`transform_trajectory`.

    Raises:
        InvalidTrajectoryError: bad shapes or non-finite values.
        InvalidDemonstrationError: fewer than 2 frames, different numbers, or not ``Frame``.
    """
    positions = _as_positions(X, "reference positions X")
    F = np.asarray(relevances, dtype=np.float64)
    K = len(frames_demo)
    if F.shape != (positions.shape[0], K):
        raise InvalidTrajectoryError(
            f"relevances must have shape ({positions.shape[0]}, {K}) (points, frames), "
            f"got {F.shape}."
        )
    if not np.all(np.isfinite(F)):
        raise InvalidTrajectoryError("relevances contain NaN or inf; they must be finite.")
    changes = situation_changes(frames_demo, frames_new)
    X_local = (positions - changes[0].b1_demo) @ changes[0].A1_demo
    world, _ = transform_local_frames(X_local, changes, np.ascontiguousarray(F[:, 1:]))
    return world
