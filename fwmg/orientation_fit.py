"""Learned orientation: each frame's rigid prediction of the hand's orientation, blended on SO(3)
with relevances of its own, fitted on the demonstrations' orientations (beyond the paper).

Model. For a reference demo (orientations ``R_t``, frames ``(A_k, b_k)``) and new frames
``(Â_k, b̂_k)``, frame k's rigid prediction is ``Âk Ak^T R_t``; the prediction blends them
geodesically around frame 1's (:func:`fwmg.orientation.blended_orientations`):

    R̂_t = Â1 exp(omega_t) A1^T R_t,    omega_t = sum_{k>=2} g_k(d_t) theta_k u_k,

with ``theta_k u_k = rotvec(Âk' Ak'^T)`` (frame-1 axes) and relevances
``g_k(d) = Phi(d)^T v_k``, ``g_1 = 1 - sum_{k>=2} g_k`` on the same RBF basis as the positions
(:mod:`fwmg.relevance`), ``g_k >= 0`` on a grid. ``g_k = 1`` is frame k's rigid prediction; at
``K = 2`` the blend is the slerp between frame 1's and frame 2's predictions, and ``g = f2`` is
the ``"frame-weighted"`` rule.

Objective. The positions decide the alignment: for every ordered pair (demo ``i``, reference
``k``) the optimal DTW path ``P_ik`` (cells ``(a, b)``, step weights ``c_ab``) between demo
``i``'s positions and demo ``k``'s positions transformed into ``i``'s situation by a position
model. The orientation error of the pair is the weighted mean geodesic angle on that path,

    e_ik(V) = sum_{(a,b) in P_ik} c_ab angle(R_i,a^T R̂_ik,b(V)) / sum c_ab,

(:func:`aligned_orientation_error`, reported in degrees) and the fit minimises the mean over
ordered pairs, by the whitened SLSQP of :func:`fwmg.fit.fit_on_grid`. The paths do not depend on
``V``, so the objective is smooth wherever no angle is 0. Gradient: with ``E = R_a^T R̂_b =
exp(psi)``, a left perturbation ``R̂_b -> exp(delta) R̂_b`` changes the angle by
``(R_a psi / |psi|) . delta`` (``psi^T J_l(psi)^-1 = psi^T``), and
``exp(omega + d omega) = exp(J_l(omega) d omega) exp(omega)`` gives
``delta = Â1 J_l(omega_b) d omega``, so

    d e / d v_k = sum_cells c_ab (R_a psi_ab / |psi_ab|) . (Â1 J_l(omega_b) theta_k u_k) Phi(d_b)
                  / sum c_ab,

with the SO(3) left Jacobian ``J_l(w) = I + (1 - cos t)/t^2 [w]_x + (t - sin t)/t^3 [w]_x^2``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from fwmg.dtw import dtw_path
from fwmg.errors import FitError, InvalidTrajectoryError, NotFittedError
from fwmg.fit import RelevanceFunction, _as_rows, fit_on_grid
from fwmg.fit_diagnostics import FitDiagnostics
from fwmg.frames import Frame
from fwmg.method_protocol import check_frame_weighted_demos
from fwmg.orientation import blended_orientations
from fwmg.progress import progress_index
from fwmg.quaternion import rotations_from_wxyz, rotations_to_wxyz
from fwmg.relevance import (
    DEFAULT_N_BASIS,
    DEFAULT_SPREAD,
    bound_relevances,
    frame_relevances,
    rbf_basis,
)
from fwmg.trajectory import Demonstration
from fwmg.transform import situation_changes, transform_local_frames


def aligned_orientation_error(
    positions_true: ArrayLike,
    orientations_true: ArrayLike,
    positions: ArrayLike,
    orientations: ArrayLike,
) -> float:
    """Mean geodesic angle (degrees) between two pose sequences, aligned by their positions' DTW.

    The optimal symmetric2 DTW path of the positions (:func:`fwmg.dtw_path`, the one J_DTW
    uses), and the mean of ``angle(R_true,a^T R_b)`` over its cells weighted by the step
    weights (2 on diagonal steps, 1 elsewhere).

    Args:
        positions_true: (N, 3) ground-truth positions.
        orientations_true: (N, 4) ``wxyz``.
        positions: (M, 3) generated positions.
        orientations: (M, 4) ``wxyz``.
    """
    result = dtw_path(positions_true, positions)
    a, b = result.path[:, 0], result.path[:, 1]
    R_true = rotations_from_wxyz(orientations_true)
    R = rotations_from_wxyz(orientations)
    if len(R_true) != len(np.asarray(positions_true)) or len(R) != len(np.asarray(positions)):
        raise InvalidTrajectoryError("orientations must have one row per position (wxyz).")
    angles = (R_true[a].inv() * R[b]).magnitude()
    return float(np.degrees(np.sum(result.weights * angles) / np.sum(result.weights)))


def orientations_at_progress(
    orientations: ArrayLike, progress: ArrayLike, d: ArrayLike
) -> NDArray[np.float64]:
    """A demo's orientations (T, 4) ``wxyz`` at its progress ``progress`` (T,), slerped at ``d``.

    Returns (N, 4) ``wxyz``; ``d`` is clipped to [0, 1]. Points where the progress does not
    advance (a pause) take the first of them.
    """
    q = np.asarray(orientations, dtype=np.float64)
    p = np.asarray(progress, dtype=np.float64)
    x = np.clip(np.asarray(d, dtype=np.float64), 0.0, 1.0)
    index = np.interp(x, p, np.arange(len(p), dtype=np.float64))
    lo = np.minimum(np.floor(index).astype(int), len(p) - 1)
    hi = np.minimum(lo + 1, len(p) - 1)
    s = index - lo
    R_lo, R_hi = rotations_from_wxyz(q[lo]), rotations_from_wxyz(q[hi])
    step = Rotation.from_rotvec(s[:, None] * (R_lo.inv() * R_hi).as_rotvec())
    return rotations_to_wxyz(R_lo * step)


def _left_jacobian_apply(omega: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
    """``J_l(omega_t) v_t`` (T, 3) for rotation vectors ``omega`` (T, 3) and vectors ``V`` (T, 3)."""
    t = np.linalg.norm(omega, axis=1)
    small = t < 1e-6
    t_safe = np.where(small, 1.0, t)
    a = np.where(small, 0.5 - t**2 / 24.0, (1.0 - np.cos(t_safe)) / t_safe**2)
    b = np.where(small, 1.0 / 6.0 - t**2 / 120.0, (t_safe - np.sin(t_safe)) / t_safe**3)
    wxv = np.cross(omega, V)
    return np.asarray(V + a[:, None] * wxv + b[:, None] * np.cross(omega, wxv))


@dataclass(frozen=True)
class _OrientationPair:
    """Reference ``k`` predicted in demo ``i``'s situation, on the positions' DTW path."""

    basis: NDArray[np.float64]  # (T_k, Q) Phi(d_k)
    rotvecs: NDArray[np.float64]  # (K - 1, 3) theta_j u_j, frame-1 axes
    A1_new: NDArray[np.float64]  # (3, 3) Â1 (demo i's frame 1)
    local: Rotation  # A1^T R_t of demo k, T_k rotations
    target: Rotation  # R_i,a at the path cells
    cells: NDArray[np.int64]  # b of every path cell
    weights: NDArray[np.float64]  # c_ab / sum c_ab


class OrientationObjective:
    """Mean aligned geodesic error (radians) over ordered pairs, and its gradient in ``V``.

    Args:
        demos: At least 2 demos with orientations and the same ``K >= 2`` frames.
        position_relevance: Relevances ``d -> (T, K)`` of the position model that aligns the
            pairs (its transform of demo k into demo i's situation is DTW-aligned with demo i).
        n_basis: ``Q``. spread: ``h``.
    """

    def __init__(
        self,
        demos: Sequence[Demonstration],
        position_relevance: RelevanceFunction,
        n_basis: int = DEFAULT_N_BASIS,
        spread: float = DEFAULT_SPREAD,
    ) -> None:
        self.n_frames = check_frame_weighted_demos(demos)
        if any(d.orientations is None for d in demos):
            raise FitError("a learned orientation needs demonstrations with orientations.")
        self.n_basis, self.spread = n_basis, spread
        self.pairs: list[_OrientationPair] = []
        for i, demo_i in enumerate(demos):
            for k, demo_k in enumerate(demos):
                if i == k:
                    continue
                d_k = progress_index(demo_k.positions)
                changes = situation_changes(demo_k.frames, demo_i.frames)
                F = np.asarray(position_relevance(d_k), dtype=np.float64)
                X_hat, _ = transform_local_frames(
                    demo_k.frames[0].to_local(demo_k.positions), changes, F[:, 1:]
                )
                path = dtw_path(demo_i.positions, X_hat)
                A1 = demo_k.frames[0].A
                assert demo_i.orientations is not None and demo_k.orientations is not None
                self.pairs.append(
                    _OrientationPair(
                        basis=rbf_basis(d_k, n_basis, spread),
                        rotvecs=np.stack([c.rotvec for c in changes]),
                        A1_new=demo_i.frames[0].A,
                        local=Rotation.from_matrix(A1.T) * rotations_from_wxyz(demo_k.orientations),
                        target=rotations_from_wxyz(demo_i.orientations)[path.path[:, 0]],
                        cells=path.path[:, 1],
                        weights=path.weights / path.weights.sum(),
                    )
                )

    @property
    def n_pairs(self) -> int:
        return len(self.pairs)

    def value(self, v: NDArray[np.float64]) -> float:
        """Mean over ordered pairs of the aligned mean angle (radians)."""
        return self.value_and_gradient(v, with_gradient=False)[0]

    def value_and_gradient(
        self, v: NDArray[np.float64], with_gradient: bool = True
    ) -> tuple[float, NDArray[np.float64]]:
        """The objective and its gradient, shaped like ``v`` ((Q,) or (K - 1, Q))."""
        v = np.asarray(v, dtype=np.float64)
        V = _as_rows(v)
        total = 0.0
        grad = np.zeros_like(V)
        for pair in self.pairs:
            G = np.stack([pair.basis @ v_k for v_k in V], axis=1)  # (T_k, K - 1)
            omega = G @ pair.rotvecs  # (T_k, 3), frame-1 axes
            predicted = Rotation.from_matrix(pair.A1_new) * Rotation.from_rotvec(omega) * pair.local
            psi = (pair.target.inv() * predicted[pair.cells]).as_rotvec()  # (P, 3)
            angle = np.linalg.norm(psi, axis=1)
            total += float(pair.weights @ angle)
            if not with_gradient:
                continue
            unit = np.where(angle[:, None] > 1e-12, psi / np.maximum(angle, 1e-12)[:, None], 0.0)
            direction = pair.target.apply(unit) * pair.weights[:, None]  # (P, 3), world
            per_sample = np.zeros((len(pair.basis), 3))
            np.add.at(per_sample, pair.cells, direction)
            per_sample_local = per_sample @ pair.A1_new  # Â1^T (.), frame-1 axes
            for j in range(V.shape[0]):
                Jphi = _left_jacobian_apply(omega, np.broadcast_to(pair.rotvecs[j], omega.shape))
                grad[j] += pair.basis.T @ np.einsum("ta,ta->t", per_sample_local, Jphi)
        return total / self.n_pairs, grad.reshape(v.shape) / self.n_pairs


class LearnedOrientation:
    """Orientation relevances ``g_k(d)`` fitted on the demos' orientations (module docstring).

    Args:
        n_basis: ``Q`` of the relevances' RBF basis.
        spread: ``h``.
        n_grid: Progress values where ``g_k >= 0`` is imposed.
        max_iter: SLSQP iterations.

    Attributes:
        v: Fitted weights, (Q,) with two frames, (K - 1, Q) with K.
        n_frames: ``K``.
        diagnostics: :class:`fwmg.FitDiagnostics`; ``objective`` is the mean aligned angle in
            radians.
    """

    def __init__(
        self,
        n_basis: int = DEFAULT_N_BASIS,
        spread: float = DEFAULT_SPREAD,
        n_grid: int = 100,
        max_iter: int = 200,
    ) -> None:
        self.n_basis, self.spread = int(n_basis), float(spread)
        self.n_grid, self.max_iter = int(n_grid), int(max_iter)
        self.v: NDArray[np.float64] | None = None
        self.n_frames = 2
        self.diagnostics: FitDiagnostics | None = None

    def fit(
        self, demos: Sequence[Demonstration], position_relevance: RelevanceFunction
    ) -> LearnedOrientation:
        """Fit ``g`` on ``demos`` (with orientations), aligned by ``position_relevance``.

        Args:
            demos: At least 2 demos with orientations and the same ``K >= 2`` frames.
            position_relevance: ``d -> (T, K)`` of the position model whose transforms align
                the pairs, e.g. ``FrameWeightedGenerator(orientation=None).fit(demos).relevance``
                (``FrameWeightedGenerator(orientation="learned")`` fits both).

        Raises:
            FitError: fewer than 2 demos, or demos without orientations.
        """
        start = time.perf_counter()
        objective = OrientationObjective(demos, position_relevance, self.n_basis, self.spread)
        self.n_frames = objective.n_frames
        self.v, self.diagnostics = fit_on_grid(
            objective,
            self.n_basis,
            self.spread,
            self.n_grid,
            self.max_iter,
            ftol=1e-9,
            start=start,
        )
        return self

    def relevance(self, d: ArrayLike) -> NDArray[np.float64]:
        """Orientation relevances ``g_k(d)``, (len(d), K), rows summing to 1."""
        if self.v is None:
            raise NotFittedError("LearnedOrientation.relevance needs fit(demos) first.")
        d_arr = np.atleast_1d(np.asarray(d, dtype=np.float64)).ravel()
        basis = rbf_basis(d_arr, self.n_basis, self.spread)
        return bound_relevances(frame_relevances(basis, _as_rows(self.v)))

    def orientations(
        self,
        reference: Demonstration,
        frames_new: Sequence[Frame],
        progress: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """The reference's orientations blended into ``frames_new``, (N, 4) ``wxyz``.

        Args:
            reference: A demonstration with orientations and the model's ``K`` frames.
            frames_new: The new situation's ``K`` frames.
            progress: Progress values (N,) to evaluate at (a generated path's own progress
                index); the reference's orientation at the same progress is blended. None:
                the reference's samples and progress.
        """
        if reference.orientations is None:
            raise InvalidTrajectoryError("the reference demonstration has no orientations.")
        d_ref = progress_index(reference.positions)
        if progress is None:
            d, Q = d_ref, reference.orientations
        else:
            d = np.asarray(progress, dtype=np.float64)
            Q = orientations_at_progress(reference.orientations, d_ref, d)
        return blended_orientations(Q, reference.frames, frames_new, self.relevance(d))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe state (for saving with a model)."""
        if self.v is None:
            raise NotFittedError("LearnedOrientation.to_dict needs fit(demos) first.")
        return {
            "n_basis": self.n_basis,
            "spread": self.spread,
            "n_grid": self.n_grid,
            "max_iter": self.max_iter,
            "v": np.asarray(self.v).tolist(),
            "diagnostics": None if self.diagnostics is None else self.diagnostics.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LearnedOrientation:
        model = cls(data["n_basis"], data["spread"], data["n_grid"], data["max_iter"])
        model.v = np.asarray(data["v"], dtype=np.float64)
        model.n_frames = 2 if model.v.ndim == 1 else model.v.shape[0] + 1
        if data.get("diagnostics") is not None:
            model.diagnostics = FitDiagnostics.from_dict(data["diagnostics"])
        return model
