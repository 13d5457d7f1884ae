"""Unit quaternions in ``wxyz`` order (scalar first), as numpy arrays (..., 4).

scipy's :class:`~scipy.spatial.transform.Rotation` uses ``xyzw``; the conversions here are the
only place the order is swapped. Sign continuity (:func:`continuous`) keeps consecutive
quaternions of a path in the same hemisphere, so that interpolating or differencing them does
not take the long way round.

Two slerps, kept apart because their numbers differ: :func:`slerp_rows` (vectorised, the
plans' timing) and :func:`slerp_pair` (one pair, linear when nearly parallel; the Gymnasium
action's interpolation).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from fwmg.errors import InvalidTrajectoryError

XYZW_FROM_WXYZ = [1, 2, 3, 0]
"""Index that reorders ``wxyz`` to scipy's ``xyzw``."""

WXYZ_FROM_XYZW = [3, 0, 1, 2]
"""Index that reorders scipy's ``xyzw`` to ``wxyz``."""


def rotations_from_wxyz(quaternions: ArrayLike) -> Rotation:
    """Rotations from quaternions (T, 4) or (4,) in ``wxyz`` order."""
    q = np.asarray(quaternions, dtype=np.float64)
    if q.shape[-1] != 4:
        raise InvalidTrajectoryError(
            f"quaternions must have a last axis of 4 (wxyz), got {q.shape}."
        )
    return Rotation.from_quat(q[..., XYZW_FROM_WXYZ])


def wxyz_from_rotations(rotations: Rotation) -> NDArray[np.float64]:
    """Quaternions (T, 4) ``wxyz`` of a rotation stack (or (1, 4) of one rotation), signs as
    scipy gives them."""
    return np.asarray(np.atleast_2d(rotations.as_quat())[:, WXYZ_FROM_XYZW])


def rotations_to_wxyz(rotations: Rotation) -> NDArray[np.float64]:
    """Quaternions (T, 4) ``wxyz`` of a rotation stack, signs made continuous along ``t``.

    The first quaternion has ``w >= 0``; each next one is flipped when needed so that
    consecutive quaternions have a non-negative dot product (no spurious 2 pi jumps).
    """
    return continuous(wxyz_from_rotations(rotations))


def wxyz_from_matrix(R: ArrayLike) -> NDArray[np.float64]:
    """The unit quaternion (4,) ``wxyz`` with ``w >= 0`` of a rotation matrix (3, 3)."""
    q = Rotation.from_matrix(R).as_quat()[WXYZ_FROM_XYZW]
    return np.asarray(q if q[0] >= 0 else -q, dtype=np.float64)


def wxyz_from_matrices(R: ArrayLike) -> NDArray[np.float64]:
    """:func:`wxyz_from_matrix` of each rotation matrix of a stack (N, 3, 3): (N, 4), the same
    numbers in one call (scipy's per-call overhead is most of the cost of one)."""
    R_arr = np.asarray(R, dtype=np.float64)
    if R_arr.shape[0] == 0:
        return np.zeros((0, 4))
    q = Rotation.from_matrix(R_arr).as_quat()[:, WXYZ_FROM_XYZW]
    return np.asarray(np.where(q[:, :1] >= 0, q, -q), dtype=np.float64)


def quaternion_multiply(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hamilton product of ``wxyz`` quaternions (..., 4), broadcasting; the rotation ``a b``.

    Plain numpy: composing a stack through scipy's ``Rotation.__mul__`` costs ~1 us a point.
    """
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def normalise(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternions (T, 4) scaled to unit norm, rowwise."""
    return np.asarray(q / np.linalg.norm(q, axis=1, keepdims=True))


def continuous(q: NDArray[np.float64], positive_first: bool = True) -> NDArray[np.float64]:
    """Quaternions (T, 4) with signs flipped so that consecutive ones have a non-negative dot
    product (each in the hemisphere of its predecessor); the first with ``w >= 0`` when
    ``positive_first``, else as given. Norms are unchanged."""
    signs = np.ones(q.shape[0])
    if positive_first and q[0, 0] < 0:
        signs[0] = -1.0
    dots = np.einsum("ta,ta->t", q[1:], q[:-1])
    signs[1:] = np.where(dots < 0, -1.0, 1.0)
    return np.asarray(q * np.cumprod(signs)[:, None])


def quaternion_angle(q1: NDArray[np.float64], q2: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation angle (rad) between unit ``wxyz`` quaternions, rowwise. Shapes (..., 4)."""
    dot = np.abs(np.sum(q1 * q2, axis=-1))
    return np.asarray(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def slerp_rows(
    q1: NDArray[np.float64], q2: NDArray[np.float64], s: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Rowwise spherical interpolation of unit quaternions (M, 4), (M, 4) at fractions (M,)."""
    dot = np.sum(q1 * q2, axis=1)
    q2 = np.where(dot[:, None] < 0, -q2, q2)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    small = sin_theta < 1e-9
    safe = np.where(small, 1.0, sin_theta)
    w1 = np.where(small, 1.0 - s, np.sin((1.0 - s) * theta) / safe)
    w2 = np.where(small, s, np.sin(s * theta) / safe)
    out = w1[:, None] * q1 + w2[:, None] * q2
    return np.asarray(out / np.linalg.norm(out, axis=1, keepdims=True))


def slerp_pair(q0: NDArray[np.float64], q1: NDArray[np.float64], s: float) -> NDArray[np.float64]:
    """Unit-quaternion (4,) interpolation, shortest way, ``s`` in [0, 1]; linear (then
    normalised) when the two are within ~1.8 degrees (``dot > 0.9995``)."""
    dot = float(q0 @ q1)
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + s * (q1 - q0)
    else:
        theta = math.acos(dot)
        q = (math.sin((1 - s) * theta) * q0 + math.sin(s * theta) * q1) / math.sin(theta)
    return np.asarray(q / np.linalg.norm(q))
