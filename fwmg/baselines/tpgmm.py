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

The EM fit is :mod:`fwmg.baselines.tpgmm_em`, the Gaussian products and GMR
:mod:`fwmg.baselines.gmr`, the settings and their cross-validated choice
:mod:`fwmg.baselines.tpgmm_settings`, the model files :mod:`fwmg.baselines.tpgmm_file`.
"""

from __future__ import annotations

import os
import time as _time
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from fwmg.baselines.gmr import product_of_gaussians, reproduce, world_gaussians
from fwmg.baselines.tpgmm_em import EMDiagnostics, fit_em
from fwmg.baselines.tpgmm_file import load_tpgmm, save_tpgmm, tpgmm_params
from fwmg.baselines.tpgmm_settings import (
    AUTO,
    DEFAULT_TUNING,
    TPGMMTuning,
    check_tpgmm_arguments,
    select_tpgmm,
)
from fwmg.errors import (
    InvalidDemonstrationError,
    InvalidTrajectoryError,
    NotFittedError,
    SingleDemoWarning,
)
from fwmg.frames import Frame
from fwmg.method_protocol import check_demonstrations
from fwmg.orientation import nearest_demo_slerp
from fwmg.selection import Selection
from fwmg.trajectory import Demonstration, Trajectory

if TYPE_CHECKING:
    from typing_extensions import Self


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
        check_tpgmm_arguments(
            n_components, reg, tuning, tol, max_iter, n_frames, init, reproduction, orientation
        )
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
            FitError: no demos, more components than points in the longest demo, ``"auto"``
                with fewer than 2 demos, or a covariance not positive definite (under ``"auto"``
                such a candidate scores ``inf``).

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
        """Choose the ``"auto"`` parameters on ``demos`` alone (does not fit this model;
        :func:`fwmg.baselines.tpgmm_settings.select_tpgmm`)."""
        return select_tpgmm(self, demos, TPGMM)

    def _fit_em(self, demos: list[Demonstration], n_components: int, reg: float) -> None:
        """EM with ``n_components`` and ``reg`` on ``demos`` (:func:`fwmg.baselines.tpgmm_em.fit_em`);
        sets the fitted state."""
        priors, means, covs, diagnostics = fit_em(
            demos, n_components, reg, self.init, self.seed, self.max_iter, self.tol
        )
        self._set_fitted(demos, priors, means, covs, n_components, reg)
        self._diagnostics = diagnostics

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

    # -- persistence (fwmg.baselines.tpgmm_file) -------------------------------------------

    def _params(self) -> dict[str, Any]:
        """Constructor arguments, JSON-serialisable."""
        return tpgmm_params(self)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save the fitted model (parameters, mixture, selection, training demos) to a ``.npz``
        or ``.json`` file, atomically and without pickle."""
        save_tpgmm(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Self:
        """Load a model written by :meth:`save` (no refit, no re-tuning).

        Raises:
            ModelFileError: missing, corrupt, or not a TP-GMM file of this version.
        """
        return load_tpgmm(cls, path)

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
        return world_gaussians(frames, self.means, self.covariances)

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
        means_world, covs_world = self._frame_gaussians_world(frames)
        positions, covariances = reproduce(
            self.priors, means_world, covs_world, s, per_frame=self.reproduction == "per-frame"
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
        if self.orientation is None or self.n_frames < 2:  # the rule needs frames 1 and 2
            return None
        return nearest_demo_slerp(self._demos, frames, positions, s)
