"""TP-GMM's settings: the ``"auto"`` parameters and the cross-validation that chooses them
(:class:`TPGMMTuning`, :func:`select_tpgmm`), and the checks of its constructor arguments."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fwmg.errors import FitError, SingleDemoWarning
from fwmg.method_protocol import check_demonstrations
from fwmg.selection import DEFAULT_MAX_FOLDS, Selection, select_parameters
from fwmg.trajectory import Demonstration

if TYPE_CHECKING:
    from fwmg.baselines.tpgmm import TPGMM

AUTO = "auto"
"""Value of ``n_components`` / ``reg`` meaning: choose it from the training demos."""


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


def check_tpgmm_arguments(
    n_components: Any,
    reg: Any,
    tuning: Any,
    tol: float,
    max_iter: int,
    n_frames: int,
    init: str,
    reproduction: str,
    orientation: str | None,
) -> None:
    """Raise :class:`fwmg.FitError` naming the first invalid constructor argument of
    :class:`fwmg.TPGMM` and what is valid."""
    if n_components != AUTO and (isinstance(n_components, str) or int(n_components) < 1):
        raise FitError(f"n_components must be a positive integer or 'auto', got {n_components!r}.")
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


def select_tpgmm(
    model: TPGMM, demos: Sequence[Demonstration], model_class: type[TPGMM]
) -> Selection:
    """Choose ``model``'s ``"auto"`` parameters on ``demos`` alone (``model`` is not fitted).

    Each candidate is a ``model_class`` with ``model``'s settings, the candidate's
    ``n_components`` and ``reg``, ``tuning.tol`` and no orientations (they do not enter J_DTW).
    """
    demos = check_demonstrations(demos, "TP-GMM", model.n_frames)
    tuning = model.tuning

    def build(params: dict[str, Any]) -> TPGMM:
        return model_class(
            n_components=int(params["n_components"]),
            reg=float(params["reg"]),
            tol=tuning.tol,
            max_iter=model.max_iter,
            n_frames=model.n_frames,
            init=model.init,
            seed=model.seed,
            reproduction=model.reproduction,
            orientation=None,
        )

    with warnings.catch_warnings():  # folds of two demos train on one, by design
        warnings.simplefilter("ignore", SingleDemoWarning)
        return select_parameters(
            build,  # type: ignore[arg-type]
            demos,
            tuning.candidates(model.n_components, model.reg),
            tuning.max_folds,
        )
