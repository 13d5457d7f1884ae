"""What a relevance fit did (:class:`FitDiagnostics`): the objective before and after, SLSQP's
iterations, evaluations, time and verdict, the constraint violation and the basis rank."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class FitDiagnostics:
    """What the fit did.

    Attributes:
        objective: Exact mean normalised DTW over the ordered pairs at the returned ``w``.
        initial_objective: The same at the initial ``w``.
        iterations: SLSQP iterations.
        n_evaluations: Objective (with gradient) evaluations.
        time_s: Wall time of the fit, seconds.
        success: SLSQP's success flag.
        message: SLSQP's exit message.
        n_pairs: Number of ordered pairs ``M (M-1)``.
        max_constraint_violation: Largest violation of ``f_k >= 0`` (every frame's) on the
            grid; with two frames, of ``0 <= f2 <= 1``.
        basis_rank: Number of singular values of the grid basis kept (see the module
            docstring); None for fits without a basis (the fixed ablations).
    """

    objective: float
    initial_objective: float
    iterations: int
    n_evaluations: int
    time_s: float
    success: bool
    message: str
    n_pairs: int
    max_constraint_violation: float
    basis_rank: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FitDiagnostics:
        return cls(**{k: data[k] for k in cls.__dataclass_fields__ if k in data})
