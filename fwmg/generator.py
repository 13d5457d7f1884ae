"""The frame-weighted motion generator (the paper's method, sect. 2, and its K-frame extension).

Fit: the frame-2 relevance ``f2(d) = Phi(d)^T w`` is fitted on two-frame demonstrations
(:mod:`fwmg.fit`); with ``K > 2`` frames every frame ``k >= 2`` has its own ``f_k`` and frame 1
the rest (:mod:`fwmg.relevance`). Generate: a reference demonstration is transformed into the
new situation with the relevances at its progress index (:mod:`fwmg.transform`), its
orientations following :mod:`fwmg.orientation` (or a fitted
:class:`fwmg.LearnedOrientation`). The reference rules and the situation distance they use are
:mod:`fwmg.reference` (re-exported here), its model files :mod:`fwmg.generator_file`.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import FwmgError, NotFittedError
from fwmg.fit import PairwiseObjective, _as_rows, fit_relevance_weights
from fwmg.fit_diagnostics import FitDiagnostics
from fwmg.frames import Frame
from fwmg.generator_file import MODEL_KIND, MODEL_VERSION, load_generator, save_generator
from fwmg.method_protocol import check_frame_weighted_demos
from fwmg.orientation import (
    OrientationMode,
    blended_orientations,
    check_orientation_mode,
    frame_weighted_orientations,
    slerp_orientations,
)
from fwmg.orientation_fit import LearnedOrientation
from fwmg.progress import progress_index
from fwmg.reference import (
    DEFAULT_ROTATION_WEIGHT,
    REFERENCE_RULES,
    Pose,
    ReferenceRule,
    check_frames,
    check_reference_index,
    check_reference_rule,
    frames_in_frame1,
    reference_distances,
    reference_order,
    situation_distance,
)
from fwmg.relevance import (
    DEFAULT_N_BASIS,
    DEFAULT_SPREAD,
    _check_basis_parameters,
    bound_relevances,
    frame_relevances,
    rbf_basis,
)
from fwmg.trajectory import Demonstration, Trajectory
from fwmg.transform import situation_changes, transform_local_frames

try:
    from typing import Self
except ImportError:  # Python 3.10
    from typing_extensions import Self

PROGRESS_TOLERANCE = 1e-9
"""How far outside [0, 1] a progress value may be (rounding) before it is refused."""

__all__ = [
    "DEFAULT_ROTATION_WEIGHT",
    "MODEL_KIND",
    "MODEL_VERSION",
    "PROGRESS_TOLERANCE",
    "REFERENCE_RULES",
    "FrameWeightedGenerator",
    "Pose",
    "ReferenceRule",
    "check_frames",
    "check_reference_rule",
    "situation_distance",
]


class FrameWeightedGenerator:
    """Frame-weighted motion generation: learn relevances from few demos, transform a reference.

    With two frames this is the paper's method (``f2``, frame 1 taking ``1 - f2``); with
    ``K > 2`` frames (the demos' number, frame 1 the base) every frame ``k >= 2`` has its own
    relevance ``f_k``, frame 1 the rest, and the transform adds up each frame's partial motion
    (:mod:`fwmg.transform`).

    Args:
        n_basis: Number of RBFs ``Q`` (paper: 10).
        spread: RBF spread ``h`` (paper: 5), ``Phi_q(d) = exp(-h (d - c_q)^2)``, not normalised.
        orientation: Default orientation rule of :meth:`generate`: ``"slerp"`` (the paper's,
            from frame 1 to the last frame), ``"frame-weighted"``, ``"learned"`` (a
            :class:`fwmg.LearnedOrientation` fitted with the positions) or None (positions
            only).
        rotation_weight: Metres per radian in the reference-selection metric
            (:func:`situation_distance`).
        reference: Which training demo :meth:`generate` transforms when it is not told:
            ``"nearest"`` (default), ``"first"`` (the authors' code) or a demo index
            (:data:`REFERENCE_RULES`).
        n_grid: Progress values where ``0 <= f2 <= 1`` is imposed during the fit.
        max_iter: SLSQP iteration limit.
        band: Optional Sakoe-Chiba radius of the fit's DTW (None: exact, the paper's).

    Attributes:
        w: Fitted basis weights after :meth:`fit`: (Q,) with two frames (``f2``), (K - 1, Q)
            with K (row ``k - 2`` for frame k).
        n_frames: ``K``, the number of frames of the demos and situations (2 before a fit).
        orientation_model: The :class:`fwmg.LearnedOrientation` fitted when ``orientation``
            is ``"learned"`` and the demos have orientations, else None.
        demos: The training demonstrations (the candidate references).
        diagnostics: :class:`fwmg.FitDiagnostics` of the fit (objective = exact mean DTW
            over ordered pairs, iterations, time, success, message).

    Subclassing (ablations, two frames): override :meth:`f2_relevance` to change ``f2(d)`` and
    :meth:`_fit_relevance` to change how it is fitted (or not, e.g. a fixed ``f2``:
    set ``self.w`` to anything or leave it None and set ``self.diagnostics`` with
    :meth:`_evaluate`). :meth:`fit` validates and stores the demos, then calls
    :meth:`_fit_relevance`; :meth:`generate` only uses :meth:`f2_relevance`, so everything else
    (reference selection, orientation, segmentation, saving) is inherited. ``save`` stores
    ``w`` and the constructor parameters of this class; subclasses with more state extend
    :meth:`_params`.
    """

    def __init__(
        self,
        n_basis: int = DEFAULT_N_BASIS,
        spread: float = DEFAULT_SPREAD,
        orientation: OrientationMode | None = "slerp",
        rotation_weight: float = DEFAULT_ROTATION_WEIGHT,
        n_grid: int = 100,
        max_iter: int = 200,
        band: float | None = None,
        reference: ReferenceRule = "nearest",
    ) -> None:
        _check_basis_parameters(n_basis, spread)
        self.reference = check_reference_rule(reference)
        check_orientation_mode(orientation)
        if not np.isfinite(rotation_weight) or rotation_weight < 0:
            raise FwmgError(f"rotation_weight must be >= 0 (m/rad), got {rotation_weight!r}.")
        self.n_basis = int(n_basis)
        self.spread = float(spread)
        self.orientation: OrientationMode | None = orientation
        self.rotation_weight = float(rotation_weight)
        self.n_grid = int(n_grid)
        self.max_iter = int(max_iter)
        self.band = band
        self.w: NDArray[np.float64] | None = None
        self.demos: list[Demonstration] = []
        self.diagnostics: FitDiagnostics | None = None
        self._progress: list[NDArray[np.float64]] = []
        self._local: list[NDArray[np.float64]] = []
        self._frames_local: list[list[Pose]] = []
        self.n_frames = 2
        self.orientation_model: LearnedOrientation | None = None

    # -- fitting -------------------------------------------------------------------------

    def fit(self, demos: Sequence[Demonstration]) -> Self:
        """Fit the relevances on at least 2 demonstrations with the same ``K >= 2`` frames.

        With ``orientation="learned"`` and demos with orientations, also fits
        :attr:`orientation_model` (aligned by the fitted positions).

        Raises:
            FitError: fewer than 2 demos.
            InvalidDemonstrationError: not Demonstrations, or frame counts that differ or are
                below 2.
        """
        n_frames = check_frame_weighted_demos(demos)
        self._check_frame_count(n_frames)
        self._set_demos(demos)
        self._fit_relevance(self.demos)
        self.orientation_model = None
        if self.orientation == "learned" and all(d.orientations is not None for d in demos):
            self.orientation_model = LearnedOrientation(self.n_basis, self.spread).fit(
                self.demos, self.relevance
            )
        return self

    def _check_frame_count(self, n_frames: int) -> None:
        """Hook for subclasses limited to some frame counts (the ablations: 2)."""

    def _set_demos(self, demos: Sequence[Demonstration]) -> None:
        self.demos = list(demos)
        self.n_frames = self.demos[0].n_frames
        self._progress = [progress_index(d.positions) for d in self.demos]
        self._local = [d.frames[0].to_local(d.positions) for d in self.demos]
        self._frames_local = [frames_in_frame1(d.frames) for d in self.demos]

    def _fit_relevance(self, demos: Sequence[Demonstration]) -> None:
        """Set ``self.w`` and ``self.diagnostics`` (override for other fits)."""
        self.w, self.diagnostics = fit_relevance_weights(
            demos,
            n_basis=self.n_basis,
            spread=self.spread,
            n_grid=self.n_grid,
            max_iter=self.max_iter,
            band=self.band,
        )

    def _evaluate(self, demos: Sequence[Demonstration]) -> float:
        """Exact mean DTW over ordered pairs of ``demos`` with the current :meth:`f2_relevance`."""
        objective = PairwiseObjective(demos, self.n_basis, self.spread, self.band)
        return objective.value_for(self.f2_relevance)

    # -- relevance -----------------------------------------------------------------------

    def f2_relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        """Relevance of frame 2, ``f2(d) = Phi(d)^T w``, shaped like ``d``.

        ``d`` is progress, in [0, 1]: the basis is fitted there and extrapolates wildly outside
        (``f2(-1)`` ~ -0.37), so values further than :data:`PROGRESS_TOLERANCE` outside are
        refused and those within it (rounding) are clipped.

        Raises:
            NotFittedError: before :meth:`fit`.
            FwmgError: ``d`` is outside [0, 1] or not finite.
        """
        if self.w is None:
            raise NotFittedError("FrameWeightedGenerator.f2_relevance needs fit(demos) first.")
        d_arr = np.asarray(d, dtype=np.float64)
        outside = ~((d_arr >= -PROGRESS_TOLERANCE) & (d_arr <= 1.0 + PROGRESS_TOLERANCE))
        if np.any(outside):
            bad = d_arr[outside].ravel()[0]
            raise FwmgError(
                f"FrameWeightedGenerator.f2_relevance: progress must be in [0, 1], got {bad!r}."
            )
        d_arr = np.clip(d_arr, 0.0, 1.0)
        values = rbf_basis(d_arr.ravel(), self.n_basis, self.spread) @ _as_rows(self.w)[0]
        # In [0, 1] between the constraint grid's points too (fwmg.relevance).
        return np.asarray(np.clip(values, 0.0, 1.0).reshape(d_arr.shape))

    def weights(self, d: ArrayLike) -> NDArray[np.float64]:
        """Deprecated name of :meth:`f2_relevance` (``f2(d)``, not the basis weights ``w``)."""
        warnings.warn(
            "FrameWeightedGenerator.weights(d) is deprecated; use f2_relevance(d).",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.f2_relevance(d)

    def relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        """Relevances of all frames at progress values ``d``, (len(d), K), rows summing to 1.

        Column ``k - 1`` is frame k's ``f_k(d)``; column 0, frame 1's, is
        ``1 - sum_{k>=2} f_k(d)``. With two frames: ``[1 - f2(d), f2(d)]`` from
        :meth:`f2_relevance` (so an ablation's ``f2`` carries over).

        Raises:
            NotFittedError: before :meth:`fit`.
        """
        d_arr = np.atleast_1d(np.asarray(d, dtype=np.float64)).ravel()
        if self.n_frames == 2:
            f2 = np.asarray(self.f2_relevance(d_arr), dtype=np.float64)
            return np.stack([1.0 - f2, f2], axis=1)
        if self.w is None:
            raise NotFittedError("FrameWeightedGenerator.relevance needs fit(demos) first.")
        basis = rbf_basis(d_arr, self.n_basis, self.spread)
        return bound_relevances(frame_relevances(basis, _as_rows(self.w)))

    # -- generation ----------------------------------------------------------------------

    def _check_fitted(self) -> None:
        if not self.demos:
            raise NotFittedError(f"{type(self).__name__}.generate needs fit(demos) first.")

    def reference_distances(self, frames: Sequence[Frame]) -> NDArray[np.float64]:
        """:func:`situation_distance` from ``frames`` to each training demo's situation, (M,).

        The candidate references in order of preference: :meth:`select_reference` takes the
        nearest, and a caller that can check a plan before it runs (a robot's IK) can fall back
        on the next ones.
        """
        self._check_fitted()
        new = frames_in_frame1(check_frames(frames, self.n_frames))
        return reference_distances(self._frames_local, new, self.rotation_weight)

    def select_reference(self, frames: Sequence[Frame]) -> int:
        """Index of the training demo that the :attr:`reference` rule picks for ``frames``.

        ``nearest``: by :func:`situation_distance` (frame-2 pose in frame 1: position distance
        plus ``rotation_weight`` times rotation angle), ties to the lowest index; ``first``:
        0; an index: itself.
        """
        return self.reference_order(frames)[0]

    def reference_order(self, frames: Sequence[Frame]) -> list[int]:
        """Every training demo index, the :attr:`reference` rule's choice first, then the
        others nearest first (:meth:`reference_distances`; ties by index)."""
        return reference_order(self.reference_distances(frames), self.reference)

    def generate(
        self,
        frames: Sequence[Frame],
        rng: np.random.Generator | None = None,
        *,
        reference: int | None = None,
        orientation: OrientationMode | Literal["default"] | None = "default",
    ) -> Trajectory:
        """Generate the motion for a new situation.

        Args:
            frames: The new situation's ``K`` frames ``[frame 1, frame 2, ...]``.
            rng: Unused (the method is deterministic); accepted for the Method protocol.
            reference: Index of the training demo to transform; None: the :attr:`reference`
                rule's choice (:meth:`select_reference`).
            orientation: ``"slerp"`` (from frame 1 to the last frame), ``"frame-weighted"``
                (the positions' relevances), ``"learned"`` (:attr:`orientation_model`; needs
                the model fitted with ``orientation="learned"``), None (no orientations), or
                ``"default"`` for the constructor's choice. Orientations are produced only
                when the reference has them.

        Returns:
            A Trajectory with positions (T, 3) (T = the reference's length), orientations
            (T, 4) ``wxyz`` or None, the reference's gripper and time, and ``progress`` (T,).
        """
        del rng
        self._check_fitted()
        frames = check_frames(frames, self.n_frames)
        mode = self.orientation if orientation == "default" else orientation
        check_orientation_mode(mode)
        if mode == "learned" and self.orientation_model is None:
            raise NotFittedError(
                "orientation 'learned' needs a model fitted with orientation='learned' on "
                "demos with orientations."
            )
        index = (
            self.select_reference(frames) if reference is None else self._check_reference(reference)
        )
        demo = self.demos[index]
        d = self._progress[index]
        F = self.relevance(d)  # (T, K)
        positions, _ = transform_local_frames(
            self._local[index], situation_changes(demo.frames, frames), F[:, 1:]
        )
        orientations = None
        ends = [0, self.n_frames - 1]
        if demo.orientations is not None and mode == "slerp":
            orientations = slerp_orientations(
                demo.orientations, [demo.frames[k] for k in ends], [frames[k] for k in ends], d
            )
        elif demo.orientations is not None and mode == "frame-weighted":
            orientations = (
                frame_weighted_orientations(demo.orientations, demo.frames, frames, F[:, 1])
                if self.n_frames == 2
                else blended_orientations(demo.orientations, demo.frames, frames, F)
            )
        elif demo.orientations is not None and mode == "learned" and self.orientation_model:
            # The reference's own samples: no interpolation needed (LearnedOrientation.orientations).
            G = self.orientation_model.relevance(d)
            orientations = blended_orientations(demo.orientations, demo.frames, frames, G)
        return Trajectory(
            positions=positions,
            orientations=orientations,
            gripper=demo.gripper,
            time=demo.time,
            progress=d,
        )

    def _check_reference(self, reference: int) -> int:
        return check_reference_index(reference, len(self.demos))

    # -- persistence ---------------------------------------------------------------------

    def _params(self) -> dict[str, Any]:
        """Constructor arguments, JSON-serialisable (extend in subclasses with more)."""
        return {
            "n_basis": self.n_basis,
            "spread": self.spread,
            "orientation": self.orientation,
            "rotation_weight": self.rotation_weight,
            "n_grid": self.n_grid,
            "max_iter": self.max_iter,
            "band": self.band,
            "reference": self.reference,
        }

    def settings(self) -> dict[str, Any]:
        """The constructor settings (JSON-safe), the reference rule among them; result rows
        record them (``fwmg.method_settings``)."""
        return self._params()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save the fitted model (parameters, ``w``, diagnostics, training demos) to a
        ``.npz`` or ``.json`` file, atomically and without pickle (``fwmg.generator_file``)."""
        save_generator(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Self:
        """Load a model written by :meth:`save`.

        Raises:
            ModelFileError: missing, corrupt, or not a frame-weighted generator file.
        """
        return load_generator(cls, path)
