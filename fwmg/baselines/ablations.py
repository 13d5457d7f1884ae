"""Ablations of frame-weighted generation: the same transformation with other ``f2(d)``.

Each is a :class:`fwmg.FrameWeightedGenerator` whose relevance of frame 2 is replaced, so
reference selection, orientation handling, segmentation and saving are the generator's own:

- :class:`FixedF2Generator`: ``f2 = c`` everywhere; ``c = 0`` moves the reference rigidly with
  frame 1, ``c = 1`` rigidly with frame 2.
- :class:`LinearF2Generator`: the ramp ``f2(d) = d``.
- :class:`SwitchF2Generator`: a hard switch ``f2(d) = [d >= d*]`` from frame 1 to frame 2, the
  switch point ``d*`` chosen by a grid search minimising the same objective the generator
  minimises (mean normalised DTW over ordered pairs of training demos). This is what
  object-centric replay does (e.g. MimicGen: each segment follows one object's frame).

``diagnostics.objective`` of every ablation is that exact objective, so it compares directly
with the fitted generator's.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import FitError, InvalidDemonstrationError, NotFittedError
from fwmg.fit import F2Function, PairwiseObjective
from fwmg.fit_diagnostics import FitDiagnostics
from fwmg.generator import FrameWeightedGenerator
from fwmg.trajectory import Demonstration


def _fixed_diagnostics(
    objective: float, n_demos: int, started: float, message: str
) -> FitDiagnostics:
    return FitDiagnostics(
        objective=objective,
        initial_objective=objective,
        iterations=0,
        n_evaluations=1,
        time_s=time.perf_counter() - started,
        success=True,
        message=message,
        n_pairs=n_demos * (n_demos - 1),
        max_constraint_violation=0.0,
    )


def _step_at(switch: float) -> F2Function:
    def f2(d: NDArray[np.float64]) -> NDArray[np.float64]:
        return (d >= switch).astype(np.float64)

    return f2


class _TwoFrameGenerator(FrameWeightedGenerator):
    """A generator whose relevance is a frame-2 ``f2`` (:meth:`f2_relevance`): two frames only."""

    def _check_frame_count(self, n_frames: int) -> None:
        if n_frames != 2:
            raise InvalidDemonstrationError(
                f"{type(self).__name__} needs demonstrations with exactly 2 frames, got "
                f"{n_frames}; split multi-frame demos into segments first."
            )


class FixedF2Generator(_TwoFrameGenerator):
    """Frame-weighted transformation with a constant relevance ``f2 = value``.

    Args:
        value: the constant, in [0, 1]; 0 is "rigid with frame 1", 1 "rigid with frame 2".
        **kwargs: :class:`fwmg.FrameWeightedGenerator` parameters (orientation, ...).
    """

    def __init__(self, value: float = 0.0, **kwargs: Any) -> None:
        if not (np.isfinite(value) and 0.0 <= value <= 1.0):
            raise FitError(f"value must be in [0, 1], got {value!r}.")
        super().__init__(**kwargs)
        self.value = float(value)

    def f2_relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        """``f2(d) = value``, shaped like ``d``."""
        return np.full(np.shape(d), self.value)

    def _fit_relevance(self, demos: Sequence[Demonstration]) -> None:
        started = time.perf_counter()
        self.diagnostics = _fixed_diagnostics(
            self._evaluate(demos), len(demos), started, f"fixed f2 = {self.value:g}; nothing fitted"
        )

    def _params(self) -> dict[str, Any]:
        return {**super()._params(), "value": self.value}


class LinearF2Generator(_TwoFrameGenerator):
    """Frame-weighted transformation with the linear ramp ``f2(d) = d``."""

    def f2_relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        """``f2(d) = d`` clipped to [0, 1], shaped like ``d``."""
        return np.clip(np.asarray(d, dtype=np.float64), 0.0, 1.0)

    def _fit_relevance(self, demos: Sequence[Demonstration]) -> None:
        started = time.perf_counter()
        self.diagnostics = _fixed_diagnostics(
            self._evaluate(demos), len(demos), started, "linear f2 = d; nothing fitted"
        )


class SwitchF2Generator(_TwoFrameGenerator):
    """Hard switch from frame 1 to frame 2 at the progress ``d*`` that fits the demos best.

    ``f2(d) = 1 if d >= d* else 0``. ``d*`` minimises the pairwise DTW objective over the
    grid ``linspace(0, 1, n_switch_grid)``; among equal objectives the smallest ``d*`` wins.

    Args:
        n_switch_grid: number of candidate switch points in [0, 1].
        switch_point: a fixed ``d*`` in [0, 1] instead of the search (also how a saved model
            is restored).
        **kwargs: :class:`fwmg.FrameWeightedGenerator` parameters.

    Attributes (after fit):
        switch_point: the chosen ``d*``.
        switch_grid, switch_objectives: the candidates and their objectives, (n_switch_grid,).
    """

    def __init__(
        self, n_switch_grid: int = 101, switch_point: float | None = None, **kwargs: Any
    ) -> None:
        if int(n_switch_grid) < 2:
            raise FitError(f"n_switch_grid must be >= 2, got {n_switch_grid}.")
        if switch_point is not None and not (np.isfinite(switch_point) and 0 <= switch_point <= 1):
            raise FitError(f"switch_point must be None or in [0, 1], got {switch_point!r}.")
        super().__init__(**kwargs)
        self.n_switch_grid = int(n_switch_grid)
        self._fixed_switch = switch_point is not None
        self.switch_point: float | None = None if switch_point is None else float(switch_point)
        self.switch_grid: NDArray[np.float64] | None = None
        self.switch_objectives: NDArray[np.float64] | None = None

    def f2_relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        """``f2(d) = [d >= d*]`` as floats, shaped like ``d``."""
        if self.switch_point is None:
            raise NotFittedError("SwitchF2Generator.f2_relevance needs fit(demos) first.")
        return (np.asarray(d, dtype=np.float64) >= self.switch_point).astype(np.float64)

    def _fit_relevance(self, demos: Sequence[Demonstration]) -> None:
        started = time.perf_counter()
        objective = PairwiseObjective(demos, self.n_basis, self.spread, self.band)
        if self._fixed_switch:
            assert self.switch_point is not None
            d_star = self.switch_point
            self.diagnostics = _fixed_diagnostics(
                objective.value_for(self.f2_relevance),
                len(demos),
                started,
                f"fixed switch at d = {d_star:g}",
            )
            return
        grid = np.linspace(0.0, 1.0, self.n_switch_grid)
        values = np.array([objective.value_for(_step_at(c)) for c in grid])
        best = int(np.argmin(values))
        self.switch_point = float(grid[best])
        self.switch_grid, self.switch_objectives = grid, values
        self.diagnostics = FitDiagnostics(
            objective=float(values[best]),
            initial_objective=float(values[0]),
            iterations=self.n_switch_grid,
            n_evaluations=self.n_switch_grid,
            time_s=time.perf_counter() - started,
            success=True,
            message=f"grid search over {self.n_switch_grid} switch points: d* = {self.switch_point:g}",
            n_pairs=objective.n_pairs,
            max_constraint_violation=0.0,
        )

    def _params(self) -> dict[str, Any]:
        return {
            **super()._params(),
            "n_switch_grid": self.n_switch_grid,
            "switch_point": self.switch_point,
        }
