"""Synthetic two-frame demonstrations with a known frame-2 relevance (for tests and demos).

One base path is moved by a known sigmoid relevance ``f2`` (:func:`synthetic_f2`) into
situations whose frame 2 sits at a clearly different place relative to frame 1, and whose
frame 1 has a random pose in the world.

The construction makes the data exactly consistent with the method, so a correct fit
reproduces every demo from every other one (training error ~0) and recovers ``f2``:

* the base path is a straight line (in frame-1 coordinates) towards frame 2, and every
  situation offsets frame 2 by a vector of the same length ``offset`` perpendicular to that
  line. Then ``|Δx_t + Δf_t δ_i|`` is the same for every demo ``i``, so all demos share one
  progress index ``d`` (eq. 1), and the transformation between any two of them with
  ``f2(d)`` is exact;
* the relevance used is ``f2`` of that shared progress index (a fixed point, found by
  iteration), not of the base path's;
* frame 2's orientation relative to frame 1 is the same in every situation (rotations of
  frame 2 about different centres do not compose exactly under the method).

Everything random is drawn from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation, Slerp

from fwmg.errors import FwmgError
from fwmg.frames import Frame
from fwmg.progress import progress_index
from fwmg.quaternion import rotations_to_wxyz
from fwmg.trajectory import Demonstration

SIGMOID_SLOPE = 10.0
"""Slope of the true relevance ``f2(d) = 1 / (1 + exp(-slope (d - 0.5)))``."""

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))
"""Radians between the offset directions of consecutive synthetic demos (~137.5 degrees)."""

DEFAULT_OFFSET = 0.15
"""Distance (m) between frame 2's position in a situation and in the base situation."""


def synthetic_f2(d: ArrayLike) -> NDArray[np.float64]:
    """The true relevance of frame 2 used by :func:`make_synthetic_demos`, shape like ``d``."""
    d_arr = np.asarray(d, dtype=np.float64)
    return np.asarray(1.0 / (1.0 + np.exp(-SIGMOID_SLOPE * (d_arr - 0.5))))


def base_frame2_in_frame1() -> Frame:
    """Frame 2 of the base situation expressed in frame 1 (35 cm away, tilted 25 degrees)."""
    A = Rotation.from_euler("xz", [25, -10], degrees=True).as_matrix()
    return Frame(A, [0.10, 0.50, 0.25])


def base_path_local(n_points: int = 110) -> NDArray[np.float64]:
    """The base path in frame-1 coordinates, (n_points, 3): a straight line, evenly sampled,
    from 5 cm above frame 1 to 8 cm along the base frame 2's z axis."""
    frame2 = base_frame2_in_frame1()
    start = np.array([0.0, 0.0, 0.05])
    end = frame2.to_world([0.0, 0.0, 0.08])
    s = np.linspace(0.0, 1.0, n_points)[:, None]
    return np.asarray((1 - s) * start + s * end)


