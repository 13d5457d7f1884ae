"""Fitting the relevance weights ``w`` (sect. 2.2 of the paper, docs/design.md 2.4; K frames, 2.8).

The objective is the mean normalised DTW over all ordered pairs of demonstrations,

    J(w) = 1 / (M (M-1)) sum_{i != k} L(X_i, X̂_{i,k}(w)),

where ``X̂_{i,k}`` is demo ``k`` transformed into demo ``i``'s situation with
``f2 = Phi(d_k) w`` (``d_k`` the progress index of demo ``k``), minimised by SLSQP under
``0 <= Phi(d) w <= 1`` on a grid of progress values.

Gradient: for the fixed optimal warping path ``L`` is a weighted sum of point distances, so
``dL/dw = Phi(d_k)^T (dL/dx̂_t . dx̂_t/df2_t)_t`` with the analytic ``dx̂_t/df2_t`` of
:func:`fwmg.transform.transform_local`. The value reported is always the exact DTW mean.

Conditioning: the unnormalised basis is nearly collinear (condition number ~1e8 on the grid
for ``Q = 10, h = 5``, ~1e17 for ``Q = 20``), so SLSQP runs on whitened coordinates ``z`` of a
truncated SVD of the basis on the grid, ``Phi_grid = U S V^T``: only the ``r`` singular values
``s_j >= rcond * s_1`` are kept, ``w = V_r S_r^{-1} z`` and ``Phi_grid w = U_r z``. Without the
truncation the directions with ``s_j`` near machine precision multiply rounding errors by
``1 / s_j``: the gradient in ``z`` is noise and SLSQP stops early at a poor point that it reports
as a success. The dropped directions change ``f2`` on the grid by at most ``s_{r+1} |z|``, below
rounding (``rcond = 1e-10``); every ``w`` the fit returns is the minimum-norm one for its ``f2``.
At ``Q = 10, h = 5`` nothing is truncated (``s_10 / s_1 = 1.5e-8``): the change of variables is
exact, as before.

K >= 2 frames (:mod:`fwmg.relevance`, :mod:`fwmg.transform`): the variables are ``W``
(K - 1, Q), one row per frame ``k >= 2``, whitened block by block; the constraints are
``f_k = U z_k >= 0`` for ``k >= 2`` and ``f_1 = 1 - sum_k U z_k >= 0`` on the grid (at ``K = 2``:
``[U z, 1 - U z] >= 0``, the paper's, in the same order). Each frame's partial motion depends
only on its own relevance, so ``dL/dw_k = Phi(d_k)^T (dL/dx̂_t . dx̂_t/df_k,t)_t``. At ``K = 2`` the
fit runs exactly the operations of the two-frame fit, so it returns the same ``w`` (Q,).

The module stays whole (about 420 lines, a sixth of them this derivation): the demo checks,
the pairwise objective with its gradient and the whitened SLSQP fit are one computation.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from fwmg.dtw import _dtw_distance, _dtw_gradient_y
from fwmg.errors import FitError, FwmgError
from fwmg.fit_diagnostics import FitDiagnostics
from fwmg.method_protocol import check_frame_weighted_demos
from fwmg.progress import progress_index
from fwmg.relevance import (
    DEFAULT_N_BASIS,
    DEFAULT_SPREAD,
    frame_relevances,
    progress_grid,
    rbf_basis,
)
from fwmg.trajectory import Demonstration
from fwmg.transform import SituationChange, situation_changes, transform_local_frames

try:
    from threadpoolctl import threadpool_limits
except ImportError:  # optional: without it the fit runs with the BLAS defaults
    threadpool_limits = None


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Limit BLAS to one thread (when ``threadpoolctl`` is installed).

    SLSQP's dense algebra on ~10 variables and ~200 constraints is far too small for a BLAS
    thread pool; on a busy machine the pool's threads make the fit 5-10 times slower.
    """
    if threadpool_limits is None:
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


