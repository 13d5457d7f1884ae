"""Task-parameterised Gaussian mixture model (TP-GMM) with Gaussian mixture regression (GMR).

The paper's baseline, following S. Calinon, "A tutorial on task-parameterized movement
learning and retrieval", Intelligent Service Robotics 9(1), 2016 (sect. 3 and the
``demo_TPGMM01`` / ``demo_TPGMR01`` reproduction scheme).

Data point ``xi = [s, x, y, z]`` (D = 4). Each task frame ``j`` with rotation ``R_j`` and origin
``p_j`` becomes the task parameters ``A_j = blockdiag(1, R_j)`` (4, 4), ``b_j = (0, p_j)`` (4,),
so every demo is seen from every frame as ``X_j = A_j^{-1} (xi - b_j)``. A mixture of ``K``
components has one prior ``pi_k`` shared by the frames and one Gaussian
``N(mu_kj, Sigma_kj)`` per component and frame; the likelihood of a point under component ``k``
is the product over frames ``prod_j N(X_j | mu_kj, Sigma_kj)``.

Reproduction in new frames: each component's per-frame Gaussian is mapped to the world,
``N(A_j mu_kj + b_j, A_j Sigma_kj A_j^T)``, the frames are fused by a product of Gaussians, and
GMR conditions the fused mixture on ``s`` to give the mean path and its covariances.
"""

from __future__ import annotations

import os
import time as _time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.cluster.vq import kmeans2

from fwmg.errors import (
    FitError,
    InvalidDemonstrationError,
    InvalidTrajectoryError,
    ModelFileError,
    NotFittedError,
    SingleDemoWarning,
)
from fwmg.frames import Frame
from fwmg.generator import DEFAULT_ROTATION_WEIGHT, situation_distance
from fwmg.methods import check_demonstrations
from fwmg.model_io import demonstration_from_state, demonstration_state, load_state, save_state
from fwmg.orientation import slerp_orientations
from fwmg.progress import progress_index
from fwmg.selection import DEFAULT_MAX_FOLDS, Selection, select_parameters
from fwmg.trajectory import MIN_PATH_LENGTH, Demonstration, Trajectory

if TYPE_CHECKING:
    from typing_extensions import Self

_LOG_2PI = float(np.log(2.0 * np.pi))

AUTO = "auto"
"""Value of ``n_components`` / ``reg`` meaning: choose it from the training demos."""

MODEL_KIND = "fwmg-tpgmm"
MODEL_VERSION = 1


@dataclass(frozen=True)
class TPGMMTuning:
    """The grid and the cross-validation that choose TP-GMM's ``"auto"`` parameters.

    The criterion is :func:`fwmg.selection.select_parameters` (mean held-out J_DTW, leave-one-
    out for up to ``max_folds`` demos); see ``docs/baseline_tuning.md`` for why.

    Attributes:
        reg: candidate regularisations, (units of s and metres)^2, tried largest first (so a
            tie goes to the smoother model).
        n_components: candidate numbers of components, tried smallest first.
        max_folds: at most this many folds (:func:`fwmg.selection.fold_indices`).
        tol: EM tolerance of the candidate fits (per point; looser than the final fit's: an
            early stop that changes the reproduced path by far less than the differences
            between candidates, and keeps tuning near a second on 9 demos).
    """

    reg: tuple[float, ...] = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
    n_components: tuple[int, ...] = (3, 4, 5, 6, 7, 8, 9, 10)
    max_folds: int = DEFAULT_MAX_FOLDS
    tol: float = 1e-4

    def __post_init__(self) -> None:
        if not self.reg or not all(np.isfinite(r) and r > 0 for r in self.reg):
            raise FitError(f"tuning reg grid must be finite positive numbers, got {self.reg}.")
        if not self.n_components or not all(int(k) >= 1 for k in self.n_components):
            raise FitError(
                f"tuning n_components grid must be positive integers, got {self.n_components}."
            )
        if int(self.max_folds) < 2:
            raise FitError(f"tuning max_folds must be >= 2, got {self.max_folds}.")
        if not (np.isfinite(self.tol) and self.tol >= 0):
            raise FitError(f"tuning tol must be finite and >= 0, got {self.tol}.")

    def candidates(self, n_components: int | str, reg: float | str) -> list[dict[str, int | float]]:
        """Grid points, ``n_components`` outer, ``reg`` inner; a fixed value is kept fixed."""
        ks = self.n_components if n_components == AUTO else (int(n_components),)
        regs = self.reg if reg == AUTO else (float(reg),)
        return [{"n_components": int(k), "reg": float(r)} for k in ks for r in regs]


