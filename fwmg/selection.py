"""Choosing a method's parameters from its training demonstrations alone, by cross-validation.

Criterion (``"cv-jdtw"``): split the training demos into ``k = min(M, max_folds)`` folds
(demo ``i`` in fold ``i mod k``; for ``M <= max_folds`` this is leave-one-out), fit every
candidate on the demos outside a fold, generate in each held-out demo's own frames and score
by the paper's J_DTW (:func:`fwmg.dtw_distance`, normalised DTW on positions, metres). A
candidate's score is the mean over all held-out demos; the chosen one has the lowest score,
ties going to the first in grid order. Only the demos passed in are ever used, so the choice
is a function of the training set (and the candidates' seeds) alone.

Why not the likelihood (BIC, AIC): a likelihood cannot choose a regulariser, since adding
``reg`` to the covariances always lowers the likelihood of the training data, and it scores how
well the mixture explains the points, not how well the reproduced path generalises to a new
situation, which is what the benchmark measures. See ``docs/baseline_tuning.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fwmg.dtw import dtw_distance
from fwmg.errors import FitError
from fwmg.method_protocol import Method
from fwmg.trajectory import Demonstration

CRITERION = "cv-jdtw"
"""Name of the criterion: mean held-out J_DTW over the cross-validation folds."""

DEFAULT_MAX_FOLDS = 3
"""At most this many folds: leave-one-out for up to 3 demos (the paper's 2), 3-fold above."""

Candidate = Mapping[str, Any]
"""One point of a grid: constructor parameters, e.g. ``{"n_components": 6, "reg": 1e-4}``."""


@dataclass(frozen=True)
class Selection:
    """Which parameters a method chose on its training demos, and why.

    Attributes:
        criterion: name of the criterion (:data:`CRITERION`).
        chosen: the chosen parameters, e.g. ``{"n_components": 4, "reg": 0.001}``.
        candidates: (n_candidates,) every grid point, in grid order.
        scores: (n_candidates,) mean held-out J_DTW of each candidate, metres; ``inf`` where
            the candidate could not be fitted on a fold (e.g. more components than points).
        n_folds: number of cross-validation folds (the number of demos for leave-one-out).
        n_demos: number of training demos the choice was made on.
    """

    criterion: str
    chosen: Mapping[str, Any]
    candidates: tuple[Mapping[str, Any], ...]
    scores: tuple[float, ...]
    n_folds: int
    n_demos: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (``inf`` scores become None)."""
        return {
            "criterion": self.criterion,
            "chosen": dict(self.chosen),
            "candidates": [dict(c) for c in self.candidates],
            "scores": [s if np.isfinite(s) else None for s in self.scores],
            "n_folds": self.n_folds,
            "n_demos": self.n_demos,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Selection:
        """Inverse of :meth:`to_dict`."""
        return cls(
            criterion=str(data["criterion"]),
            chosen=dict(data["chosen"]),
            candidates=tuple(dict(c) for c in data["candidates"]),
            scores=tuple(float("inf") if s is None else float(s) for s in data["scores"]),
            n_folds=int(data["n_folds"]),
            n_demos=int(data["n_demos"]),
        )


def fold_indices(n_demos: int, max_folds: int = DEFAULT_MAX_FOLDS) -> list[NDArray[np.intp]]:
    """Held-out demo indices of each fold: demo ``i`` in fold ``i mod min(n_demos, max_folds)``.

    Raises:
        FitError: fewer than 2 demos (nothing to hold out) or ``max_folds < 2``.
    """
    if n_demos < 2:
        raise FitError(
            f"cross-validation needs at least 2 training demonstrations, got {n_demos}; pass "
            "explicit parameters instead of 'auto'."
        )
    if max_folds < 2:
        raise FitError(f"max_folds must be >= 2, got {max_folds}.")
    k = min(n_demos, max_folds)
    return [np.arange(f, n_demos, k) for f in range(k)]


def held_out_error(model: Method, held_out: Sequence[Demonstration]) -> NDArray[np.float64]:
    """(n_held_out,) J_DTW of ``model``'s motion in each held-out demo's frames to that demo."""
    return np.array(
        [dtw_distance(d.positions, model.generate(d.frames).positions) for d in held_out]
    )


def cross_validation_scores(
    build: Callable[[Candidate], Method],
    demos: Sequence[Demonstration],
    candidates: Sequence[Candidate],
    max_folds: int = DEFAULT_MAX_FOLDS,
) -> NDArray[np.float64]:
    """(n_candidates,) mean held-out J_DTW of each candidate over the folds of ``demos``.

    Args:
        build: makes an unfitted method from a candidate's parameters.
        demos: the training demonstrations (nothing else is used).
        candidates: the grid.
        max_folds: see :func:`fold_indices`.

    Returns:
        The scores; ``inf`` for a candidate whose fit raised :class:`FitError` on some fold.
    """
    demos = list(demos)
    folds = fold_indices(len(demos), max_folds)
    scores = np.empty(len(candidates))
    for c, params in enumerate(candidates):
        errors = []
        try:
            for held in folds:
                train = [d for i, d in enumerate(demos) if i not in set(held.tolist())]
                model = build(params).fit(train)
                errors.append(held_out_error(model, [demos[i] for i in held]))
        except FitError:
            scores[c] = np.inf
            continue
        scores[c] = float(np.mean(np.concatenate(errors)))
    return scores


def select_parameters(
    build: Callable[[Candidate], Method],
    demos: Sequence[Demonstration],
    candidates: Sequence[Candidate],
    max_folds: int = DEFAULT_MAX_FOLDS,
) -> Selection:
    """The candidate with the lowest cross-validated J_DTW on ``demos`` (first one on ties).

    Raises:
        FitError: no candidates, or none could be fitted on every fold.
    """
    candidates = tuple(dict(c) for c in candidates)
    if not candidates:
        raise FitError("the parameter grid is empty; give at least one candidate.")
    scores = cross_validation_scores(build, demos, candidates, max_folds)
    if not np.any(np.isfinite(scores)):
        raise FitError(
            f"none of the {len(candidates)} candidates {list(candidates)} could be fitted on "
            "every cross-validation fold; use smaller models or more demonstrations."
        )
    best = int(np.argmin(scores))
    return Selection(
        criterion=CRITERION,
        chosen=candidates[best],
        candidates=candidates,
        scores=tuple(float(s) for s in scores),
        n_folds=len(fold_indices(len(demos), max_folds)),
        n_demos=len(demos),
    )
