"""EM fitting of a TP-GMM (Calinon 2016, sect. 3): every demo point seen from every frame, a
mixture whose components have one Gaussian per frame, fitted by expectation-maximisation.

The fitting half of :class:`fwmg.TPGMM` (its docstring states the model and the regularised
likelihood).
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.cluster.vq import kmeans2

from fwmg.baselines.gmr import LOG_2PI, logsumexp, task_parameters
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


def outer_products(X: NDArray[np.float64]) -> NDArray[np.float64]:
    """(F, N, D * D) ``vec(x x^T)`` of every point: EM's sufficient statistics, computed
    once per fit so that both steps are matrix products over the points."""
    return np.einsum("fni,fnj->fnij", X, X).reshape(*X.shape[:2], -1)


def log_likelihoods(
    X: NDArray[np.float64],
    XX: NDArray[np.float64],
    means: NDArray[np.float64],
    covariances: NDArray[np.float64],
    log_priors: NDArray[np.float64],
    reg: float,
) -> NDArray[np.float64]:
    """(K, N) ``log pi_k + sum_j [log N(X_j | mu_kj, Sigma_kj) - reg/2 tr Sigma_kj^{-1}]``.

    ``X`` (F, N, D) centred frame-local data, ``XX`` its :func:`outer_products`. The Mahalanobis
    term is ``vec(P) . vec(x x^T) - 2 (P mu) . x + mu^T P mu`` with ``P = Sigma^{-1}``.
    """
    K, F, D = means.shape
    chol = np.linalg.cholesky(covariances)  # (K, F, D, D)
    precision = np.linalg.inv(covariances)
    precision = 0.5 * (precision + np.swapaxes(precision, -1, -2))
    p_mu = np.einsum("kfij,kfj->kfi", precision, means)  # (K, F, D)
    quad = XX @ precision.reshape(K, F, D * D).transpose(1, 2, 0)  # (F, N, K)
    cross = X @ p_mu.transpose(1, 2, 0)  # (F, N, K)
    const = np.einsum("kfi,kfi->kf", p_mu, means)  # (K, F)
    maha = quad - 2.0 * cross + const.T[:, None, :]  # (F, N, K)
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=-2, axis2=-1)).sum(axis=-1)  # (K, F)
    trace_precision = np.trace(precision, axis1=-2, axis2=-1)  # (K, F)
    per_component = (D * LOG_2PI + log_det + reg * trace_precision).sum(axis=1)  # (K,)
    return np.asarray(log_priors[:, None] - 0.5 * (maha.sum(axis=0).T + per_component[:, None]))


def m_step(
    X: NDArray[np.float64],
    XX: NDArray[np.float64],
    resp: NDArray[np.float64],
    previous: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
    reg: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Priors (K,), means (K, F, D), covariances (K, F, D, D) from responsibilities (K, N).

    ``Sigma = E_r[x x^T] - mu mu^T + reg I`` from the sufficient statistics (``X`` is
    centred per frame, so the subtraction loses no meaningful precision).
    """
    F, N, D = X.shape
    K = resp.shape[0]
    Nk = resp.sum(axis=1)  # (K,)
    alive = Nk > 1e-12 * N
    safe_Nk = np.where(alive, Nk, 1.0)
    means = np.swapaxes(resp @ X, 0, 1) / safe_Nk[:, None, None]  # (K, F, D)
    second = np.swapaxes(resp @ XX, 0, 1).reshape(K, F, D, D) / safe_Nk[:, None, None, None]
    covs = second - np.einsum("kfi,kfj->kfij", means, means)
    covs = 0.5 * (covs + np.swapaxes(covs, -1, -2)) + reg * np.eye(D)
    if not np.all(alive):
        # A component nobody is responsible for keeps its old Gaussians with prior 0: it no
        # longer contributes to the likelihood, so the objective is unchanged by it.
        if previous is None:
            raise FitError(
                f"initialisation left {int(np.sum(~alive))} of {len(alive)} "
                "components without data; use fewer components or init='kbins'."
            )
        means[~alive] = previous[0][~alive]
        covs[~alive] = previous[1][~alive]
    return Nk / N, means, covs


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
    initial = initial_responsibilities(demos, X, n_components, init, seed)
    centre = X.mean(axis=1, keepdims=True)  # (F, 1, D); the objective is shift-invariant
    X = X - centre
    XX = outer_products(X)
    N = X.shape[1]
    priors, means, covs = m_step(X, XX, initial, None, reg)
    with np.errstate(divide="ignore"):
        log_lik = log_likelihoods(X, XX, means, covs, np.log(priors), reg)
    # Each point's log-evidence (1, N) serves twice: the objective now, the E-step next.
    log_evidence = logsumexp(log_lik, axis=0, keepdims=True)
    history = [float(log_evidence.sum())]
    converged = False
    n_iter = 0
    while n_iter < max_iter:
        resp = np.exp(log_lik - log_evidence)
        priors, means, covs = m_step(X, XX, resp, (means, covs), reg)
        n_iter += 1
        with np.errstate(divide="ignore"):
            log_lik = log_likelihoods(X, XX, means, covs, np.log(priors), reg)
        log_evidence = logsumexp(log_lik, axis=0, keepdims=True)
        history.append(float(log_evidence.sum()))
        if history[-1] - history[-2] < tol * N:
            converged = True
            break
    means = means + np.swapaxes(centre, 0, 1)
    if not np.all(np.isfinite(means)) or not np.all(np.isfinite(covs)):
        raise FitError("EM produced non-finite parameters; the demonstrations may be degenerate.")
    diagnostics = EMDiagnostics(
        loglik_history=np.asarray(history),
        n_iter=n_iter,
        converged=converged,
        time_s=_time.perf_counter() - t0,
    )
    return priors, means, covs, diagnostics
