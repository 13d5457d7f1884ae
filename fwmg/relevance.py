"""Relevance weight of frame 2 as a weighted sum of radial basis functions.

``f2(d) = Phi(d)^T w`` with ``Phi_q(d) = exp(-h (d - c_q)^2)``, ``Q`` centres
``c_q = linspace(0, 1, Q)`` and spread ``h`` (the authors' released definition: the basis is
*not* normalised, so ``w`` are not convex weights). The paper uses ``Q = 10`` and ``h = 5``.

With ``K >= 2`` frames (beyond the paper) every frame ``k >= 2`` has its own weights ``w_k`` on
the same basis and frame 1 takes the rest: ``f_k(d) = Phi(d)^T w_k`` and
``f_1(d) = 1 - sum_{k>=2} f_k(d)``, so the relevances sum to 1 at every ``d`` by construction;
the fit imposes ``f_k >= 0`` for every ``k`` (frame 1's included) on a grid of ``d``. At
``K = 2`` that is ``0 <= f2 <= 1``, the paper's constraint.

Between the grid's points the fitted sum of Gaussians can overshoot by a little (``f2`` dips to
about -1e-5 next to a point where the constraint is active), so the fitted models bound what
they evaluate (:func:`bound_relevances`): in [0, 1] at every ``d``, rows summing to 1. On the
grid, where the fit holds the constraint, the bound changes nothing; the fit's objective is
``J(w)`` of the unbounded sum (its gradient is exact there).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import FwmgError

DEFAULT_N_BASIS = 10
DEFAULT_SPREAD = 5.0


def _check_basis_parameters(n_basis: int, spread: float) -> None:
    if not isinstance(n_basis, (int, np.integer)) or isinstance(n_basis, bool) or n_basis < 1:
        raise FwmgError(f"n_basis must be a positive integer, got {n_basis!r}.")
    if not np.isfinite(spread) or spread <= 0:
        raise FwmgError(f"spread must be a finite positive number, got {spread!r}.")


def basis_centres(n_basis: int = DEFAULT_N_BASIS) -> NDArray[np.float64]:
    """Centres ``c_q`` of the basis, shape (Q,): ``linspace(0, 1, Q)`` (0.5 when ``Q = 1``)."""
    _check_basis_parameters(n_basis, 1.0)
    if n_basis == 1:
        return np.array([0.5])
    return np.linspace(0.0, 1.0, int(n_basis))


def rbf_basis(
    d: ArrayLike, n_basis: int = DEFAULT_N_BASIS, spread: float = DEFAULT_SPREAD
) -> NDArray[np.float64]:
    """Basis matrix ``Phi`` evaluated at progress values ``d``.

    Args:
        d: Progress values, shape (T,) (a scalar is treated as (1,)). Values outside [0, 1]
            are allowed (the basis is defined everywhere).
        n_basis: Number of basis functions ``Q``.
        spread: Spread ``h`` in ``exp(-h (d - c_q)^2)``.

    Returns:
        ``Phi``, shape (T, Q): ``Phi[t, q] = exp(-h (d_t - c_q)^2)``.

    Raises:
        FwmgError: if ``d`` is not finite or not 1-D, or the parameters are invalid.
    """
    _check_basis_parameters(n_basis, spread)
    d_arr = np.atleast_1d(np.asarray(d, dtype=np.float64))
    if d_arr.ndim != 1:
        raise FwmgError(f"progress values d must be 1-D, got shape {d_arr.shape}.")
    if not np.all(np.isfinite(d_arr)):
        raise FwmgError("progress values d contain NaN or inf; they must be finite.")
    c = basis_centres(n_basis)
    return np.exp(-float(spread) * (d_arr[:, None] - c[None, :]) ** 2)


def frame_relevances(basis: NDArray[np.float64], W: NDArray[np.float64]) -> NDArray[np.float64]:
    """Relevances of all ``K`` frames, (T, K), from the basis (T, Q) and ``W`` (K - 1, Q).

    Column ``k - 1`` is ``f_k = Phi W[k-2]`` for ``k >= 2`` (each a matrix-vector product, as in
    the two-frame case) and column 0 is ``f_1 = 1 - sum_{k>=2} f_k``: every row sums to 1.

    Raises:
        FwmgError: ``W`` is not (K - 1, Q) with ``K >= 2``.
    """
    W = np.asarray(W, dtype=np.float64)
    if W.ndim != 2 or W.shape[0] < 1 or W.shape[1] != basis.shape[1]:
        raise FwmgError(
            f"W must have shape (K - 1, {basis.shape[1]}) with K >= 2 frames, got {W.shape}."
        )
    others = np.stack([basis @ w_k for w_k in W], axis=1)  # (T, K - 1)
    return np.concatenate([1.0 - others.sum(axis=1, keepdims=True), others], axis=1)


def bound_relevances(F: NDArray[np.float64]) -> NDArray[np.float64]:
    """Relevances ``F`` (T, K) moved into [0, 1] with rows summing to 1.

    Frames ``k >= 2`` are clipped at 0 and, where they then sum to more than 1, scaled down to
    sum to 1; frame 1 takes the rest. Rows already in range are returned unchanged (bit for
    bit); at ``K = 2`` this is ``f2 = clip(f2, 0, 1)``, ``f1 = 1 - f2``.
    """
    F = np.asarray(F, dtype=np.float64)
    others = F[:, 1:]
    if others.min(initial=0.0) >= 0.0 and others.sum(axis=1).max(initial=0.0) <= 1.0:
        return F
    others = np.maximum(others, 0.0)
    total = others.sum(axis=1, keepdims=True)
    others = np.where(total > 1.0, others / np.where(total > 1.0, total, 1.0), others)
    return np.concatenate([1.0 - others.sum(axis=1, keepdims=True), others], axis=1)


def progress_grid(n_points: int = 100) -> NDArray[np.float64]:
    """The grid of progress values on which ``0 <= f2 <= 1`` is enforced, shape (n_points,)."""
    if n_points < 2:
        raise FwmgError(f"the constraint grid needs at least 2 points, got {n_points}.")
    return np.linspace(0.0, 1.0, n_points)
