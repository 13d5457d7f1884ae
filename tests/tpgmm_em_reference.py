"""TP-GMM's EM in array form: the reference the compiled iterations of
:mod:`fwmg.baselines.tpgmm_em` are tested against (the form the library used before them).

Mahalanobis terms by the expanded ``vec(P) . vec(x x^T) - 2 (P mu) . x + mu^T P mu`` with
``P = Sigma^{-1}``, covariances from the second moments, the log-evidence by
:func:`fwmg.baselines.gmr.logsumexp`: other operations in another order than the loops, so an
agreement to rounding checks the maths and not a copy of it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from fwmg import Demonstration
from fwmg.baselines.gmr import LOG_2PI, logsumexp
from fwmg.baselines.tpgmm_em import initial_responsibilities, local_data


def outer_products(X: NDArray[np.float64]) -> NDArray[np.float64]:
    """(F, N, D * D) ``vec(x x^T)`` of every point."""
    return np.einsum("fni,fnj->fnij", X, X).reshape(*X.shape[:2], -1)


def log_likelihoods(
    X: NDArray[np.float64],
    XX: NDArray[np.float64],
    means: NDArray[np.float64],
    covariances: NDArray[np.float64],
    log_priors: NDArray[np.float64],
    reg: float,
) -> NDArray[np.float64]:
    """(K, N) ``log pi_k + sum_j [log N(X_j | mu_kj, Sigma_kj) - reg/2 tr Sigma_kj^{-1}]``."""
    K, F, D = means.shape
    chol = np.linalg.cholesky(covariances)
    precision = np.linalg.inv(covariances)
    precision = 0.5 * (precision + np.swapaxes(precision, -1, -2))
    p_mu = np.einsum("kfij,kfj->kfi", precision, means)
    quad = XX @ precision.reshape(K, F, D * D).transpose(1, 2, 0)
    cross = X @ p_mu.transpose(1, 2, 0)
    const = np.einsum("kfi,kfi->kf", p_mu, means)
    maha = quad - 2.0 * cross + const.T[:, None, :]
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=-2, axis2=-1)).sum(axis=-1)
    trace_precision = np.trace(precision, axis1=-2, axis2=-1)
    per_component = (D * LOG_2PI + log_det + reg * trace_precision).sum(axis=1)
    return np.asarray(log_priors[:, None] - 0.5 * (maha.sum(axis=0).T + per_component[:, None]))


def m_step(
    X: NDArray[np.float64],
    XX: NDArray[np.float64],
    resp: NDArray[np.float64],
    previous: tuple[NDArray[np.float64], NDArray[np.float64]],
    reg: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Priors (K,), means (K, F, D), covariances (K, F, D, D); a component without data keeps
    ``previous`` means and covariances."""
    F, N, D = X.shape
    K = resp.shape[0]
    Nk = resp.sum(axis=1)
    alive = Nk > 1e-12 * N
    safe_Nk = np.where(alive, Nk, 1.0)
    means = np.swapaxes(resp @ X, 0, 1) / safe_Nk[:, None, None]
    second = np.swapaxes(resp @ XX, 0, 1).reshape(K, F, D, D) / safe_Nk[:, None, None, None]
    covs = second - np.einsum("kfi,kfj->kfij", means, means)
    covs = 0.5 * (covs + np.swapaxes(covs, -1, -2)) + reg * np.eye(D)
    means[~alive] = previous[0][~alive]
    covs[~alive] = previous[1][~alive]
    return Nk / N, means, covs


def fit_em_reference(
    demos: Sequence[Demonstration],
    n_components: int,
    reg: float,
    init: str,
    seed: int | None,
    max_iter: int,
    tol: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], list[float]]:
    """Priors, world means, covariances and the log-likelihood history, as
    :func:`fwmg.baselines.tpgmm_em.fit_em` defines them."""
    X = local_data(demos)
    resp = initial_responsibilities(demos, X, n_components, init, seed)
    centre = X.mean(axis=1, keepdims=True)
    X = X - centre
    XX = outer_products(X)
    K, F, D = n_components, X.shape[0], X.shape[2]
    nothing = (np.zeros((K, F, D)), np.zeros((K, F, D, D)))
    priors, means, covs = m_step(X, XX, resp, nothing, reg)
    with np.errstate(divide="ignore"):
        log_lik = log_likelihoods(X, XX, means, covs, np.log(priors), reg)
    log_evidence = logsumexp(log_lik, axis=0, keepdims=True)
    history = [float(log_evidence.sum())]
    for _ in range(max_iter):
        resp = np.exp(log_lik - log_evidence)
        priors, means, covs = m_step(X, XX, resp, (means, covs), reg)
        with np.errstate(divide="ignore"):
            log_lik = log_likelihoods(X, XX, means, covs, np.log(priors), reg)
        log_evidence = logsumexp(log_lik, axis=0, keepdims=True)
        history.append(float(log_evidence.sum()))
        if history[-1] - history[-2] < tol * X.shape[1]:
            break
    return priors, means + np.swapaxes(centre, 0, 1), covs, history
