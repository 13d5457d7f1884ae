"""Exact normalised dynamic time warping (DTW), compiled with numba.

The distance is the one of the paper and of the authors' released code (``dtw-python``'s
``normalizedDistance`` with ``step_pattern=symmetric2`` and Euclidean cost):

    g(0, 0) = c(0, 0)                               # the first cell counted once
    g(i, j) = min(g(i-1, j-1) + 2 c(i, j), g(i-1, j) + c(i, j), g(i, j-1) + c(i, j))
    D(X, Y) = g(N-1, M-1) / (N + M)

with ``c(i, j) = |x_i - y_j|``. An optional Sakoe-Chiba band restricts the cells to
``|j - i (M-1)/(N-1)| <= r`` around the diagonal joining the two end cells; ``r`` is raised
to ``max(1, (1 + (M-1)/(N-1)) / 2)`` when smaller, the least radius that keeps a warping
path for any lengths.

The exact distance (no band) sweeps the anti-diagonals ``i + j = k``: each cell's three
candidates lie on the two previous anti-diagonals, so a whole anti-diagonal is one loop without
a carried dependency (the row sweep, kept for the band, has one along every row). Every cell
is the same ``min`` of the same sums, so both sweeps give the same bits.

For a fixed optimal warping path the distance is a weighted sum of point distances (weight 2
on diagonal steps, 1 on the others and on the first cell), which gives its gradient with
respect to the points of ``Y`` (:func:`dtw_distance_and_gradient`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import FwmgError, InvalidTrajectoryError


class DTWResult(NamedTuple):
    """DTW distance with its optimal warping path.

    Attributes:
        distance: The normalised distance ``g(N-1, M-1) / (N + M)``.
        path: Matched index pairs ``(i, j)`` from ``(0, 0)`` to ``(N-1, M-1)``, (K, 2) int.
        weights: Step weight of each path cell (1 first cell and horizontal/vertical steps,
            2 diagonal steps), (K,); ``distance = sum(weights * c(path)) / (N + M)``.
    """

    distance: float
    path: NDArray[np.int64]
    weights: NDArray[np.float64]


@numba.njit(cache=True, nogil=True)
def _band_limits(n: int, m: int, radius: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    lo = np.zeros(n, dtype=np.int64)
    hi = np.full(n, m - 1, dtype=np.int64)
    if radius < 0.0 or n == 1:  # no band, or a single row: every cell is on the only path
        return lo, hi
    slope = (m - 1) / (n - 1) if n > 1 else 0.0
    r = max(radius, 1.0, 0.5 * (1.0 + slope))
    for i in range(n):
        centre = i * slope
        lo[i] = max(0, math.ceil(centre - r))
        hi[i] = min(m - 1, math.floor(centre + r))
    return lo, hi


@numba.njit(cache=True, nogil=True, inline="always")
def _cost(X: NDArray[np.float64], Y: NDArray[np.float64], i: int, j: int) -> float:
    s = 0.0
    for k in range(X.shape[1]):
        diff = X[i, k] - Y[j, k]
        s += diff * diff
    return math.sqrt(s)


@numba.njit(cache=True, nogil=True, inline="always")
def _diagonal_costs(
    Xt: NDArray[np.float64],
    Yr: NDArray[np.float64],
    lo: int,
    hi: int,
    k: int,
    out: NDArray[np.float64],
) -> None:
    """``out[t] = c(lo + t, k - lo - t)`` along anti-diagonal ``k`` for ``t <= hi - lo``, from
    ``Xt = X^T`` (D, N) and ``Yr = Y[::-1]^T`` (D, M); the squares add in :func:`_cost`'s
    order."""
    length = hi - lo + 1
    shift = Yr.shape[1] - 1 - k  # column of y_{k - i} in Yr is shift + i
    for t in range(length):
        out[t] = 0.0
    for d in range(Xt.shape[0]):
        xs = Xt[d, lo : hi + 1]
        ys = Yr[d, shift + lo : shift + hi + 1]
        for t in range(length):
            diff = xs[t] - ys[t]
            out[t] += diff * diff
    for t in range(length):
        out[t] = math.sqrt(out[t])


@numba.njit(cache=True, nogil=True)
def _sweep_diagonals(
    X: NDArray[np.float64], Y: NDArray[np.float64], steps: NDArray[np.uint8]
) -> float:
    """Exact ``g(N-1, M-1)`` by anti-diagonals; with ``steps`` of shape (N, M), also the step
    into every cell as :func:`_dtw_steps` records it (ties: diagonal, then from ``(i-1, j)``)."""
    n, m = X.shape[0], Y.shape[0]
    record = steps.shape[0] == n
    # g on anti-diagonals k - 2, k - 1 and k, at index i + 1; the cells next to each
    # anti-diagonal's ends read as inf (index 0 always).
    two_back = np.full(n + 2, np.inf)
    one_back = np.full(n + 2, np.inf)
    current = np.full(n + 2, np.inf)
    Xt = np.ascontiguousarray(X.T)
    Yr = np.ascontiguousarray(Y[::-1].T)
    costs = np.empty(n)
    _diagonal_costs(Xt, Yr, 0, 0, 0, costs)
    one_back[1] = costs[0]
    if record:
        steps[0, 0] = 0
    for k in range(1, n + m - 1):
        lo, hi = max(0, k - m + 1), min(n - 1, k)
        _diagonal_costs(Xt, Yr, lo, hi, k, costs)
        diag = two_back[lo : hi + 1]  # g(i-1, j-1)
        up = one_back[lo : hi + 1]  # g(i-1, j)
        left = one_back[lo + 1 : hi + 2]  # g(i, j-1)
        out = current[lo + 1 : hi + 2]
        if record:
            for t in range(hi - lo + 1):
                c = costs[t]
                best = diag[t] + 2.0 * c
                step = 0
                if up[t] + c < best:
                    best = up[t] + c
                    step = 1
                if left[t] + c < best:
                    best = left[t] + c
                    step = 2
                out[t] = best
                steps[lo + t, k - lo - t] = step
        else:
            for t in range(hi - lo + 1):
                c = costs[t]
                out[t] = min(min(diag[t] + 2.0 * c, up[t] + c), left[t] + c)
        current[lo] = np.inf
        current[hi + 2] = np.inf
        two_back, one_back, current = one_back, current, two_back
    return float(one_back[n])


@numba.njit(cache=True, nogil=True)
def _dtw_distance(X: NDArray[np.float64], Y: NDArray[np.float64], radius: float) -> float:
    n, m = X.shape[0], Y.shape[0]
    if radius < 0.0:
        return _sweep_diagonals(X, Y, np.empty((0, 0), dtype=np.uint8)) / (n + m)
    lo, hi = _band_limits(n, m, radius)
    # Two rows with a sentinel column 0 (always inf) so no step needs a bounds test.
    prev = np.full(m + 1, np.inf)
    cur = np.full(m + 1, np.inf)
    costs = np.empty(m)
    for i in range(n):
        a, b = lo[i], hi[i]
        # Point costs first (no loop-carried dependency), then the diagonal and vertical
        # candidates from the previous row, and only the horizontal candidate in the
        # sequential recurrence.
        for j in range(a, b + 1):
            costs[j] = _cost(X, Y, i, j)
        if i == 0:
            cur[1] = costs[0]
            for j in range(1, b + 1):
                cur[j + 1] = cur[j] + costs[j]
        else:
            if i >= 2:  # cur holds row i-2: clear it so cells outside the band read as inf
                for j in range(lo[i - 2], hi[i - 2] + 1):
                    cur[j + 1] = np.inf
            for j in range(a, b + 1):
                c = costs[j]
                up = prev[j + 1] + c
                diag = prev[j] + 2.0 * c
                cur[j + 1] = diag if diag < up else up
            run = cur[a + 1]  # carried in a register, not re-read from memory
            for j in range(a + 1, b + 1):
                left = run + costs[j]
                vertical_or_diagonal = cur[j + 1]
                run = left if left < vertical_or_diagonal else vertical_or_diagonal
                cur[j + 1] = run
        prev, cur = cur, prev
    return prev[m] / (n + m)


@numba.njit(cache=True, nogil=True)
def _dtw_steps(
    X: NDArray[np.float64], Y: NDArray[np.float64], radius: float
) -> tuple[float, NDArray[np.uint8]]:
    """``g(N-1, M-1)`` and the step into every reached cell: 0 diagonal, 1 from ``(i-1, j)``,
    2 from ``(i, j-1)``; ties prefer that order. Two float rows and one byte per cell."""
    n, m = X.shape[0], Y.shape[0]
    steps = np.empty((n, m), dtype=np.uint8)
    if radius < 0.0:
        return _sweep_diagonals(X, Y, steps), steps
    lo, hi = _band_limits(n, m, radius)
    prev = np.full(m + 1, np.inf)  # column 0 is an inf sentinel
    cur = np.full(m + 1, np.inf)
    costs = np.empty(m)
    for i in range(n):
        a, b = lo[i], hi[i]
        for j in range(a, b + 1):
            costs[j] = _cost(X, Y, i, j)
        if i == 0:
            cur[1] = costs[0]
            steps[0, 0] = 0
            for j in range(1, b + 1):
                cur[j + 1] = cur[j] + costs[j]
                steps[0, j] = 2
        else:
            if i >= 2:
                for j in range(lo[i - 2], hi[i - 2] + 1):
                    cur[j + 1] = np.inf
            for j in range(a, b + 1):
                c = costs[j]
                diag = prev[j] + 2.0 * c
                up = prev[j + 1] + c
                if up < diag:
                    cur[j + 1] = up
                    steps[i, j] = 1
                else:
                    cur[j + 1] = diag
                    steps[i, j] = 0
            run = cur[a + 1]
            for j in range(a + 1, b + 1):
                left = run + costs[j]
                if left < cur[j + 1]:
                    cur[j + 1] = left
                    steps[i, j] = 2
                run = cur[j + 1]
        prev, cur = cur, prev
    return float(prev[m]), steps


@numba.njit(cache=True, nogil=True)
def _path_from_steps(steps: NDArray[np.uint8]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    n, m = steps.shape
    path = np.empty((n + m - 1, 2), dtype=np.int64)
    weights = np.empty(n + m - 1)
    i, j = n - 1, m - 1
    k = 0
    while i > 0 or j > 0:
        path[k, 0] = i
        path[k, 1] = j
        step = steps[i, j]
        if step == 0:
            weights[k] = 2.0
            i -= 1
            j -= 1
        elif step == 1:
            weights[k] = 1.0
            i -= 1
        else:
            weights[k] = 1.0
            j -= 1
        k += 1
    path[k, 0] = 0
    path[k, 1] = 0
    weights[k] = 1.0  # the first cell is counted once
    k += 1
    return path[:k][::-1].copy(), weights[:k][::-1].copy()


@numba.njit(cache=True, nogil=True)
def _dtw_gradient_y(
    X: NDArray[np.float64], Y: NDArray[np.float64], radius: float
) -> tuple[float, NDArray[np.float64]]:
    n, m = X.shape[0], Y.shape[0]
    total, steps = _dtw_steps(X, Y, radius)
    path, weights = _path_from_steps(steps)
    grad = np.zeros_like(Y)
    scale = 1.0 / (n + m)
    for k in range(path.shape[0]):
        i, j = path[k, 0], path[k, 1]
        c = _cost(X, Y, i, j)
        if c > 0.0:  # |.| is not differentiable at 0; 0 is a valid subgradient there
            w = weights[k] * scale / c
            for a in range(Y.shape[1]):
                grad[j, a] += w * (Y[j, a] - X[i, a])
    return total / (n + m), grad


def _as_series(values: ArrayLike, what: str) -> NDArray[np.float64]:
    S = np.ascontiguousarray(values, dtype=np.float64)
    if S.ndim == 1:
        S = S[:, None]
    if S.ndim != 2 or S.shape[0] < 1 or S.shape[1] < 1:
        raise InvalidTrajectoryError(
            f"{what} must have shape (N, D) (or (N,)) with N >= 1, got {np.shape(values)}."
        )
    if not np.all(np.isfinite(S)):
        raise InvalidTrajectoryError(f"{what} contains NaN or inf; DTW needs finite values.")
    return S


def _prepare(
    X: ArrayLike, Y: ArrayLike, band: float | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    Xa = _as_series(X, "X")
    Ya = _as_series(Y, "Y")
    if Xa.shape[1] != Ya.shape[1]:
        raise InvalidTrajectoryError(
            f"X and Y must have the same point dimension, got {Xa.shape[1]} and {Ya.shape[1]}."
        )
    if band is None:
        return Xa, Ya, -1.0
    if not np.isfinite(band) or band < 0:
        raise FwmgError(f"band must be None or a finite radius >= 0 (samples), got {band!r}.")
    return Xa, Ya, float(band)


def dtw_distance(X: ArrayLike, Y: ArrayLike, band: float | None = None) -> float:
    """Normalised symmetric2 DTW distance between two series.

    Args:
        X: First series, (N, D) (or (N,) for scalars).
        Y: Second series, (M, D).
        band: Sakoe-Chiba radius in samples of ``Y`` around the diagonal, or None for the
            exact unconstrained distance. A radius at least ``max(N, M)`` equals no band.

    Returns:
        ``g(N-1, M-1) / (N + M)`` (metres for positions).

    Raises:
        InvalidTrajectoryError: bad shapes, mismatched dimensions or NaN/inf.
        FwmgError: a negative or non-finite band.
    """
    Xa, Ya, radius = _prepare(X, Y, band)
    return float(_dtw_distance(Xa, Ya, radius))


def dtw_path(X: ArrayLike, Y: ArrayLike, band: float | None = None) -> DTWResult:
    """DTW distance and one optimal warping path (same arguments as :func:`dtw_distance`)."""
    Xa, Ya, radius = _prepare(X, Y, band)
    total, steps = _dtw_steps(Xa, Ya, radius)
    path, weights = _path_from_steps(steps)
    distance = float(total / (Xa.shape[0] + Ya.shape[0]))
    return DTWResult(distance=distance, path=path, weights=weights)


def dtw_distance_and_gradient(
    X: ArrayLike, Y: ArrayLike, band: float | None = None
) -> tuple[float, NDArray[np.float64]]:
    """DTW distance and its gradient with respect to ``Y`` for the fixed optimal path.

    ``dD/dy_j = sum_{(i, j) in path} w_ij (y_j - x_i) / |y_j - x_i| / (N + M)`` (0 for a
    zero-distance cell, a valid subgradient).

    Returns:
        The distance and the gradient, shaped like ``Y`` (M, D).
    """
    Xa, Ya, radius = _prepare(X, Y, band)
    distance, grad = _dtw_gradient_y(Xa, Ya, radius)
    return float(distance), grad
