"""The compiled Lie-group kernels (``envs.sim.se3_kernels``) return mink's C kernels' numbers to
the last bit, signs of zero included: on random poses, on rotations small enough for each
series branch, on the half-turn and on the exact identity."""

from __future__ import annotations

import mink
import numpy as np
import pytest

from envs.sim import se3_kernels
from envs.sim.mink_native import LIE

ANGLES = (None, 3.14159, 1.0, 1e-2, 1e-4, 1e-5, 2e-6, 1e-8, 1e-11, 0.0)
"""Rotation angles of the poses drawn (None: a uniformly random rotation): around each of the
kernels' thresholds (EPS = 1e-10 on an angle, its square or a norm)."""


def _pose(rng: np.random.Generator, angle: float | None) -> np.ndarray:
    if angle is None:
        quat = rng.normal(size=4)
    else:
        axis = rng.normal(size=3)
        half = 0.5 * angle * rng.uniform()
        quat = np.concatenate([[np.cos(half)], np.sin(half) * axis / np.linalg.norm(axis)])
        if rng.uniform() < 0.3:
            quat = -quat  # the same rotation with w < 0
    quat /= np.linalg.norm(quat)
    translation = rng.normal(size=3) * rng.choice([0.0, 1e-7, 0.01, 1.0])
    return np.concatenate([quat, translation])


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.skipif(LIE is None, reason="mink without its compiled kernels")
@pytest.mark.parametrize("angle", ANGLES)
def test_kernels_are_minks_bit_for_bit(angle: float | None) -> None:
    rng = np.random.default_rng(ANGLES.index(angle))
    for _ in range(400):
        a, b = _pose(rng, angle), _pose(rng, angle)
        xmat = mink.SO3(b[:4]).as_matrix().ravel().copy()
        pos = b[4:].copy()
        pairs = {
            "xmat_xpos_to_wxyz_xyz": (
                LIE.xmat_xpos_to_wxyz_xyz(xmat, pos),
                se3_kernels.xmat_xpos_to_wxyz_xyz(xmat, pos),
            ),
            "se3_rotation_adjoint_from_xmat": (
                LIE.se3_rotation_adjoint_from_xmat(xmat),
                se3_kernels.se3_rotation_adjoint_from_xmat(xmat),
            ),
            "se3_rminus": (LIE.se3_rminus(a, b), se3_kernels.se3_rminus(a, b)),
            "se3_inverse_multiply": (
                LIE.se3_inverse_multiply(a, b),
                se3_kernels.se3_inverse_multiply(a, b),
            ),
            "se3_jlog": (LIE.se3_jlog(a), se3_kernels.se3_jlog(a)),
            "se3_log": (LIE.se3_log(a), se3_kernels.se3_log(a)),
        }
        for name, (theirs, ours) in pairs.items():
            assert _same_bits(theirs, ours), (name, a, b, theirs, ours)


@pytest.mark.skipif(LIE is None, reason="mink without its compiled kernels")
def test_rotation_matrices_of_every_shepperd_branch() -> None:
    """A trace above 0 and each of the three largest-diagonal cases."""
    branches = set()
    rng = np.random.default_rng(5)
    for _ in range(2000):
        xmat = mink.SO3(_pose(rng, None)[:4]).as_matrix().ravel().copy()
        d = xmat[[0, 4, 8]]
        branches.add(-1 if d.sum() > 0 else int(np.argmax(d)))
        pos = np.zeros(3)
        assert _same_bits(
            LIE.xmat_xpos_to_wxyz_xyz(xmat, pos), se3_kernels.xmat_xpos_to_wxyz_xyz(xmat, pos)
        )
    assert branches == {-1, 0, 1, 2}
