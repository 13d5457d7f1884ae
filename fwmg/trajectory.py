"""Value types for motions: a ``Trajectory`` (what a method generates) and a
``Demonstration`` (a trajectory with the task frames of its situation).

Shapes: positions (T, 3) in metres, world frame; orientations (T, 4) unit quaternions in
``wxyz`` order (MuJoCo's); gripper (T,) command in [0, 1], 0 open and 1 closed; time (T,)
seconds, non-decreasing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.errors import InvalidDemonstrationError, InvalidTrajectoryError
from fwmg.frames import Frame

MIN_PATH_LENGTH = 1e-9
"""A demonstration whose path is shorter than this (metres) has no progress index."""

GRIPPER_CLOSED_THRESHOLD = 0.5
"""A gripper command at or above this is closed (commands are 0 open, 1 closed)."""


def gripper_closed(gripper: ArrayLike) -> NDArray[np.bool_]:
    """Whether each gripper command (T,) is closed (``>= GRIPPER_CLOSED_THRESHOLD``)."""
    return np.asarray(gripper) >= GRIPPER_CLOSED_THRESHOLD


def _as_positions(positions: ArrayLike, what: str = "positions") -> NDArray[np.float64]:
    X = np.array(positions, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != 3:
        raise InvalidTrajectoryError(f"{what} must have shape (T, 3), got {X.shape}.")
    if X.shape[0] < 2:
        raise InvalidTrajectoryError(f"{what} needs at least 2 points, got {X.shape[0]}.")
    if not np.all(np.isfinite(X)):
        bad = int(np.count_nonzero(~np.isfinite(X).all(axis=1)))
        raise InvalidTrajectoryError(f"{what} contain NaN or inf in {bad} of {X.shape[0]} points.")
    return X


def _as_per_point(
    values: ArrayLike | None, n: int, width: int | None, what: str
) -> NDArray[np.float64] | None:
    if values is None:
        return None
    arr = np.array(values, dtype=np.float64)
    expected: tuple[int, ...] = (n,) if width is None else (n, width)
    if arr.shape != expected:
        raise InvalidTrajectoryError(f"{what} must have shape {expected}, got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InvalidTrajectoryError(f"{what} contain NaN or inf; they must be finite.")
    return arr


def _as_quaternions(values: ArrayLike | None, n: int) -> NDArray[np.float64] | None:
    q = _as_per_point(values, n, 4, "orientations (wxyz quaternions)")
    if q is None:
        return None
    norms = np.linalg.norm(q, axis=1)
    if np.any(norms < 1e-9):
        raise InvalidTrajectoryError(
            "orientations contain a zero quaternion; use unit wxyz quaternions."
        )
    return np.asarray(q / norms[:, None])


def _as_time(values: ArrayLike | None, n: int) -> NDArray[np.float64] | None:
    t = _as_per_point(values, n, None, "time")
    if t is not None and np.any(np.diff(t) < 0):
        raise InvalidTrajectoryError("time must be non-decreasing.")
    return t


def _freeze(*arrays: NDArray[np.float64] | None) -> None:
    for a in arrays:
        if a is not None:
            a.setflags(write=False)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A generated motion.

    Attributes:
        positions: (T, 3) world positions.
        orientations: (T, 4) ``wxyz`` quaternions, or None.
        gripper: (T,) gripper command (0 open, 1 closed), or None.
        time: (T,) seconds, or None (untimed path).
        covariances: (T, 3, 3) position covariances (probabilistic methods), or None.
        progress: (T,) progress index of each point, or None.
    """

    positions: NDArray[np.float64]
    orientations: NDArray[np.float64] | None = None
    gripper: NDArray[np.float64] | None = None
    time: NDArray[np.float64] | None = None
    covariances: NDArray[np.float64] | None = None
    progress: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        X = _as_positions(self.positions)
        n = X.shape[0]
        set_ = object.__setattr__
        set_(self, "positions", X)
        set_(self, "orientations", _as_quaternions(self.orientations, n))
        set_(self, "gripper", _as_per_point(self.gripper, n, None, "gripper"))
        set_(self, "time", _as_time(self.time, n))
        if self.covariances is not None:
            C = np.array(self.covariances, dtype=np.float64)
            if C.shape != (n, 3, 3):
                raise InvalidTrajectoryError(
                    f"covariances must have shape {(n, 3, 3)}, got {C.shape}."
                )
            set_(self, "covariances", C)
        set_(self, "progress", _as_per_point(self.progress, n, None, "progress"))
        _freeze(
            self.positions,
            self.orientations,
            self.gripper,
            self.time,
            self.covariances,
            self.progress,
        )

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    def to_demonstration(
        self, frames: Sequence[Frame], metadata: Mapping[str, Any] | None = None
    ) -> Demonstration:
        """This trajectory as a demonstration in the situation ``frames`` (for augmentation)."""
        return Demonstration(
            positions=self.positions,
            frames=list(frames),
            orientations=self.orientations,
            gripper=self.gripper,
            time=self.time,
            metadata=dict(metadata or {}),
        )


@dataclass(frozen=True, eq=False)
class Demonstration:
    """A demonstrated motion with the task frames of its situation.

    Attributes:
        positions: (T, 3) world positions, at least 2 points, non-zero path length.
        frames: the task frames; frame 1 (index 0) is where the motion starts, frame 2
            (index 1) where it ends. Segmented tasks may carry more frames.
        orientations: (T, 4) ``wxyz`` quaternions, or None.
        gripper: (T,) gripper command (0 open, 1 closed), or None.
        time: (T,) seconds, or None.
        metadata: free-form JSON-serialisable information (task, situation, seed, source).
    """

    positions: NDArray[np.float64]
    frames: Sequence[Frame]
    orientations: NDArray[np.float64] | None = None
    gripper: NDArray[np.float64] | None = None
    time: NDArray[np.float64] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        X = _as_positions(self.positions)
        n = X.shape[0]
        length = float(np.linalg.norm(np.diff(X, axis=0), axis=1).sum())
        if length < MIN_PATH_LENGTH:
            raise InvalidTrajectoryError(
                f"positions form a zero-length path (length {length:.3g} m, all points equal); "
                "a demonstration must move."
            )
        frames = tuple(self.frames) if self.frames is not None else ()
        if len(frames) < 2:
            raise InvalidDemonstrationError(
                f"a demonstration needs at least 2 task frames, got {len(frames)}."
            )
        for i, f in enumerate(frames):
            if not isinstance(f, Frame):
                raise InvalidDemonstrationError(
                    f"frames[{i}] is {type(f).__name__}; every frame must be a fwmg.Frame."
                )
        set_ = object.__setattr__
        set_(self, "positions", X)
        set_(self, "frames", frames)
        set_(self, "orientations", _as_quaternions(self.orientations, n))
        set_(self, "gripper", _as_per_point(self.gripper, n, None, "gripper"))
        set_(self, "time", _as_time(self.time, n))
        set_(self, "metadata", dict(self.metadata))
        _freeze(self.positions, self.orientations, self.gripper, self.time)

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_frames(self) -> int:
        return len(self.frames)


def check_same_frame_count(demos: Sequence[Demonstration]) -> int:
    """Return the common number of frames of ``demos``, or raise if they differ."""
    counts = [d.n_frames for d in demos]
    if len(set(counts)) > 1:
        raise InvalidDemonstrationError(
            f"all demonstrations must have the same number of frames, got {counts}."
        )
    return counts[0]
