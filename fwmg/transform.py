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


def weighted_rotations(change: SituationChange, f2_values: NDArray[np.float64]) -> Rotation:
    """The rotations ``T_t = exp(f2_t theta u)`` of step 3, a stack of ``len(f2_values)``."""
    return Rotation.from_rotvec(f2_values[:, None] * change.rotvec[None, :])


def _cross(u: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``u x v_t`` for one vector ``u`` (3,) and a stack ``V`` (T, 3)."""
    return np.stack(
        [
            u[1] * V[:, 2] - u[2] * V[:, 1],
            u[2] * V[:, 0] - u[0] * V[:, 2],
            u[0] * V[:, 1] - u[1] * V[:, 0],
        ],
        axis=1,
    )


def _rotate(
    rotvec: NDArray[np.float64], f2: NDArray[np.float64], V: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``exp(f2_t rotvec) v_t`` by Rodrigues' formula, (T, 3); ``V`` (T, 3) or (3,).

    Same as ``weighted_rotations(change, f2).apply(V)`` to rounding, without scipy's
    per-call overhead (this is the fit's inner loop).
    """
    theta = float(np.linalg.norm(rotvec))
    V = np.broadcast_to(V, (f2.shape[0], 3))
    if theta < 1e-15:
        return np.array(V)
    u = rotvec / theta
    phi = f2 * theta
    cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
    along = (V @ u)[:, None] * u[None, :]
    return np.asarray(V * cos + _cross(u, V) * sin + along * (1.0 - cos))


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
    x_tilde = X_local + f2_values[:, None] * change.translation[None, :]  # (T, 3)
    rotated = _rotate(change.rotvec, f2_values, x_tilde - change.b2_new_local)  # T_t (x~ - b̂2')
    x_hat_local = rotated + change.b2_new_local
    world = x_hat_local @ change.A1_new.T + change.b1_new
    if not with_jacobian:
        return world, None
    d_local = _cross(change.rotvec, rotated) + _rotate(change.rotvec, f2_values, change.translation)
    return world, d_local @ change.A1_new.T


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
