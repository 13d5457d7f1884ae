"""EM fitting of a TP-GMM (Calinon 2016, sect. 3): every demo point seen from every frame, a
mixture whose components have one Gaussian per frame, fitted by expectation-maximisation.

The fitting half of :class:`fwmg.TPGMM` (its docstring states the model and the regularised
likelihood).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.cluster.vq import kmeans2

from fwmg.baselines.gmr import LOG_2PI, task_parameters
from fwmg.errors import FitError
from fwmg.trajectory import Demonstration


@dataclass(frozen=True)
class EMDiagnostics:
    """What one EM run did.

    Attributes:
        loglik_history: (n_iter + 1,) regularised log-likelihood of the training data (see
            ``TPGMM``), first entry at the initialisation, one more after each M-step.
            EM guarantees it never decreases.
        n_iter: number of EM iterations (M-steps) run.
        converged: whether the mean per-point improvement fell below ``tol`` before ``max_iter``.
        time_s: wall time of ``fit``, seconds.
    """

    loglik_history: NDArray[np.float64]
    n_iter: int
    converged: bool
    time_s: float


def local_data(demos: Sequence[Demonstration]) -> NDArray[np.float64]:
    """(F, N, 4) every demo point ``[s, x]`` in every frame's coordinates."""
    blocks = []
    for demo in demos:
        T = len(demo)
        xi = np.empty((T, 4))
        xi[:, 0] = np.linspace(0.0, 1.0, T)
        xi[:, 1:] = demo.positions
        A, b = task_parameters(demo.frames)
        # A^{-1} = A^T for blockdiag(1, R): row-vector form (xi - b) A.
        blocks.append(np.einsum("ftj,fji->fti", xi[None] - b[:, None, :], A))
    return np.concatenate(blocks, axis=1)