DEFAULT_TUNING = TPGMMTuning()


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


def _logsumexp(a: NDArray[np.float64], axis: int, keepdims: bool = False) -> NDArray[np.float64]:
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
    log_h = log_prior - 0.5 * (_LOG_2PI + np.log(var_s) + diff**2 / var_s)
    h = np.exp(log_h - _logsumexp(log_h, axis=1, keepdims=True))  # (T, K)
    cond_mean = mu_y[None] + cov_ys[None] * (diff / var_s)[:, :, None]  # (T, K, E)
    cond_cov = cov_yy - np.einsum("ki,kj->kij", cov_ys, cov_ys) / var_s[:, None, None]  # (K, E, E)
    mean = np.einsum("tk,tki->ti", h, cond_mean)
    second = np.einsum("tk,kij->tij", h, cond_cov) + np.einsum(
        "tk,tki,tkj->tij", h, cond_mean, cond_mean
    )
    cov = second - np.einsum("ti,tj->tij", mean, mean)
    cov = 0.5 * (cov + np.swapaxes(cov, -1, -2))
    return mean, cov


class TPGMM:
    """TP-GMM over ``[s, x, y, z]`` with GMR reproduction (Calinon 2016).

    Input variable: ``s`` is normalised time, ``s_t = t / (T_m - 1)`` for sample ``t`` of a
    demo with ``T_m`` samples, so ``s`` runs over [0, 1] in every demo whatever its length or
    timing. The progress index (arc length) was the alternative; it was not chosen because at
    reproduction the input of GMR must be known before the path exists: ``s`` is simply
    ``linspace(0, 1, n_steps)`` for any new situation, whereas a progress index would need a
    reference path in the new situation (which is what TP-GMM is supposed to produce). Demos of
    different lengths or speeds are aligned by ``s`` only up to their timing, which is the
    standard TP-GMM behaviour.

    Regularisation: every M-step covariance is ``Sigma = S / N_k + reg I`` (Calinon's
    ``diagRegFact``), so singular data (a straight or constant demo, identical demos) never
    gives a singular covariance or NaN. This M-step is the exact maximiser of the regularised
    log-likelihood ``sum_n log sum_k pi_k prod_j N(X_jn | mu_kj, Sigma_kj)
    exp(-reg/2 tr Sigma_kj^{-1})``: that objective is what EM maximises here (E-step
    responsibilities include the same factor), what ``loglik_history`` records, and it never
    decreases; for ``reg -> 0`` it is the plain log-likelihood.

    Args:
        n_components: number of Gaussian components K (the paper uses 6), or ``"auto"``:
            chosen at fit time from the training demos by ``tuning``.
        reg: covariance regularisation added to the diagonal, (units of s and metres)^2; > 0;
            or ``"auto"`` (chosen like ``n_components``; the paper leaves it at 1e-6).
        tol: stop when the log-likelihood improves by less than ``tol`` per data point.
        max_iter: cap on EM iterations.
        n_frames: number of task frames every demo must carry (frame 1 start, frame 2 end).
        init: ``"kbins"`` (deterministic: K equal time bins per demo, Calinon's default) or
            ``"kmeans"`` (k-means++ on the frame-local data, seeded by ``seed``).
        seed: seed of the ``"kmeans"`` initialisation; the model is a deterministic function
            of the demos, the parameters and this seed.
        reproduction: ``"joint"`` (default, the tutorial's TP-GMM: product of each component's
            Gaussians over the frames, then GMR) or ``"per-frame"`` (TP-GMR: GMR in each frame,
            then the product of the conditionals). With few, spread demos EM often makes
            components with strong ``s``-position correlations in one frame, and ``"joint"``
            then lets that frame bend the fused path; ``"per-frame"`` is more robust there.
        orientation: TP-GMM models positions only. With ``"slerp"`` and demos that have
            orientations, generated trajectories get the paper's orientation rule
            (:func:`fwmg.orientation.slerp_orientations`: the grasp orientation of the training
            demo nearest to the new situation, carried with frame 1, slerped over the
            generated path's progress index to its final orientation carried with frame 2), so
            the baseline can be executed like the other methods; None: no orientations.
        tuning: grid and folds used for the ``"auto"`` parameters (unused without them).

    Attributes (after fit):
        selection: the :class:`fwmg.Selection` made on the training demos, or None when
            ``n_components`` and ``reg`` were both given.
    """

    def __init__(
        self,
        n_components: int | Literal["auto"] = 6,
        reg: float | Literal["auto"] = 1e-6,
        tol: float = 1e-6,
        max_iter: int = 200,
        n_frames: int = 2,
        init: Literal["kbins", "kmeans"] = "kbins",
        seed: int = 0,
        reproduction: Literal["joint", "per-frame"] = "joint",
        orientation: Literal["slerp"] | None = "slerp",
        tuning: TPGMMTuning = DEFAULT_TUNING,
    ) -> None:
        if n_components != AUTO and (isinstance(n_components, str) or int(n_components) < 1):
            raise FitError(
                f"n_components must be a positive integer or 'auto', got {n_components!r}."
            )
        if reg != AUTO and (isinstance(reg, str) or not (np.isfinite(reg) and float(reg) > 0)):
            raise FitError(f"reg must be a finite positive number or 'auto', got {reg!r}.")
        if not isinstance(tuning, TPGMMTuning):
            raise FitError(f"tuning must be a fwmg.TPGMMTuning, got {type(tuning).__name__}.")
        if not (np.isfinite(tol) and tol >= 0):
            raise FitError(f"tol must be finite and >= 0, got {tol}.")
        if int(max_iter) < 0:
            raise FitError(f"max_iter must be >= 0, got {max_iter}.")
        if int(n_frames) < 1:
            raise FitError(f"n_frames must be >= 1, got {n_frames}.")
        if init not in ("kbins", "kmeans"):
            raise FitError(f"init must be 'kbins' or 'kmeans', got {init!r}.")
        if reproduction not in ("joint", "per-frame"):
            raise FitError(f"reproduction must be 'joint' or 'per-frame', got {reproduction!r}.")
        if orientation not in ("slerp", None):
            raise FitError(f"orientation must be 'slerp' or None, got {orientation!r}.")
        self.n_components: int | Literal["auto"] = (
            AUTO if n_components == AUTO else int(n_components)
        )
        self.reg: float | Literal["auto"] = AUTO if reg == AUTO else float(reg)
        self.tuning = tuning
        self.tol = float(tol)
        self.max_iter = int(max_iter)
        self.n_frames = int(n_frames)
        self.init = init
        self.seed = int(seed)
        self.reproduction = reproduction
        self.orientation = orientation
        self._demos: list[Demonstration] = []
        self._priors: NDArray[np.float64] | None = None
        self._means: NDArray[np.float64] | None = None
        self._covariances: NDArray[np.float64] | None = None
        self._diagnostics: EMDiagnostics | None = None
        self._mean_length = 0
        self._mean_duration: float | None = None
        self._fitted_n_components = 0
        self._fitted_reg = 0.0
        self._selection: Selection | None = None

    def __repr__(self) -> str:
        return (
            f"TPGMM(n_components={self.n_components!r}, reg={self.reg!r}, tol={self.tol:g}, "
            f"max_iter={self.max_iter}, n_frames={self.n_frames}, init={self.init!r}, "
            f"seed={self.seed}, reproduction={self.reproduction!r}, orientation={self.orientation!r})"
        )

    # -- fitted parameters -------------------------------------------------------------------

    def _require_fitted(self) -> None:
        if self._priors is None:
            raise NotFittedError("TPGMM is not fitted; call fit(demos) before using the model.")

    @property
    def priors(self) -> NDArray[np.float64]:
        """(K,) component priors."""
        self._require_fitted()
        assert self._priors is not None
        return self._priors

    @property
    def means(self) -> NDArray[np.float64]:
        """(K, F, 4) component means in each frame's coordinates, ``[s, x, y, z]``."""
        self._require_fitted()
        assert self._means is not None
        return self._means

    @property
    def covariances(self) -> NDArray[np.float64]:
        """(K, F, 4, 4) component covariances in each frame's coordinates."""
        self._require_fitted()
        assert self._covariances is not None
        return self._covariances

    @property
    def diagnostics(self) -> EMDiagnostics:
        self._require_fitted()
        assert self._diagnostics is not None
        return self._diagnostics

    @property
    def selection(self) -> Selection | None:
        """The choice of the ``"auto"`` parameters on the training demos (None if none)."""
        self._require_fitted()
        return self._selection

    @property
    def fitted_n_components(self) -> int:
        """Number of components of the fitted mixture (the chosen one for ``"auto"``)."""
        self._require_fitted()
        return self._fitted_n_components

    @property
    def fitted_reg(self) -> float:
        """Regularisation of the fitted mixture (the chosen one for ``"auto"``)."""
        self._require_fitted()
        return self._fitted_reg

    def settings(self) -> dict[str, Any]:
        """JSON-safe fitted settings for result rows: K, reg and how they were set."""
        return {
            "n_components": self.fitted_n_components,
            "reg": self.fitted_reg,
            "tuning": "fixed" if self.selection is None else self.selection.criterion,
        }

    @property
    def loglik_history(self) -> NDArray[np.float64]:
        """(n_iter + 1,) regularised log-likelihood after initialisation and each iteration."""
        return self.diagnostics.loglik_history

    @property
    def default_n_steps(self) -> int:
        """Length of generated trajectories when ``n_steps`` is not given: mean demo length."""
        self._require_fitted()
        return self._mean_length

    # -- EM ----------------------------------------------------------------------------------

    def _local_data(self, demos: Sequence[Demonstration]) -> NDArray[np.float64]:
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

    @staticmethod
    def _outer(X: NDArray[np.float64]) -> NDArray[np.float64]:
        """(F, N, D * D) ``vec(x x^T)`` of every point: EM's sufficient statistics, computed
        once per fit so that both steps are matrix products over the points."""
        return np.einsum("fni,fnj->fnij", X, X).reshape(*X.shape[:2], -1)

    def _log_likelihoods(
        self,
        X: NDArray[np.float64],
        XX: NDArray[np.float64],
        means: NDArray[np.float64],
        covariances: NDArray[np.float64],
        log_priors: NDArray[np.float64],
        reg: float,
    ) -> NDArray[np.float64]:
        """(K, N) ``log pi_k + sum_j [log N(X_j | mu_kj, Sigma_kj) - reg/2 tr Sigma_kj^{-1}]``.

        ``X`` (F, N, D) centred frame-local data, ``XX`` its :meth:`_outer`. The Mahalanobis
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
        per_component = (D * _LOG_2PI + log_det + reg * trace_precision).sum(axis=1)  # (K,)
        return np.asarray(log_priors[:, None] - 0.5 * (maha.sum(axis=0).T + per_component[:, None]))

    def _m_step(
        self,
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

    def _initial_responsibilities(
        self, demos: Sequence[Demonstration], X: NDArray[np.float64], K: int
    ) -> NDArray[np.float64]:
        N = X.shape[1]
        if self.init == "kbins":
            labels = np.concatenate(
                [np.minimum((np.arange(len(d)) * K) // len(d), K - 1) for d in demos]
            )
        else:
            features = np.concatenate(list(X), axis=1)  # (N, F * D)
            scale = features.std(axis=0)
            features = features / np.where(scale > 0, scale, 1.0)
            rng = np.random.default_rng(self.seed)
            _, labels = kmeans2(features, K, minit="++", seed=rng)
        resp = np.zeros((K, N))
        resp[labels, np.arange(N)] = 1.0
        return resp

    def fit(self, demos: Sequence[Demonstration]) -> TPGMM:
        """Fit the mixture by EM jointly over the frames.

        ``"auto"`` parameters are first chosen on ``demos`` by cross-validated J_DTW over
        ``tuning``'s grid (:func:`fwmg.selection.select_parameters`; recorded in
        ``selection``), then the mixture is fitted on all of ``demos`` with the choice.

        Args:
            demos: demonstrations with exactly ``n_frames`` task frames each; their lengths may
                differ (each is mapped to ``s`` in [0, 1]).

        Returns:
            self, fitted.

        Raises:
            InvalidDemonstrationError: a demo is not a Demonstration or has the wrong frames.
            FitError: no demos, more components than points in the longest demo, or
                ``"auto"`` with fewer than 2 demos.

        Warns:
            SingleDemoWarning: ``demos`` holds one demonstration (allowed: a leave-one-out fold
                of two demos trains on one).
        """
        t0 = _time.perf_counter()
        demos = check_demonstrations(demos, "TP-GMM", self.n_frames)
        if len(demos) == 1:
            warnings.warn(
                "TP-GMM fitted on a single demonstration: the mixture only encodes that demo, "
                "and its spread (what the product of frames weighs) is the regularisation alone. "
                "Give at least 2 demos to learn which frame matters when.",
                SingleDemoWarning,
                stacklevel=2,
            )
        selection = None
        n_components, reg = self.n_components, self.reg
        if AUTO in (n_components, reg):
            selection = self.select(demos)
            n_components = int(selection.chosen["n_components"])
            reg = float(selection.chosen["reg"])
        assert not isinstance(n_components, str) and not isinstance(reg, str)
        self._fit_em(demos, n_components, reg)
        self._selection = selection
        assert self._diagnostics is not None
        self._diagnostics = EMDiagnostics(
            loglik_history=self._diagnostics.loglik_history,
            n_iter=self._diagnostics.n_iter,
            converged=self._diagnostics.converged,
            time_s=_time.perf_counter() - t0,
        )
        return self

    def select(self, demos: Sequence[Demonstration]) -> Selection:
        """Choose the ``"auto"`` parameters on ``demos`` alone (does not fit this model).

        Each candidate is this model with the candidate's ``n_components`` and ``reg``,
        ``tuning.tol`` and no orientations (they do not enter J_DTW).
        """
        demos = check_demonstrations(demos, "TP-GMM", self.n_frames)
        tuning = self.tuning

        def build(params: dict[str, Any]) -> TPGMM:
            return TPGMM(
                n_components=int(params["n_components"]),
                reg=float(params["reg"]),
                tol=tuning.tol,
                max_iter=self.max_iter,
                n_frames=self.n_frames,
                init=self.init,
                seed=self.seed,
                reproduction=self.reproduction,
                orientation=None,
            )

        with warnings.catch_warnings():  # folds of two demos train on one, by design
            warnings.simplefilter("ignore", SingleDemoWarning)
            return select_parameters(
                build,  # type: ignore[arg-type]
                demos,
                tuning.candidates(self.n_components, self.reg),
                tuning.max_folds,
            )

    def _fit_em(self, demos: list[Demonstration], n_components: int, reg: float) -> None:
        """EM with ``n_components`` and ``reg`` on ``demos``; sets the fitted state."""
        t0 = _time.perf_counter()
        longest = max(len(d) for d in demos)
        if longest < n_components:
            raise FitError(
                f"n_components={n_components} exceeds the number of points of the longest "
                f"demonstration ({longest}); k-bins needs at least one point per component, so "
                f"use n_components <= {longest}."
            )
        X = self._local_data(demos)  # (F, N, D)
        initial = self._initial_responsibilities(demos, X, n_components)
        centre = X.mean(axis=1, keepdims=True)  # (F, 1, D); the objective is shift-invariant
        X = X - centre
        XX = self._outer(X)
        N = X.shape[1]
        priors, means, covs = self._m_step(X, XX, initial, None, reg)
        with np.errstate(divide="ignore"):
            log_lik = self._log_likelihoods(X, XX, means, covs, np.log(priors), reg)
        history = [float(_logsumexp(log_lik, axis=0).sum())]
        converged = False
        n_iter = 0
        while n_iter < self.max_iter:
            resp = np.exp(log_lik - _logsumexp(log_lik, axis=0, keepdims=True))
            priors, means, covs = self._m_step(X, XX, resp, (means, covs), reg)
            n_iter += 1
            with np.errstate(divide="ignore"):
                log_lik = self._log_likelihoods(X, XX, means, covs, np.log(priors), reg)
            history.append(float(_logsumexp(log_lik, axis=0).sum()))
            if history[-1] - history[-2] < self.tol * N:
                converged = True
                break
        means = means + np.swapaxes(centre, 0, 1)
        if not np.all(np.isfinite(means)) or not np.all(np.isfinite(covs)):
            raise FitError(
                "EM produced non-finite parameters; the demonstrations may be degenerate."
            )
        self._set_fitted(demos, priors, means, covs, n_components, reg)
        self._diagnostics = EMDiagnostics(
            loglik_history=np.asarray(history),
            n_iter=n_iter,
            converged=converged,
            time_s=_time.perf_counter() - t0,
        )

    def _set_fitted(
        self,
        demos: list[Demonstration],
        priors: NDArray[np.float64],
        means: NDArray[np.float64],
        covs: NDArray[np.float64],
        n_components: int,
        reg: float,
    ) -> None:
        self._priors, self._means, self._covariances = priors, means, covs
        self._fitted_n_components, self._fitted_reg = int(n_components), float(reg)
        self._demos = demos
        self._mean_length = round(float(np.mean([len(d) for d in demos])))
        durations = [float(d.time[-1] - d.time[0]) for d in demos if d.time is not None]
        self._mean_duration = float(np.mean(durations)) if len(durations) == len(demos) else None

    # -- persistence -------------------------------------------------------------------------

    def _params(self) -> dict[str, Any]:
        """Constructor arguments, JSON-serialisable."""
        t = self.tuning
        return {
            "n_components": self.n_components,
            "reg": self.reg,
            "tol": self.tol,
            "max_iter": self.max_iter,
            "n_frames": self.n_frames,
            "init": self.init,
            "seed": self.seed,
            "reproduction": self.reproduction,
            "orientation": self.orientation,
            "tuning": {
                "reg": list(t.reg),
                "n_components": list(t.n_components),
                "max_folds": t.max_folds,
                "tol": t.tol,
            },
        }

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save the fitted model (parameters, mixture, selection, training demos) to a ``.npz``
        or ``.json`` file, atomically and without pickle."""
        self._require_fitted()
        arrays: dict[str, NDArray[Any]] = {
            "priors": self.priors,
            "means": self.means,
            "covariances": self.covariances,
            "loglik_history": self.diagnostics.loglik_history,
        }
        demo_meta = []
        for i, demo in enumerate(self._demos):
            demo_arrays, meta = demonstration_state(demo, f"demo{i}_")
            arrays.update(demo_arrays)
            demo_meta.append(meta)
        header = {
            "kind": MODEL_KIND,
            "version": MODEL_VERSION,
            "params": self._params(),
            "settings": self.settings(),
            "selection": None if self._selection is None else self._selection.to_dict(),
            "n_demos": len(self._demos),
            "demo_metadata": demo_meta,
            "diagnostics": {
                "n_iter": self.diagnostics.n_iter,
                "converged": self.diagnostics.converged,
                "time_s": self.diagnostics.time_s,
            },
        }
        save_state(path, arrays, header)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Self:
        """Load a model written by :meth:`save` (no refit, no re-tuning).

        Raises:
            ModelFileError: missing, corrupt, or not a TP-GMM file of this version.
        """
        arrays, meta = load_state(path)
        if meta.get("kind") != MODEL_KIND or meta.get("version") != MODEL_VERSION:
            raise ModelFileError(
                f"{path} is not a {MODEL_KIND} file of version {MODEL_VERSION} "
                f"(kind={meta.get('kind')!r}, version={meta.get('version')!r})."
            )
        try:
            params = dict(meta["params"])
            tuning = params.pop("tuning")
            model = cls(
                **params,
                tuning=TPGMMTuning(
                    reg=tuple(tuning["reg"]),
                    n_components=tuple(tuning["n_components"]),
                    max_folds=int(tuning["max_folds"]),
                    tol=float(tuning["tol"]),
                ),
            )
            demos = [
                demonstration_from_state(arrays, f"demo{i}_", meta["demo_metadata"][i])
                for i in range(int(meta["n_demos"]))
            ]
            settings = meta["settings"]
            model._set_fitted(
                demos,
                np.asarray(arrays["priors"], dtype=np.float64),
                np.asarray(arrays["means"], dtype=np.float64),
                np.asarray(arrays["covariances"], dtype=np.float64),
                int(settings["n_components"]),
                float(settings["reg"]),
            )
            model._selection = (
                None if meta["selection"] is None else Selection.from_dict(meta["selection"])
            )
            diag = meta["diagnostics"]
            model._diagnostics = EMDiagnostics(
                loglik_history=np.asarray(arrays["loglik_history"], dtype=np.float64),
                n_iter=int(diag["n_iter"]),
                converged=bool(diag["converged"]),
                time_s=float(diag["time_s"]),
            )
        except (KeyError, TypeError, IndexError, ValueError) as exc:
            raise ModelFileError(f"{path} has an incomplete header: {exc}") from None
        return model

    # -- reproduction ------------------------------------------------------------------------

    def _frame_gaussians_world(
        self, frames: Sequence[Frame]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(K, F, 4) means and (K, F, 4, 4) covariances ``N(A_j mu_kj + b_j, A_j Sigma_kj A_j^T)``."""
        self._require_fitted()
        frames = list(frames)
        if len(frames) != self.n_frames or not all(isinstance(f, Frame) for f in frames):
            raise InvalidDemonstrationError(
                f"generate needs exactly {self.n_frames} fwmg.Frame objects (the model's frames), "
                f"got {len(frames)}: {[type(f).__name__ for f in frames]}."
            )
        A, b = task_parameters(frames)
        means_world = np.einsum("fij,kfj->kfi", A, self.means) + b[None]
        covs_world = np.einsum("fia,kfab,fjb->kfij", A, self.covariances, A)
        return means_world, covs_world

    def global_mixture(
        self, frames: Sequence[Frame]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The mixture over ``[s, x, y, z]`` in the world for new ``frames``.

        Returns:
            priors (K,), means (K, 4), covariances (K, 4, 4): per component, the product over
            frames of ``N(A_j mu_kj + b_j, A_j Sigma_kj A_j^T)``.
        """
        means, covs = product_of_gaussians(*self._frame_gaussians_world(frames))
        return self.priors, means, covs

    def generate(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        n_steps: int | None = None,
    ) -> Trajectory:
        """Mean path and covariances for the situation ``frames`` by GMR on ``s``.

        ``reproduction="joint"``: product over frames of each component's world Gaussians, then
        GMR. ``"per-frame"``: GMR in each frame, then the product over frames of the
        conditional Gaussians at each ``s`` (Calinon's TP-GMR variant).

        Args:
            frames: the new task frames, ``n_frames`` of them, in the training order.
            rng: unused (GMR's output is deterministic); accepted for the Method protocol.
            n_steps: number of output points; default the mean training demo length.

        Returns:
            Trajectory with positions (n_steps, 3), covariances (n_steps, 3, 3), orientations
            (n_steps, 4) ``wxyz`` per ``orientation`` when the demos had them, and ``time`` set
            to ``s`` times the mean demo duration when every demo had time stamps.
        """
        del rng
        n = self.default_n_steps if n_steps is None else int(n_steps)
        if n < 2:
            raise InvalidTrajectoryError(f"n_steps must be >= 2, got {n_steps}.")
        s = np.linspace(0.0, 1.0, n)
        if self.reproduction == "joint":
            priors, means, covs = self.global_mixture(frames)
            positions, covariances = gaussian_mixture_regression(priors, means, covs, s)
        else:
            means_world, covs_world = self._frame_gaussians_world(frames)
            per_frame = [
                gaussian_mixture_regression(self.priors, means_world[:, j], covs_world[:, j], s)
                for j in range(self.n_frames)
            ]
            positions, covariances = product_of_gaussians(
                np.stack([m for m, _ in per_frame], axis=1),
                np.stack([c for _, c in per_frame], axis=1),
            )
        duration = self._mean_duration
        return Trajectory(
            positions=positions,
            orientations=self._orientations(frames, positions, s),
            covariances=covariances,
            time=None if duration is None else s * duration,
        )

    def _orientations(
        self, frames: Sequence[Frame], positions: NDArray[np.float64], s: NDArray[np.float64]
    ) -> NDArray[np.float64] | None:
        """The slerp orientation rule on the generated path, or None (see ``orientation``)."""
        if (
            self.orientation is None
            or self.n_frames < 2  # the rule needs frames 1 and 2
            or any(d.orientations is None for d in self._demos)
        ):
            return None
        frames = list(frames)
        reference = min(
            self._demos,
            key=lambda d: situation_distance(d.frames, frames, DEFAULT_ROTATION_WEIGHT),
        )
        length = float(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())
        progress = progress_index(positions) if length > MIN_PATH_LENGTH else s
        assert reference.orientations is not None
        return slerp_orientations(reference.orientations, reference.frames, frames, progress)
