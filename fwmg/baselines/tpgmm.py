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

The EM fit is :mod:`fwmg.baselines.tpgmm_em`, the Gaussian products and GMR :mod:`fwmg.baselines.gmr`; this module
keeps the method class (about 600 lines: its tuning, persistence and reproduction share the
fitted state, so they stay together).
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

from fwmg.baselines.gmr import gaussian_mixture_regression, product_of_gaussians, task_parameters
from fwmg.baselines.tpgmm_em import EMDiagnostics, fit_em
from fwmg.errors import (
    FitError,
    InvalidDemonstrationError,
    InvalidTrajectoryError,
    ModelFileError,
    NotFittedError,
    SingleDemoWarning,
)
from fwmg.frames import Frame
from fwmg.method_protocol import check_demonstrations
from fwmg.model_io import demonstration_from_state, demonstration_state, load_state, save_state
from fwmg.orientation import slerp_orientations
from fwmg.progress import progress_index
from fwmg.reference import DEFAULT_ROTATION_WEIGHT, situation_distance
from fwmg.selection import DEFAULT_MAX_FOLDS, Selection, select_parameters
from fwmg.trajectory import MIN_PATH_LENGTH, Demonstration, Trajectory

if TYPE_CHECKING:
    from typing_extensions import Self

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