def initial_responsibilities(
    demos: Sequence[Demonstration], X: NDArray[np.float64], K: int, init: str, seed: int | None
) -> NDArray[np.float64]:
    N = X.shape[1]
    if init == "kbins":
        labels = np.concatenate(
            [np.minimum((np.arange(len(d)) * K) // len(d), K - 1) for d in demos]
        )
    else:
        features = np.concatenate(list(X), axis=1)  # (N, F * D)
        scale = features.std(axis=0)
        features = features / np.where(scale > 0, scale, 1.0)
        rng = np.random.default_rng(seed)
        _, labels = kmeans2(features, K, minit="++", seed=rng)
    resp = np.zeros((K, N))
    resp[labels, np.arange(N)] = 1.0
    return resp


# --- the EM iterations, compiled ---------------------------------------------------------------
# Loops instead of array expressions: at K <= 10 components, F = 2 frames and D = 4, the array
# calls' overhead was most of an iteration's time (about 5x slower; tests/tpgmm_em_reference.py
# keeps the array form as the reference the loops are tested against).


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"reassoc", "contract"})
def _m_step(
    Xt: NDArray[np.float64],
    resp: NDArray[np.float64],
    reg: float,
    priors: NDArray[np.float64],
    means: NDArray[np.float64],
    covs: NDArray[np.float64],
) -> int:
    """M-step in place: priors ``N_k / N`` (K,), means (K, F, D) and covariances
    ``Sigma = E_r[x x^T] - mu mu^T + reg I`` (K, F, D, D) from the responsibilities (K, N) and
    the centred frame-local data ``Xt`` (F, D, N).

    ``Xt`` is centred per frame, so the subtraction loses no meaningful precision. A component
    nobody is responsible for keeps its old Gaussians with prior 0: it no longer contributes to
    the likelihood, so the objective is unchanged by it. Returns the number of such components.
    """
    F, D, N = Xt.shape
    K = resp.shape[0]
    dead = 0
    rx = np.empty(N)
    for k in range(K):
        r = resp[k]
        nk = 0.0
        for n in range(N):
            nk += r[n]
        priors[k] = nk / N
        if not nk > 1e-12 * N:
            dead += 1
            continue
        for f in range(F):
            for i in range(D):
                xi = Xt[f, i]
                s = 0.0
                for n in range(N):
                    rx[n] = r[n] * xi[n]
                    s += rx[n]
                means[k, f, i] = s / nk
                for j in range(i + 1):
                    xj = Xt[f, j]
                    s = 0.0
                    for n in range(N):
                        s += rx[n] * xj[n]
                    covs[k, f, i, j] = s / nk
            for i in range(D):
                for j in range(i + 1):
                    c = covs[k, f, i, j] - means[k, f, i] * means[k, f, j]
                    covs[k, f, i, j] = c
                    covs[k, f, j, i] = c
                covs[k, f, i, i] += reg
    return dead


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"reassoc", "contract"})
def _log_likelihoods(
    Xt: NDArray[np.float64],
    priors: NDArray[np.float64],
    means: NDArray[np.float64],
    covs: NDArray[np.float64],
    reg: float,
    out: NDArray[np.float64],
) -> bool:
    """``out`` (K, N) = ``log pi_k + sum_j [log N(X_j | mu_kj, Sigma_kj) - reg/2 tr Sigma_kj^{-1}]``
    for centred frame-local data ``Xt`` (F, D, N).

    With ``Sigma = L L^T`` (Cholesky), the Mahalanobis term is ``|L^{-1} (x - mu)|^2``, the log
    determinant ``2 sum log L_ii`` and ``tr Sigma^{-1} = |L^{-1}|_F^2``. Returns False (and
    stops) at a covariance that is not positive definite.
    """
    F, D, N = Xt.shape
    K = means.shape[0]
    L = np.empty((D, D))
    Linv = np.empty((D, D))
    z = np.empty(N)
    for k in range(K):
        row = out[k]
        row[:] = 0.0
        constant = 0.0
        for f in range(F):
            L[:] = 0.0  # Cholesky factor (lower) of the covariance, then its inverse
            for i in range(D):
                for j in range(i + 1):
                    s = covs[k, f, i, j]
                    for m in range(j):
                        s -= L[i, m] * L[j, m]
                    if i == j:
                        if not s > 0.0:
                            return False
                        L[i, i] = math.sqrt(s)
                    else:
                        L[i, j] = s / L[j, j]
            Linv[:] = 0.0
            trace_precision = 0.0
            log_det = 0.0
            for i in range(D):
                log_det += 2.0 * math.log(L[i, i])
                Linv[i, i] = 1.0 / L[i, i]
                for j in range(i):
                    s = 0.0
                    for m in range(j, i):
                        s -= L[i, m] * Linv[m, j]
                    Linv[i, j] = s / L[i, i]
                for j in range(i + 1):
                    trace_precision += Linv[i, j] * Linv[i, j]
            constant += D * LOG_2PI + log_det + reg * trace_precision
            for i in range(D):  # z = row i of L^{-1} (x - mu), for every point at once
                z[:] = 0.0
                for j in range(i + 1):
                    a = Linv[i, j]
                    mu = means[k, f, j]
                    xj = Xt[f, j]
                    for n in range(N):
                        z[n] += a * (xj[n] - mu)
                for n in range(N):
                    row[n] += z[n] * z[n]
        log_prior = math.log(priors[k]) if priors[k] > 0.0 else -math.inf
        for n in range(N):
            row[n] = log_prior - 0.5 * (row[n] + constant)
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _log_evidence(log_lik: NDArray[np.float64], resp: NDArray[np.float64]) -> float:
    """Each point's responsibilities ``resp`` (K, N) from ``log_lik`` (K, N), and the sum of
    the points' log-evidences ``log sum_k exp(log_lik)``; a point whose entries are all -inf
    has evidence -inf (and NaN responsibilities, as the array form gives)."""
    K, N = log_lik.shape
    peak = np.full(N, -math.inf)
    for k in range(K):
        for n in range(N):
            peak[n] = max(peak[n], log_lik[k, n])
    for n in range(N):
        if not math.isfinite(peak[n]):
            peak[n] = 0.0
    total = np.zeros(N)
    for k in range(K):
        for n in range(N):
            e = math.exp(log_lik[k, n] - peak[n])
            resp[k, n] = e
            total[n] += e
    evidence = 0.0
    for n in range(N):
        evidence += math.log(total[n]) + peak[n]
    for k in range(K):
        for n in range(N):
            resp[k, n] /= total[n]
    return evidence


_EMPTY_COMPONENT = -1
"""Status of :func:`_em_iterations`: the initialisation left a component without data."""

