"""Synthetic two-frame demonstrations with a known frame-2 relevance (for tests and demos).

One base path, from just above frame 1 over an arc to just above frame 2, is transformed with
a known sigmoid ``f2`` (:func:`synthetic_f2`) into situations whose frame-2 pose relative to
frame 1 differs clearly (random offsets of 10-25 cm and tilts of 15-40 degrees). Everything is
drawn from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation, Slerp

from fwmg.errors import FwmgError
from fwmg.frames import Frame
from fwmg.orientation import frame_weighted_orientations, rotations_to_wxyz
from fwmg.progress import progress_index
from fwmg.trajectory import Demonstration
from fwmg.transform import transform_trajectory

SIGMOID_SLOPE = 10.0
"""Slope of the true relevance ``f2(d) = 1 / (1 + exp(-slope (d - 0.5)))``."""


def synthetic_f2(d: ArrayLike) -> NDArray[np.float64]:
    """The true relevance of frame 2 used by :func:`make_synthetic_demos`, shape like ``d``."""
    d_arr = np.asarray(d, dtype=np.float64)
    return np.asarray(1.0 / (1.0 + np.exp(-SIGMOID_SLOPE * (d_arr - 0.5))))


def base_situation() -> list[Frame]:
    """Frames ``[frame 1, frame 2]`` of the base path (world, metres)."""
    frame1 = Frame(Rotation.from_euler("z", 20, degrees=True).as_matrix(), [0.45, -0.25, 0.10])
    frame2 = Frame(
        Rotation.from_euler("xz", [25, -10], degrees=True).as_matrix(), [0.50, 0.25, 0.35]
    )
    return [frame1, frame2]


def base_path(n_points: int = 110) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The base path (positions (T, 3), orientations (T, 4) wxyz) in :func:`base_situation`.

    A cubic Bezier curve from 5 cm above frame 1 to 8 cm along frame 2's z axis, lifted in
    between; orientations slerp from pointing down to frame 2's orientation turned over.
    """
    frame1, frame2 = base_situation()
    p0 = frame1.to_world([0.0, 0.0, 0.05])
    p3 = frame2.to_world([0.0, 0.0, 0.08])
    p1 = p0 + np.array([0.0, 0.05, 0.25])
    p2 = frame2.to_world([0.0, 0.0, 0.30])
    s = np.linspace(0.0, 1.0, n_points)[:, None]
    X = (1 - s) ** 3 * p0 + 3 * (1 - s) ** 2 * s * p1 + 3 * (1 - s) * s**2 * p2 + s**3 * p3
    down = Rotation.from_euler("x", 180, degrees=True)
    keys = Rotation.concatenate(
        [Rotation.from_matrix(frame1.A) * down, Rotation.from_matrix(frame2.A) * down]
    )
    orientations = rotations_to_wxyz(Slerp(np.array([0.0, 1.0]), keys)(s[:, 0]))
    return X, orientations


def sample_situation(rng: np.random.Generator) -> list[Frame]:
    """A random situation ``[frame 1, frame 2]`` around the base one.

    Frame 1 moves by up to 15 cm in x, y and turns by up to 60 degrees about z; frame 2,
    relative to frame 1, moves by 10-25 cm and tilts by 15-40 degrees about a random axis.
    """
    base1, base2 = base_situation()
    base2_in_1 = base2.relative_to(base1)
    yaw = Rotation.from_euler("z", rng.uniform(-60, 60), degrees=True)
    frame1 = Frame(
        (yaw * Rotation.from_matrix(base1.A)).as_matrix(),
        base1.b + np.array([*rng.uniform(-0.15, 0.15, 2), 0.0]),
    )
    direction = rng.normal(size=3)
    offset = direction / np.linalg.norm(direction) * rng.uniform(0.10, 0.25)
    axis = rng.normal(size=3)
    tilt = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.deg2rad(rng.uniform(15, 40)))
    frame2_in_1 = Frame(
        (tilt * Rotation.from_matrix(base2_in_1.A)).as_matrix(), base2_in_1.b + offset
    )
    return [frame1, frame1.compose(frame2_in_1)]


def make_synthetic_demos(
    n: int, rng: np.random.Generator, n_points: int = 110
) -> list[Demonstration]:
    """``n`` two-frame demonstrations: the base path moved by :func:`synthetic_f2`.

    Args:
        n: Number of demonstrations (>= 1).
        rng: Source of all randomness (situations).
        n_points: Points per demonstration.

    Returns:
        Demonstrations with positions (n_points, 3), orientations (n_points, 4) ``wxyz``
        (frame-weighted with the same ``f2``) and 2 frames; ``metadata["synthetic"] = True``.
    """
    if n < 1 or n_points < 2:
        raise FwmgError(f"need n >= 1 demos and n_points >= 2, got n={n}, n_points={n_points}.")
    X, orientations = base_path(n_points)
    frames_base = base_situation()
    f2 = synthetic_f2(progress_index(X))
    demos = []
    for _ in range(n):
        frames = sample_situation(rng)
        demos.append(
            Demonstration(
                positions=transform_trajectory(X, frames_base, frames, f2),
                frames=frames,
                orientations=frame_weighted_orientations(orientations, frames_base, frames, f2),
                metadata={"synthetic": True},
            )
        )
    return demos
