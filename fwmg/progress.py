"""Progress index of a trajectory (eq. 1 of the paper): normalised arc length in [0, 1]."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import InvalidTrajectoryError
from fwmg.trajectory import MIN_PATH_LENGTH, _as_positions


def progress_index(X: ArrayLike) -> NDArray[np.float64]:
    """Relative distance index ``d_t`` of every point of a path (eq. 1).

    ``d_0 = 0`` and ``d_t = sum_{i<t} |x_{i+1} - x_i| / sum_{i<T-1} |x_{i+1} - x_i|``, so
    ``d_{T-1} = 1`` and ``d`` is non-decreasing. It is invariant under rigid transforms, so it
    is the same whether ``X`` is expressed in the world or in a task frame.

    Args:
        X: Positions, shape (T, 3), at least 2 points, finite, non-zero path length.

    Returns:
        Progress values, shape (T,), from 0 to 1.

    Raises:
        InvalidTrajectoryError: on a wrong shape, NaN/inf, fewer than 2 points or a path of
            zero length.
    """
    positions = _as_positions(X)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)  # (T-1,)
    length = float(steps.sum())
    if length < MIN_PATH_LENGTH:
        raise InvalidTrajectoryError(
            f"positions form a zero-length path (length {length:.3g} m); the progress index "
            "needs a path that moves."
        )
    d = np.empty(positions.shape[0])
    d[0] = 0.0
    np.cumsum(steps, out=d[1:])
    d /= length
    d[-1] = 1.0  # exact endpoint despite rounding in the cumulative sum
    return d