DEFAULT_RCOND = 1e-10
"""Singular values of the grid basis below ``DEFAULT_RCOND`` times the largest are truncated."""


F2Function = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""Relevance weight of frame 2 as a function of progress values, (T,) -> (T,)."""

RelevanceFunction = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""Relevances of all K frames as a function of progress values, (T,) -> (T, K)."""


@dataclass(frozen=True)
class _Pair:
    """Demo ``k`` (the reference) reproduced in demo ``i``'s situation."""

    X_ref_local: NDArray[np.float64]  # (T_k, 3) demo k in its frame 1
    progress: NDArray[np.float64]  # (T_k,) d_k
    basis: NDArray[np.float64]  # (T_k, Q) Phi(d_k)
    changes: list[SituationChange]  # K - 1, one per frame k >= 2
    target: NDArray[np.float64]  # (T_i, 3) demo i, world


def _as_rows(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """``w`` (Q,) (two frames) or ``W`` (K - 1, Q) as ``W`` (K - 1, Q)."""
    return w[None, :] if w.ndim == 1 else w


class PairwiseObjective:
    """``J`` and its path-fixed gradient for a set of demonstrations with ``K >= 2`` frames.

    Args:
        demos: At least 2 demonstrations with the same number ``K >= 2`` of frames.
        n_basis: Number of basis functions ``Q``.
        spread: Basis spread ``h``.
        band: Optional Sakoe-Chiba radius for every DTW (None: exact).

    Attributes:
        n_frames: ``K``.
    """

    def __init__(
        self,
        demos: Sequence[Demonstration],
        n_basis: int = DEFAULT_N_BASIS,
        spread: float = DEFAULT_SPREAD,
        band: float | None = None,
    ) -> None:
        self.n_frames = check_frame_weighted_demos(demos)
        if band is not None and (not np.isfinite(band) or band < 0):
            raise FwmgError(f"band must be None or a finite radius >= 0, got {band!r}.")
        self.radius = -1.0 if band is None else float(band)
        self.n_basis = n_basis
        self.spread = spread
        progress = [progress_index(d.positions) for d in demos]
        bases = [rbf_basis(p, n_basis, spread) for p in progress]
        local = [d.frames[0].to_local(d.positions) for d in demos]
        self.pairs: list[_Pair] = [
            _Pair(
                X_ref_local=local[k],
                progress=progress[k],
                basis=bases[k],
                changes=situation_changes(demos[k].frames, demos[i].frames),
                target=np.ascontiguousarray(demos[i].positions),
            )
            for i in range(len(demos))
            for k in range(len(demos))
            if i != k
        ]

    @property
    def n_pairs(self) -> int:
        return len(self.pairs)

    def value(self, w: NDArray[np.float64]) -> float:
        """Exact ``J(w)``; ``w`` (Q,) with two frames or ``W`` (K - 1, Q)."""
        W = _as_rows(np.asarray(w, dtype=np.float64))
        return self.value_for_relevance(
            lambda d: frame_relevances(rbf_basis(d, self.n_basis, self.spread), W)
        )

    def value_for(self, f2: F2Function) -> float:
        """Exact mean DTW for any frame-2 relevance function ``f2(d)`` (two frames; ablations)."""

        def relevance(d: NDArray[np.float64]) -> NDArray[np.float64]:
            f = f2(d)
            return np.stack([1.0 - f, f], axis=1)

        return self.value_for_relevance(relevance)

    def value_for_relevance(self, relevance: RelevanceFunction) -> float:
        """Exact mean DTW for any relevance function ``d -> (T, K)``."""
        total = 0.0
        for pair in self.pairs:
            F = np.asarray(relevance(pair.progress), dtype=np.float64)
            X_hat, _ = transform_local_frames(pair.X_ref_local, pair.changes, F[:, 1:])
            total += _dtw_distance(pair.target, np.ascontiguousarray(X_hat), self.radius)
        return total / self.n_pairs

    def value_and_gradient(self, w: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """``J(w)`` and ``dJ/dw`` (shaped like ``w``) for the optimal warping paths at ``w``."""
        w = np.asarray(w, dtype=np.float64)
        W = _as_rows(w)
        total = 0.0
        grad = np.zeros_like(W)
        for pair in self.pairs:
            columns = [pair.basis @ w_k for w_k in W]
            F = (
                columns[0][:, None] if len(columns) == 1 else np.stack(columns, axis=1)
            )  # (T_k, K-1)
            X_hat, jacobian = transform_local_frames(
                pair.X_ref_local, pair.changes, F, with_jacobian=True
            )
            assert jacobian is not None
            value, dL_dX = _dtw_gradient_y(pair.target, np.ascontiguousarray(X_hat), self.radius)
            total += value
            for j in range(W.shape[0]):
                grad[j] += pair.basis.T @ np.einsum("ta,ta->t", dL_dX, jacobian[j])
        return total / self.n_pairs, grad.reshape(w.shape) / self.n_pairs


def fit_relevance_weights(
    demos: Sequence[Demonstration],
    n_basis: int = DEFAULT_N_BASIS,
    spread: float = DEFAULT_SPREAD,
    n_grid: int = 100,
    max_iter: int = 200,
    ftol: float = 1e-10,
    band: float | None = None,
    w0: NDArray[np.float64] | None = None,
    rcond: float = DEFAULT_RCOND,
) -> tuple[NDArray[np.float64], FitDiagnostics]:
    """Fit ``w`` by SLSQP over all ordered pairs of ``demos``.

    Args:
        demos: At least 2 demonstrations with the same number ``K >= 2`` of frames.
        n_basis: Number of basis functions ``Q``.
        spread: Basis spread ``h``.
        n_grid: Number of progress values in [0, 1] where every ``f_k >= 0`` is imposed
            (``0 <= f2 <= 1`` with two frames).
        max_iter: SLSQP iteration limit.
        ftol: SLSQP's tolerance on the objective.
        band: Optional Sakoe-Chiba radius for the DTW (None: exact, the paper's).
        w0: Initial weights, (Q,) with two frames or (K - 1, Q); default zeros (``f_1 = 1``,
            feasible). Its component outside the kept singular directions is dropped.
        rcond: Relative tolerance below which singular values of the grid basis are
            truncated, in [0, 1) (0 keeps every non-zero one).

    Returns:
        ``w`` (Q,) with two frames, ``W`` (K - 1, Q) with more, and the
        :class:`FitDiagnostics`. ``w`` is the best feasible point SLSQP evaluated (its last
        iterate unless a line search overshot).

    Raises:
        FitError: fewer than 2 demos, a non-finite objective, a bad ``w0`` or ``rcond``.
        InvalidDemonstrationError: demos that are not Demonstrations with the same ``K >= 2``.
    """
    start = time.perf_counter()
    objective = PairwiseObjective(demos, n_basis, spread, band)
    return fit_on_grid(objective, n_basis, spread, n_grid, max_iter, ftol, w0, rcond, start)


class RelevanceObjective(Protocol):
    """An objective of relevance weights ``w`` (Q,) (two frames) or ``W`` (K - 1, Q)."""

    n_frames: int

    @property
    def n_pairs(self) -> int: ...

    def value(self, w: NDArray[np.float64]) -> float: ...

    def value_and_gradient(self, w: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]: ...


def fit_on_grid(
    objective: RelevanceObjective,
    n_basis: int = DEFAULT_N_BASIS,
    spread: float = DEFAULT_SPREAD,
    n_grid: int = 100,
    max_iter: int = 200,
    ftol: float = 1e-10,
    w0: NDArray[np.float64] | None = None,
    rcond: float = DEFAULT_RCOND,
    start: float | None = None,
) -> tuple[NDArray[np.float64], FitDiagnostics]:
    """Minimise ``objective`` by SLSQP under ``f_k >= 0`` (every frame) on the progress grid.

    The whitened SLSQP of :func:`fit_relevance_weights` (module docstring), for any objective
    of the relevance weights (the positions' DTW, :class:`PairwiseObjective`, or the
    orientations', :mod:`fwmg.orientation_fit`). Arguments as there; ``start`` is the
    ``time.perf_counter()`` the reported time counts from (default: now).
    """
    start = time.perf_counter() if start is None else start
    if not (np.isfinite(rcond) and 0.0 <= rcond < 1.0):
        raise FitError(f"rcond must be in [0, 1), got {rcond!r}.")
    grid_basis = rbf_basis(progress_grid(n_grid), n_basis, spread)  # (G, Q)
    U, S, Vt = np.linalg.svd(grid_basis, full_matrices=False)
    rank = max(1, int(np.sum(S > rcond * S[0])))
    U, S, Vt = U[:, :rank], S[:rank], Vt[:rank]  # (G, r), (r,), (r, Q)
    to_w = Vt.T / S  # (Q, r): w_k = to_w @ z_k
    n_free = objective.n_frames - 1
    shape = (n_basis,) if n_free == 1 else (n_free, n_basis)
    w_init = np.zeros(shape) if w0 is None else np.asarray(w0, dtype=np.float64)
    if w_init.shape != shape or not np.all(np.isfinite(w_init)):
        raise FitError(f"w0 must be a finite array of shape {shape}, got {w_init.shape}.")
    z_init = np.concatenate([S * (Vt @ w_k) for w_k in _as_rows(w_init)])  # ((K-1) r,)

    def to_weights(z: NDArray[np.float64]) -> NDArray[np.float64]:
        W = np.stack([to_w @ z_k for z_k in z.reshape(n_free, rank)])
        return W.reshape(shape)

    def grid_relevances(z: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """``[f_2, ..., f_K, f_1]`` on the grid (the constraint order)."""
        others = [U @ z_k for z_k in z.reshape(n_free, rank)]
        total = others[0]
        for f in others[1:]:
            total = total + f
        return [*others, 1.0 - total]

    w_init = to_weights(z_init)

    best: dict[str, Any] = {"value": np.inf, "z": z_init, "count": 0}

    def violation(z: NDArray[np.float64]) -> float:
        return float(max(0.0, -min(float(f.min()) for f in grid_relevances(z))))

    def fun(z: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        value, grad_w = objective.value_and_gradient(to_weights(z))
        best["count"] += 1
        if not np.isfinite(value):
            raise FitError("the fit objective became non-finite; check the demonstrations.")
        if value < best["value"] and violation(z) <= 1e-9:
            best["value"], best["z"] = value, z.copy()
        return value, np.concatenate([to_w.T @ g for g in _as_rows(grad_w)])

    blocks = np.kron(np.eye(n_free), U)  # (K-1) G x (K-1) r, block-diagonal
    constraint_jac = np.vstack([blocks, -np.hstack([U] * n_free)])
    constraints = {
        "type": "ineq",
        "fun": lambda z: np.concatenate(grid_relevances(z)),
        "jac": lambda z: constraint_jac,
    }
    initial_value = objective.value(w_init)
    with single_threaded_blas():
        result = minimize(
            fun,
            z_init,
            jac=True,
            method="SLSQP",
            constraints=[constraints],
            options={"maxiter": max_iter, "ftol": ftol},
        )
    z_best = best["z"] if np.isfinite(best["value"]) else np.asarray(result.x)
    w = to_weights(z_best)
    diagnostics = FitDiagnostics(
        objective=objective.value(w),
        initial_objective=initial_value,
        iterations=int(getattr(result, "nit", 0)),
        n_evaluations=int(best["count"]),
        time_s=time.perf_counter() - start,
        success=bool(result.success),
        message=str(result.message),
        n_pairs=objective.n_pairs,
        max_constraint_violation=violation(z_best),
        basis_rank=rank,
    )
    return w, diagnostics
