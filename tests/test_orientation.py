"""Orientations: the paper's slerp and the frame-weighted rotation, wxyz."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from fwmg import Frame, InvalidTrajectoryError, frame_weighted_orientations, slerp_orientations
from fwmg.quaternion import rotations_from_wxyz, rotations_to_wxyz


def random_frames(rng: np.random.Generator) -> list[Frame]:
    return [
        Frame(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3)) for _ in range(2)
    ]


def random_orientations(rng: np.random.Generator, T: int = 30) -> np.ndarray:
    rotvecs = np.cumsum(rng.normal(scale=0.1, size=(T, 3)), axis=0)
    return rotations_to_wxyz(Rotation.from_rotvec(rotvecs))


def angle(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Rotation angle between quaternion stacks (sign-independent)."""
    return (rotations_from_wxyz(q_a).inv() * rotations_from_wxyz(q_b)).magnitude()


def matrix(A: np.ndarray) -> Rotation:
    return Rotation.from_matrix(A)


seeds = st.integers(0, 2**32 - 1)


@settings(max_examples=30, deadline=None)
@given(seed=seeds)
def test_slerp_endpoints(seed: int) -> None:
    rng = np.random.default_rng(seed)
    demo, new = random_frames(rng), random_frames(rng)
    q = random_orientations(rng)
    out = slerp_orientations(q, demo, new, np.linspace(0, 1, 11))
    R = rotations_from_wxyz(q)
    start = matrix(new[0].A) * matrix(demo[0].A).inv() * R[0]
    end = matrix(new[1].A) * matrix(demo[1].A).inv() * R[len(R) - 1]
    assert (start.inv() * rotations_from_wxyz(out[0])).magnitude() < 1e-9
    assert (end.inv() * rotations_from_wxyz(out[-1])).magnitude() < 1e-9
    # Uniform in angle: equal progress steps turn by equal angles.
    steps = angle(out[:-1], out[1:])
    np.testing.assert_allclose(steps, steps[0], atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, f=st.floats(-0.5, 1.5))
def test_frame_weighted_at_constant_f2_is_one_rigid_rotation(seed: int, f: float) -> None:
    rng = np.random.default_rng(seed)
    demo, new = random_frames(rng), random_frames(rng)
    q = random_orientations(rng)
    out = frame_weighted_orientations(q, demo, new, np.full(len(q), f))
    delta = rotations_from_wxyz(out) * rotations_from_wxyz(q).inv()  # R̂_t R_t^-1
    assert np.max((delta[0].inv() * delta).magnitude()) < 1e-9


@settings(max_examples=30, deadline=None)
@given(seed=seeds)
def test_frame_weighted_rigid_limits_and_identity(seed: int) -> None:
    rng = np.random.default_rng(seed)
    demo, new = random_frames(rng), random_frames(rng)
    q = random_orientations(rng)
    T = len(q)
    R = rotations_from_wxyz(q)
    with_frame_1 = matrix(new[0].A) * matrix(demo[0].A).inv() * R
    with_frame_2 = matrix(new[1].A) * matrix(demo[1].A).inv() * R
    out0 = frame_weighted_orientations(q, demo, new, np.zeros(T))
    out1 = frame_weighted_orientations(q, demo, new, np.ones(T))
    assert np.max((with_frame_1.inv() * rotations_from_wxyz(out0)).magnitude()) < 1e-9
    assert np.max((with_frame_2.inv() * rotations_from_wxyz(out1)).magnitude()) < 1e-9
    same = frame_weighted_orientations(q, demo, demo, rng.uniform(0, 1, T))
    assert np.max(angle(same, q)) < 1e-9


def test_output_is_wxyz_and_sign_continuous() -> None:
    R = Rotation.from_rotvec(np.linspace([0, 0, 0], [0, 0, 1.9 * np.pi], 50))
    q = rotations_to_wxyz(R)
    assert q[0, 0] >= 0
    assert np.all(np.einsum("ta,ta->t", q[1:], q[:-1]) >= 0)
    np.testing.assert_allclose(
        q[10], np.r_[np.cos(R[10].magnitude() / 2), 0, 0, np.sin(R[10].magnitude() / 2)], atol=1e-12
    )


def test_bad_input_raises() -> None:
    rng = np.random.default_rng(0)
    demo, new = random_frames(rng), random_frames(rng)
    q = random_orientations(rng)
    with pytest.raises(InvalidTrajectoryError, match="f2_values must have shape"):
        frame_weighted_orientations(q, demo, new, np.zeros(3))
    with pytest.raises(InvalidTrajectoryError, match=r"\[0, 1\]"):
        slerp_orientations(q, demo, new, np.array([0.0, 1.5]))
    with pytest.raises(InvalidTrajectoryError, match="wxyz"):
        slerp_orientations(q[:, :3], demo, new, np.array([0.0, 1.0]))


@settings(max_examples=20, deadline=None)
@given(seed=seeds)
def test_slerp_equals_scipy_slerp(seed: int) -> None:
    rng = np.random.default_rng(seed)
    demo, new = random_frames(rng), random_frames(rng)
    q = random_orientations(rng)
    d = np.sort(rng.uniform(0, 1, 25))
    R = rotations_from_wxyz(q)
    start = matrix(new[0].A) * matrix(demo[0].A).inv() * R[0]
    end = matrix(new[1].A) * matrix(demo[1].A).inv() * R[len(R) - 1]
    expected = Slerp(np.array([0.0, 1.0]), Rotation.concatenate([start, end]))(d)
    out = slerp_orientations(q, demo, new, d)
    assert np.max((expected.inv() * rotations_from_wxyz(out)).magnitude()) < 1e-9


def test_orientation_rules_are_named_once_and_unknown_names_list_the_valid_ones() -> None:
    from fwmg import ORIENTATION_RULES, FwmgError, orientation_rule

    assert ORIENTATION_RULES[0] == "paced-slerp"
    assert [orientation_rule(n).name for n in ORIENTATION_RULES] == list(ORIENTATION_RULES)
    assert [n for n in ORIENTATION_RULES if orientation_rule(n).keeps_method] == ["method"]
    with pytest.raises(FwmgError, match=r"unknown orientation rule 'euler'.*paced-slerp"):
        orientation_rule("euler")