_NOT_POSITIVE_DEFINITE = -2
"""Status of :func:`_em_iterations`: a covariance was not positive definite."""


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _em_iterations(
    Xt: NDArray[np.float64],
    resp: NDArray[np.float64],
    reg: float,
    max_iter: int,
    tol: float,
) -> tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int, bool
]:
    """EM from the initial responsibilities ``resp`` (K, N; overwritten) on the centred
    frame-local data ``Xt`` (F, D, N).

    Returns priors (K,), means (K, F, D), covariances (K, F, D, D), the log-likelihood history,
    a status (the number of iterations run, or :data:`_EMPTY_COMPONENT` /
    :data:`_NOT_POSITIVE_DEFINITE`) and whether the mean per-point gain fell below ``tol``.
    """
    F, D, N = Xt.shape
    K = resp.shape[0]
    priors = np.zeros(K)
    means = np.zeros((K, F, D))
    covs = np.zeros((K, F, D, D))
    history = np.empty(min(max_iter, 255) + 1)  # grown as needed: max_iter may be huge
    log_lik = np.empty((K, N))
    if _m_step(Xt, resp, reg, priors, means, covs) > 0:
        return priors, means, covs, history[:0], _EMPTY_COMPONENT, False
    if not _log_likelihoods(Xt, priors, means, covs, reg, log_lik):
        return priors, means, covs, history[:0], _NOT_POSITIVE_DEFINITE, False
    history[0] = _log_evidence(log_lik, resp)
    n_iter = 0
    converged = False
    while n_iter < max_iter:
        _m_step(Xt, resp, reg, priors, means, covs)
        n_iter += 1
        if not _log_likelihoods(Xt, priors, means, covs, reg, log_lik):
            return priors, means, covs, history[:n_iter], _NOT_POSITIVE_DEFINITE, False
        if n_iter == len(history):
            longer = np.empty(2 * len(history))
            longer[:n_iter] = history
            history = longer
        history[n_iter] = _log_evidence(log_lik, resp)
        if history[n_iter] - history[n_iter - 1] < tol * N:
            converged = True
            break
    return priors, means, covs, history[: n_iter + 1].copy(), n_iter, converged


def fit_em(
    demos: list[Demonstration],
    n_components: int,
    reg: float,
    init: str,
    seed: int | None,
    max_iter: int,
    tol: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], EMDiagnostics]:
    """EM with ``n_components`` and ``reg`` on ``demos`` (see :class:`fwmg.TPGMM`).

    Returns:
        Priors (K,), world means (K, F, D), covariances (K, F, D, D) and the run's
        :class:`EMDiagnostics`.
    """
    t0 = _time.perf_counter()
    longest = max(len(d) for d in demos)
    if longest < n_components:
        raise FitError(
            f"n_components={n_components} exceeds the number of points of the longest "
            f"demonstration ({longest}); k-bins needs at least one point per component, so "
            f"use n_components <= {longest}."
        )
    X = local_data(demos)  # (F, N, D)
    resp = initial_responsibilities(demos, X, n_components, init, seed)
    centre = X.mean(axis=1, keepdims=True)  # (F, 1, D); the objective is shift-invariant
    Xt = np.ascontiguousarray(np.swapaxes(X - centre, 1, 2))  # (F, D, N): points innermost
    priors, means, covs, history, status, converged = _em_iterations(
        Xt, resp, float(reg), int(max_iter), float(tol)
    )
    if status == _EMPTY_COMPONENT:
        empty = int(np.count_nonzero(~(priors > 1e-12)))  # _m_step: N_k > 1e-12 N
        raise FitError(
            f"initialisation left {empty} of {n_components} components without data; use "
            "fewer components or init='kbins'."
        )
    if status == _NOT_POSITIVE_DEFINITE:
        raise FitError(
            f"EM met a covariance that is not positive definite (reg={reg}); the "
            "demonstrations may be degenerate: use a larger reg."
        )
    means = means + np.swapaxes(centre, 0, 1)
    if not np.all(np.isfinite(means)) or not np.all(np.isfinite(covs)):
        raise FitError("EM produced non-finite parameters; the demonstrations may be degenerate.")
    diagnostics = EMDiagnostics(
        loglik_history=history,
        n_iter=status,
        converged=converged,
        time_s=_time.perf_counter() - t0,
    )
    return priors, means, covs, diagnostics
