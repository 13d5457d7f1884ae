"""Cartesian DMP baseline, wrapping the ``movement_primitives`` library (dfki-ric).

A dynamic movement primitive (Ijspeert et al., "Dynamical movement primitives: learning
attractor models for motor behaviors", Neural Computation 25(2), 2013) is fitted to one
reference demonstration and replayed with a new start and goal: the start is the reference's
first point carried rigidly with frame 1 into the new frame 1, the goal its last point carried
rigidly with frame 2 into the new frame 2. With orientations, ``movement_primitives``'
``CartesianDMP`` (position + ``wxyz`` quaternion, the library's order too) is used and the start
and goal orientations are carried the same way; without, a 3-D ``DMP``.

``movement_primitives`` (and its ``pytransform3d`` dependency) is imported inside the class,
so ``fwmg`` imports without it; it is in the ``dmp`` extra.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fwmg.errors import FitError, InvalidDemonstrationError, NotFittedError
from fwmg.frames import Frame
from fwmg.method_protocol import check_demonstrations
from fwmg.quaternion import rotations_from_wxyz, wxyz_from_matrix
from fwmg.reference import DEFAULT_ROTATION_WEIGHT, situation_distance
from fwmg.trajectory import Demonstration, Trajectory


def nearest_situation_index(demos: Sequence[Demonstration], frames: Sequence[Frame]) -> int:
    """Index of the demo whose situation is nearest to ``frames``: the generator's rule
    (:func:`fwmg.situation_distance`, frame 2 seen from frame 1, 0.1 m per radian)."""
    costs = [situation_distance(d.frames, frames, DEFAULT_ROTATION_WEIGHT) for d in demos]
    return int(np.argmin(costs))


ROLLOUT_CACHE_SIZE = 64
"""Open-loop rollouts a fitted :class:`DMPMethod` keeps (``DMPMethod._rollout``)."""


class DMPMethod:
    """DMP fitted to a reference demo, replayed from the new start to the new goal.

    Args:
        n_weights_per_dim: radial basis functions of the forcing term per dimension.
        reference: index of the training demo to imitate; None picks, per situation, the demo
            whose frame 2 (seen from frame 1) is nearest to the new one
            (``nearest_situation_index``), so every demo is imitated at fit time.
        use_orientations: imitate orientations with a Cartesian DMP when the demos have them.
        int_dt: integration step of the DMP, seconds of its (normalised) time.
        regularization: ridge coefficient of the forcing-term regression.
    """

    def __init__(
        self,
        n_weights_per_dim: int = 20,
        reference: int | None = None,
        use_orientations: bool = True,
        int_dt: float = 0.001,
        regularization: float = 1e-8,
    ) -> None:
        if int(n_weights_per_dim) < 1:
            raise FitError(f"n_weights_per_dim must be >= 1, got {n_weights_per_dim}.")
        self.n_weights_per_dim = int(n_weights_per_dim)
        self.reference = reference
        self.use_orientations = bool(use_orientations)
        self.int_dt = float(int_dt)
        self.regularization = float(regularization)
        self._demos: list[Demonstration] = []
        self._dmps: list[Any] = []
        self._oriented = False
        self._rollouts: dict[tuple[int, bytes], NDArray[np.float64]] = {}

    def __repr__(self) -> str:
        return (
            f"DMPMethod(n_weights_per_dim={self.n_weights_per_dim}, reference={self.reference}, "
            f"use_orientations={self.use_orientations})"
        )

    @staticmethod
    def _time(demo: Demonstration) -> NDArray[np.float64]:
        if demo.time is not None and demo.time[-1] > demo.time[0]:
            return np.asarray(demo.time - demo.time[0])
        return np.linspace(0.0, 1.0, len(demo))

    def _make_dmp(self, demo: Demonstration) -> Any:
        from movement_primitives.dmp import DMP, CartesianDMP

        t = self._time(demo)
        # A uniform grid of the demo's length: the DMP's output samples are the demo's.
        dt = float(t[-1]) / (len(demo) - 1)
        grid = np.linspace(0.0, float(t[-1]), len(demo))
        kwargs = {
            "execution_time": float(t[-1]),
            "dt": dt,
            "n_weights_per_dim": self.n_weights_per_dim,
            "int_dt": min(self.int_dt, dt),
        }
        if self._oriented:
            assert demo.orientations is not None
            Y = np.hstack([demo.positions, demo.orientations])
            dmp = CartesianDMP(**kwargs)
        else:
            Y = demo.positions
            dmp = DMP(n_dims=3, **kwargs)
        Y = np.asarray([np.interp(grid, t, y) for y in Y.T]).T
        if self._oriented:
            Y[:, 3:] /= np.linalg.norm(Y[:, 3:], axis=1, keepdims=True)
        dmp.imitate(grid, Y, regularization_coefficient=self.regularization)
        return dmp

    def fit(self, demos: Sequence[Demonstration]) -> DMPMethod:
        """Imitate the reference demo (or every demo when ``reference`` is None).

        Raises:
            InvalidDemonstrationError: a demo is not a Demonstration or has fewer than 2 frames.
            FitError: no demos, or ``reference`` out of range.
        """
        demos = check_demonstrations(demos, "the DMP baseline")
        if self.reference is not None and not -len(demos) <= self.reference < len(demos):
            raise FitError(
                f"reference={self.reference} is out of range for {len(demos)} demonstrations; "
                f"use 0..{len(demos) - 1} or None (nearest situation)."
            )
        self._oriented = self.use_orientations and all(d.orientations is not None for d in demos)
        self._demos = demos
        chosen = range(len(demos)) if self.reference is None else [self.reference % len(demos)]
        self._dmps = [self._make_dmp(demos[i]) if i in chosen else None for i in range(len(demos))]
        self._rollouts = {}
        return self

    def _rollout(
        self, index: int, start_y: NDArray[np.float64], goal_y: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Demo ``index``'s DMP run open loop from ``start_y`` to ``goal_y``: (T, 3 or 7), a new
        array. The rollout is a function of these alone (its forcing term is fixed at fit
        time), and movement_primitives integrates orientations in Python (its compiled step
        is not in the PyPI wheel), about 0.3 s for a demo segment; a plan choice generates the
        same segment for several candidates, so the last :data:`ROLLOUT_CACHE_SIZE` rollouts
        are kept."""
        key = (index, np.concatenate([start_y, goal_y]).tobytes())
        Y = self._rollouts.get(key)
        if Y is None:
            dmp = self._dmps[index]
            dmp.configure(start_y=start_y, goal_y=goal_y)
            _, rolled = dmp.open_loop()
            Y = np.asarray(rolled)[: len(self._demos[index])]
            if len(self._rollouts) >= ROLLOUT_CACHE_SIZE:
                self._rollouts.pop(next(iter(self._rollouts)))  # the oldest
            self._rollouts[key] = Y
        return Y.copy()

    def generate(
        self, frames: Sequence[Frame], rng: np.random.Generator | None = None
    ) -> Trajectory:
        """Replay the reference's DMP from the new start to the new goal.

        Args:
            frames: new frames 1 and 2 (further frames are ignored).
            rng: unused (a DMP rollout is deterministic); accepted for the Method protocol.

        Returns:
            Trajectory with the reference's number of points, orientations when fitted with
            them, and the reference's time stamps when it had them.
        """
        del rng
        if not self._demos:
            raise NotFittedError("DMPMethod is not fitted; call fit(demos) before generate.")
        frames = list(frames)
        if len(frames) < 2 or not all(isinstance(f, Frame) for f in frames):
            raise InvalidDemonstrationError(
                f"generate needs frames 1 and 2 as fwmg.Frame objects, got {len(frames)}."
            )
        if self.reference is None:
            index = nearest_situation_index(self._demos, frames)
        else:
            index = self.reference % len(self._demos)
        demo = self._demos[index]
        old1, old2 = demo.frames[0], demo.frames[1]
        new1, new2 = frames[0], frames[1]
        start = new1.to_world(old1.to_local(demo.positions[0]))
        goal = new2.to_world(old2.to_local(demo.positions[-1]))
        if self._oriented:
            assert demo.orientations is not None
            q_start = wxyz_from_matrix(
                new1.A @ old1.A.T @ rotations_from_wxyz(demo.orientations[0]).as_matrix()
            )
            q_goal = wxyz_from_matrix(
                new2.A @ old2.A.T @ rotations_from_wxyz(demo.orientations[-1]).as_matrix()
            )
            start_y, goal_y = np.r_[start, q_start], np.r_[goal, q_goal]
        else:
            start_y, goal_y = start, goal
        Y = self._rollout(index, start_y, goal_y)
        return Trajectory(
            positions=Y[:, :3],
            orientations=Y[:, 3:] if self._oriented else None,
            time=None if demo.time is None else np.linspace(demo.time[0], demo.time[-1], len(Y)),
        )