def _perpendicular_basis(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    """Two unit vectors (2, 3) orthogonal to ``direction`` and to each other."""
    e = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(e[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(e, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(e, u)])


def shared_relevance(
    X_local: NDArray[np.float64], offset: float, tol: float = 1e-14, max_iter: int = 200
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Progress ``d`` (T,) shared by every synthetic demo and ``f2(d)`` (T,) (fixed point).

    Solves ``f = synthetic_f2(progress_index(X + f δ))`` for any ``δ`` perpendicular to the
    line with ``|δ| = offset`` (all give the same ``d``).
    """
    direction = X_local[-1] - X_local[0]
    delta = offset * _perpendicular_basis(direction)[0]
    f = synthetic_f2(progress_index(X_local))
    for _ in range(max_iter):
        d = progress_index(X_local + f[:, None] * delta)
        f_next = synthetic_f2(d)
        if np.max(np.abs(f_next - f)) < tol:
            return d, f_next
        f = f_next
    raise FwmgError("the synthetic relevance fixed point did not converge; use a smaller offset.")


def sample_situation(rng: np.random.Generator, offset: float = DEFAULT_OFFSET) -> list[Frame]:
    """A random situation ``[frame 1, frame 2]`` (a ``fwmg.SituationSampler``).

    See :func:`sample_situation_and_offset`.
    """
    return sample_situation_and_offset(rng, offset)[0]


def sample_situation_and_offset(
    rng: np.random.Generator, offset: float = DEFAULT_OFFSET, direction: float | None = None
) -> tuple[list[Frame], NDArray[np.float64]]:
    """A random situation ``[frame 1, frame 2]`` and frame 2's offset ``δ`` (3,) in frame 1.

    Frame 1 sits at (0.45, -0.25, 0.10) m +- 15 cm in x and y, turned by up to 60 degrees
    about z. Frame 2, in frame-1 coordinates, is the base frame 2 moved by ``offset`` metres
    in a direction perpendicular to the base path: at angle ``direction`` (radians) about
    the path, uniformly random when None.
    """
    yaw = rng.uniform(-np.pi / 3, np.pi / 3)
    position = np.array([0.45, -0.25, 0.10]) + np.array([*rng.uniform(-0.15, 0.15, 2), 0.0])
    frame1 = Frame(Rotation.from_euler("z", yaw).as_matrix(), position)
    X = base_path_local(2)
    basis = _perpendicular_basis(X[-1] - X[0])
    phi = rng.uniform(0.0, 2 * np.pi) if direction is None else direction
    delta = offset * (np.cos(phi) * basis[0] + np.sin(phi) * basis[1])
    frame2_local = base_frame2_in_frame1()
    frame2 = frame1.compose(Frame(frame2_local.A, frame2_local.b + delta))
    return [frame1, frame2], delta


def make_synthetic_demos(
    n: int, rng: np.random.Generator, n_points: int = 110, offset: float = DEFAULT_OFFSET
) -> list[Demonstration]:
    """``n`` two-frame demonstrations: the base path moved by :func:`synthetic_f2`.

    Args:
        n: Number of demonstrations (>= 1).
        rng: Source of all randomness (the situations).
        n_points: Points per demonstration (>= 2).
        offset: Distance (m) of each situation's frame 2 from the base one, in frame 1.

    Returns:
        Demonstrations with positions (n_points, 3), orientations (n_points, 4) ``wxyz``
        (slerped from pointing down to frame 2's orientation turned over, rigid with the
        frames), 2 frames, and ``metadata = {"synthetic": True, "offset_in_frame1": δ}``.
    """
    if n < 1 or n_points < 2:
        raise FwmgError(f"need n >= 1 demos and n_points >= 2, got n={n}, n_points={n_points}.")
    if not 0 < offset < 0.5:
        raise FwmgError(f"offset must be in (0, 0.5) m, got {offset}.")
    X_local = base_path_local(n_points)
    d, f2 = shared_relevance(X_local, offset)
    down = Rotation.from_euler("x", np.pi)
    keys = Rotation.concatenate([down, Rotation.from_matrix(base_frame2_in_frame1().A) * down])
    orientations_local = Slerp(np.array([0.0, 1.0]), keys)(d)
    # Golden-angle directions (jittered by up to 5 degrees) keep the situations apart: for
    # n <= 6 any two offsets differ by at least ~27 degrees, i.e. ~0.45 * offset.
    first = rng.uniform(0.0, 2 * np.pi)
    demos = []
    for i in range(n):
        direction = first + i * GOLDEN_ANGLE + rng.uniform(-1.0, 1.0) * np.deg2rad(5.0)
        frames, delta = sample_situation_and_offset(rng, offset, direction)
        positions_local = X_local + f2[:, None] * delta
        world_rotation = Rotation.from_matrix(frames[0].A)
        demos.append(
            Demonstration(
                positions=frames[0].to_world(positions_local),
                frames=frames,
                orientations=rotations_to_wxyz(world_rotation * orientations_local),
                metadata={"synthetic": True, "offset_in_frame1": delta.tolist()},
            )
        )
    return demos


def synthetic_relevances(d: ArrayLike, n_frames: int) -> NDArray[np.float64]:
    """True relevances (T, K) of :func:`make_synthetic_frame_demos`: normalised Gaussian bumps,
    frame k's centred at ``d = (k - 1) / (K - 1)`` (width 0.18), so every row sums to 1."""
    d_arr = np.atleast_1d(np.asarray(d, dtype=np.float64))
    centres = np.linspace(0.0, 1.0, n_frames)
    bumps = np.exp(-(((d_arr[:, None] - centres[None, :]) / 0.18) ** 2))
    return np.asarray(bumps / bumps.sum(axis=1, keepdims=True))


def base_frames_in_frame1(n_frames: int) -> list[Frame]:
    """The base situation's frames in frame 1 (frame 1 the identity), for ``K >= 2`` frames:
    frame k sits along a bent line, ``0.5 (k - 1) / (K - 1)`` m out, tilted a little."""
    frames = [Frame.identity()]
    for k in range(1, n_frames):
        s = k / (n_frames - 1)
        A = Rotation.from_euler("xz", [20 * s, -15 * s], degrees=True).as_matrix()
        frames.append(Frame(A, [0.5 * s, 0.25 * np.sin(np.pi * s), 0.2 * s]))
    return frames


def make_synthetic_frame_demos(
    n: int, rng: np.random.Generator, n_frames: int = 3, n_points: int = 110
) -> list[Demonstration]:
    """``n`` demonstrations with ``n_frames`` frames, made by the K-frame method itself.

    A base path (in frame 1: a smooth curve through 5 cm above each base frame,
    :func:`base_frames_in_frame1`) and its orientations (pointing down, turned with each
    frame) are transformed into random situations (frame 1 anywhere in the world, every other
    frame moved up to 10 cm and turned up to 20 degrees in frame 1) with the relevances
    :func:`synthetic_relevances` at the base's progress index, positions by
    :func:`fwmg.transform.transform_trajectory_frames` and orientations by
    :func:`fwmg.orientation.blended_orientations`. The demos' own progress indices differ a
    little from the base's, so a fit reproduces them closely but not exactly.

    Args:
        n: Number of demonstrations (>= 1).
        rng: Source of all randomness.
        n_frames: ``K >= 2``.
        n_points: Points per demonstration (>= 2).
    """
    from fwmg.orientation import blended_orientations
    from fwmg.transform import transform_trajectory_frames

    if n < 1 or n_points < 2 or n_frames < 2:
        raise FwmgError(
            f"need n >= 1, n_points >= 2, n_frames >= 2; got {n}, {n_points}, {n_frames}."
        )
    base = base_frames_in_frame1(n_frames)
    anchors = np.stack([f.to_world([0.0, 0.0, 0.05]) for f in base])
    s = np.linspace(0.0, 1.0, n_points)
    knots = np.linspace(0.0, 1.0, n_frames)
    path = np.stack([np.interp(s, knots, anchors[:, a]) for a in range(3)], axis=1)
    kernel = np.exp(-0.5 * (np.arange(-15, 16) / 5.0) ** 2)
    padded = np.pad(path, ((15, 15), (0, 0)), mode="edge")
    path = np.stack(
        [np.convolve(padded[:, a], kernel / kernel.sum(), mode="valid") for a in range(3)], axis=1
    )
    F = synthetic_relevances(progress_index(path), n_frames)
    down = Rotation.from_euler("x", np.pi)
    orientations = rotations_to_wxyz(Rotation.concatenate([down] * n_points))
    demos = []
    for _ in range(n):
        yaw = rng.uniform(-np.pi / 3, np.pi / 3)
        position = np.array([0.45, -0.25, 0.10]) + np.array([*rng.uniform(-0.15, 0.15, 2), 0.0])
        frame1 = Frame(Rotation.from_euler("z", yaw).as_matrix(), position)
        frames = [frame1]
        for f in base[1:]:
            shift = rng.normal(size=3)
            shift *= rng.uniform(0.03, 0.10) / np.linalg.norm(shift)
            turn = Rotation.from_rotvec(np.deg2rad(rng.uniform(-20, 20, 3)) / np.sqrt(3))
            frames.append(frame1.compose(Frame(turn.as_matrix() @ f.A, f.b + shift)))
        demos.append(
            Demonstration(
                positions=transform_trajectory_frames(path, base, frames, F),
                frames=frames,
                orientations=blended_orientations(orientations, base, frames, F),
                metadata={"synthetic": True, "n_frames": n_frames},
            )
        )
    return demos
