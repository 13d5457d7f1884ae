"""Augmented TP-GMM: TP-GMM trained on the demos plus frame-weighted synthetic demos.

The paper's sect. 3.3 / 4: the frame-weighted generator, fitted on the few training demos,
generates trajectories for new situations; they are added as demonstrations (2 -> 9 in the
paper) and TP-GMM is fitted on the union.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from fwmg.baselines.tpgmm import DEFAULT_TUNING, TPGMM, TPGMMTuning
from fwmg.errors import FitError, InvalidDemonstrationError, NotFittedError
from fwmg.frames import Frame
from fwmg.method_protocol import Method, check_demonstrations
from fwmg.selection import Selection
from fwmg.trajectory import Demonstration, Trajectory, check_same_frame_count

SituationSampler = Callable[[np.random.Generator], list[Frame]]
"""Draws a situation, the task frames ``[frame 1, frame 2]``, from the generator passed in."""


def perturbation_sampler(
    demos: Sequence[Demonstration],
    position_std: float = 0.05,
    rotation_std: float = 0.15,
) -> SituationSampler:
    """Situations made by randomly perturbing the training demos' frames.

    Each draw picks a training demo uniformly and moves each of its frames independently: the
    origin by ``N(0, position_std^2)`` per axis (metres) and the rotation by a random rotation
    vector ``N(0, rotation_std^2)`` per axis (radians) applied in the world,
    ``A' = exp([r]) A``. It is the default of :class:`AugmentedTPGMM` for users without a
    simulator's situation sampler; a task's own sampler (reachable, collision-free situations)
    is better.
    """
    frame_sets = [list(d.frames) for d in demos]
    if not frame_sets:
        raise FitError("perturbation_sampler needs at least one demonstration.")

    def sample(rng: np.random.Generator) -> list[Frame]:
        frames = frame_sets[int(rng.integers(len(frame_sets)))]
        out = []
        for frame in frames:
            turn = Rotation.from_rotvec(rng.normal(0.0, rotation_std, 3)).as_matrix()
            out.append(Frame(turn @ frame.A, frame.b + rng.normal(0.0, position_std, 3)))
        return out

    return sample


def _default_generator() -> Method:
    from fwmg.generator import FrameWeightedGenerator

    return FrameWeightedGenerator()


class AugmentedTPGMM:
    """TP-GMM fitted on the training demos augmented with generated ones.

    Multi-frame tasks (frames ``[start, source, target]`` with gripper events) are augmented
    whole, as in the paper: pass ``generator=fwmg.Segmented(fwmg.FrameWeightedGenerator)``,
    ``model=fwmg.Segmented(fwmg.TPGMM)`` and a sampler returning all the task's frames; the
    generated demos carry the gripper command, so the model splits them like real ones.

    Args:
        situation_sampler: ``sampler(rng) -> [frame 1, frame 2]`` drawing new situations (e.g.
            the simulation's situation sampler). None: :func:`perturbation_sampler` of the
            training demos, with its default scales.
        n_total: size of the augmented training set (the paper's 9). Training sets already this
            large are not augmented.
        generator: the (unfitted) method that generates the synthetic demos; default a
            ``fwmg.FrameWeightedGenerator()`` with its defaults. It is fitted on the training
            demos in :meth:`fit`.
        model: the (unfitted) method fitted on the union; default :class:`fwmg.TPGMM` with
            the parameters below.
        n_components, reg, tol, max_iter, reproduction, orientation, tuning, n_frames: passed to
            :class:`fwmg.TPGMM` when ``model`` is None. With ``"auto"`` TP-GMM chooses them
            on its own training set, the demos plus the generated ones (all made from the
            demos), by cross-validation (``selection``).
        seed: seeds the situation draws and the generator's ``rng``, and TP-GMM.

    Attributes (after fit):
        generator: the fitted generator.
        synthetic_demos: the generated demonstrations (``metadata["synthetic"] = True``).
        model: the model fitted on the union (``tpgmm`` is the same object).
    """

    def __init__(
        self,
        situation_sampler: SituationSampler | None = None,
        n_total: int = 9,
        generator: Method | None = None,
        model: Method | None = None,
        n_components: int | Literal["auto"] = 6,
        reg: float | Literal["auto"] = 1e-6,
        tol: float = 1e-6,
        max_iter: int = 200,
        reproduction: Literal["joint", "per-frame"] = "joint",
        orientation: Literal["slerp"] | None = "slerp",
        seed: int = 0,
        tuning: TPGMMTuning = DEFAULT_TUNING,
        n_frames: int = 2,
    ) -> None:
        if int(n_total) < 1:
            raise FitError(f"n_total must be >= 1, got {n_total}.")
        self.situation_sampler = situation_sampler
        self.n_total = int(n_total)
        self.seed = int(seed)
        self.generator: Method | None = generator
        self.model: Method = (
            model
            if model is not None
            else TPGMM(
                n_components=n_components,
                reg=reg,
                tol=tol,
                max_iter=max_iter,
                reproduction=reproduction,
                orientation=orientation,
                seed=seed,
                tuning=tuning,
                n_frames=n_frames,
            )
        )
        self.synthetic_demos: list[Demonstration] = []
        self._fitted = False

    @property
    def tpgmm(self) -> Method:
        """The model fitted on the augmented set (a :class:`fwmg.TPGMM` by default)."""
        return self.model

    @property
    def selection(self) -> Selection | None:
        """The model's choice of its ``"auto"`` parameters on the augmented set, if any."""
        return getattr(self.model, "selection", None)

    def settings(self) -> dict[str, Any]:
        """JSON-safe fitted settings for result rows: the model's and ``n_total``."""
        if not self._fitted:
            raise NotFittedError("AugmentedTPGMM is not fitted; call fit(demos) first.")
        model_settings = getattr(self.model, "settings", None)
        own = model_settings() if callable(model_settings) else {}
        return {**own, "n_total": self.n_total}

    def __repr__(self) -> str:
        return f"AugmentedTPGMM(n_total={self.n_total}, model={self.model!r}, seed={self.seed})"

    def fit(self, demos: Sequence[Demonstration]) -> AugmentedTPGMM:
        """Fit the generator on ``demos``, generate up to ``n_total``, fit TP-GMM on the union.

        Raises:
            InvalidDemonstrationError: the sampler returned something other than as many
                ``Frame`` objects as the demos have; errors of the generator and the model
                propagate.
        """
        demos = check_demonstrations(demos, "augmented TP-GMM")
        n_frames = check_same_frame_count(demos)
        rng = np.random.default_rng(self.seed)
        sampler = self.situation_sampler or perturbation_sampler(demos)
        generator = self.generator if self.generator is not None else _default_generator()
        generator.fit(demos)
        self.generator = generator
        synthetic = []
        for i in range(max(0, self.n_total - len(demos))):
            frames = list(sampler(rng))
            if len(frames) != n_frames or not all(isinstance(f, Frame) for f in frames):
                raise InvalidDemonstrationError(
                    f"situation_sampler must return {n_frames} fwmg.Frame objects (the demos' "
                    f"frames), got {[type(f).__name__ for f in frames]}."
                )
            trajectory = generator.generate(frames, rng=rng)
            synthetic.append(
                trajectory.to_demonstration(frames, metadata={"synthetic": True, "index": i})
            )
        self.synthetic_demos = synthetic
        self.model.fit(demos + synthetic)
        self._fitted = True
        return self

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        """The model's motion for ``frames`` (TP-GMM: GMR mean path with covariances)."""
        if not self._fitted:
            raise NotFittedError("AugmentedTPGMM is not fitted; call fit(demos) before generate.")
        return self.model.generate(frames, rng=rng)
