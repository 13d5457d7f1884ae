"""Gaussian products and Gaussian mixture regression for TP-GMM (Calinon 2016, sect. 3).

The reproduction half of :class:`fwmg.TPGMM`: task parameters of the frames, the product of
each component's per-frame Gaussians, and GMR conditioned on the input ``s``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from fwmg.frames import Frame

LOG_2PI = float(np.log(2.0 * np.pi))


def logsumexp(a: NDArray[np.float64], axis: int, keepdims: bool = False) -> NDArray[np.float64]:
    """``log sum exp`` along ``axis``, safe when every entry is -inf (a point no component has)."""
    peak = np.max(a, axis=axis, keepdims=True)
    peak = np.where(np.isfinite(peak), peak, 0.0)
    out = np.log(np.sum(np.exp(a - peak), axis=axis, keepdims=True)) + peak
    return out if keepdims else np.squeeze(out, axis=axis)


def task_parameters(frames: Sequence[Frame]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Task parameters ``A_j = blockdiag(1, R_j)`` (F, 4, 4) and ``b_j = (0, p_j)`` (F, 4)."""
    n = len(frames)
    A = np.zeros((n, 4, 4))
    A[:, 0, 0] = 1.0
    b = np.zeros((n, 4))
    for j, frame in enumerate(frames):
        A[j, 1:, 1:] = frame.A
        b[j, 1:] = frame.b
    return A, b


def world_gaussians(
    frames: Sequence[Frame], means: NDArray[np.float64], covariances: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each component's per-frame Gaussians (means (K, F, 4), covariances (K, F, 4, 4), in the
    frames' coordinates) in the world: ``A_j mu_kj + b_j`` and ``A_j Sigma_kj A_j^T``."""
    A, b = task_parameters(frames)
    means_world = np.einsum("fij,kfj->kfi", A, means) + b[None]
    return means_world, np.einsum("fia,kfab,fjb->kfij", A, covariances, A)


def product_of_gaussians(
    means: NDArray[np.float64], covariances: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Product of Gaussians over axis -2 of ``means``: ``N(mu, Sigma) ∝ prod_p N(mu_p, Sigma_p)``.

    ``Sigma = (sum_p Sigma_p^{-1})^{-1}``, ``mu = Sigma sum_p Sigma_p^{-1} mu_p``.

    Args:
        means: (..., P, D) means of the P factors.
        covariances: (..., P, D, D) their covariances (symmetric positive definite).

    Returns:
        mean (..., D) and covariance (..., D, D) of the normalised product.
    """
    precisions = np.linalg.inv(covariances)  # (..., P, D, D)
    precision = precisions.sum(axis=-3)  # (..., D, D)
    cov = np.linalg.inv(precision)
    cov = 0.5 * (cov + np.swapaxes(cov, -1, -2))
    info = np.einsum("...pij,...pj->...i", precisions, means)  # (..., D)
    mean = np.einsum("...ij,...j->...i", cov, info)
    return mean, cov


def gaussian_mixture_regression(
    priors: NDArray[np.float64],
    means: NDArray[np.float64],
    covariances: NDArray[np.float64],
    s: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """GMR: condition a Gaussian mixture over ``[s, y]`` on its first dimension ``s``.

    Args:
        priors: (K,) mixture weights.
        means: (K, D) component means, dimension 0 is the input ``s``.
        covariances: (K, D, D) component covariances.
        s: (T,) input values.

    Returns:
        mean (T, D-1) of ``y | s`` and its covariance (T, D-1, D-1) (law of total covariance
        over the components, Calinon 2016 eq. 17).
    """
    mu_s = means[:, 0]  # (K,)
    var_s = covariances[:, 0, 0]  # (K,)
    mu_y = means[:, 1:]  # (K, E)
    cov_ys = covariances[:, 1:, 0]  # (K, E)
    cov_yy = covariances[:, 1:, 1:]  # (K, E, E)
    with np.errstate(divide="ignore"):
        log_prior = np.log(priors)
    diff = s[:, None] - mu_s[None, :]  # (T, K)
    log_h = log_prior - 0.5 * (LOG_2PI + np.log(var_s) + diff**2 / var_s)
    h = np.exp(log_h - logsumexp(log_h, axis=1, keepdims=True))  # (T, K)
    cond_mean = mu_y[None] + cov_ys[None] * (diff / var_s)[:, :, None]  # (T, K, E)
    cond_cov = cov_yy - np.einsum("ki,kj->kij", cov_ys, cov_ys) / var_s[:, None, None]  # (K, E, E)
    mean = np.einsum("tk,tki->ti", h, cond_mean)
    second = np.einsum("tk,kij->tij", h, cond_cov) + np.einsum(
        "tk,tki,tkj->tij", h, cond_mean, cond_mean
    )
    cov = second - np.einsum("ti,tj->tij", mean, mean)
    cov = 0.5 * (cov + np.swapaxes(cov, -1, -2))
    return mean, cov


def reproduce(
    priors: NDArray[np.float64],
    means_world: NDArray[np.float64],
    covs_world: NDArray[np.float64],
    s: NDArray[np.float64],
    per_frame: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean path (N, 3) and covariances (N, 3, 3) at inputs ``s`` (N,) of a mixture whose
    components have world Gaussians per frame: means (K, F, 4), covariances (K, F, 4, 4).

    Default (the tutorial's TP-GMM): the product over frames of each component's Gaussians, then
    GMR. ``per_frame`` (TP-GMR): GMR in each frame, then the product over frames of the
    conditional Gaussians at each ``s``.
    """
    if not per_frame:
        means, covs = product_of_gaussians(means_world, covs_world)
        return gaussian_mixture_regression(priors, means, covs, s)
    per = [
        gaussian_mixture_regression(priors, means_world[:, j], covs_world[:, j], s)
        for j in range(means_world.shape[1])
    ]
    return product_of_gaussians(
        np.stack([m for m, _ in per], axis=1), np.stack([c for _, c in per], axis=1)
    )
