"""The wxyz quaternion helpers: conversions round-trip, continuity, the slerps' end points."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from fwmg import quaternion as Q


def test_conversions_round_trip_in_wxyz_order() -> None:
    R = Rotation.random(20, random_state=0)
    q = Q.wxyz_from_rotations(R)
    np.testing.assert_allclose(q[:, 1:], R.as_quat()[:, :3])
    np.testing.assert_allclose(Q.rotations_from_wxyz(q).as_matrix(), R.as_matrix(), atol=1e-12)
    one = Q.wxyz_from_matrix(R[0].as_matrix())
    assert one[0] >= 0 and np.isclose(abs(one @ q[0]), 1.0)


def test_continuous_flips_signs_only_and_keeps_neighbours_in_one_hemisphere() -> None:
    rng = np.random.default_rng(1)
    q = rng.normal(size=(30, 4))
    c = Q.continuous(q)
    assert c[0, 0] >= 0
    assert np.all(np.einsum("ta,ta->t", c[1:], c[:-1]) >= 0)
    np.testing.assert_array_equal(np.abs(c), np.abs(q))
    kept = Q.continuous(q, positive_first=False)
    np.testing.assert_array_equal(kept[0], q[0])


def test_product_angle_and_slerps_agree_with_scipy() -> None:
    R = Rotation.random(10, random_state=2)
    S = Rotation.random(10, random_state=3)
    a, b = Q.wxyz_from_rotations(R), Q.wxyz_from_rotations(S)
    product = Q.rotations_from_wxyz(Q.quaternion_multiply(a, b))
    np.testing.assert_allclose((product.inv() * (R * S)).magnitude(), 0.0, atol=1e-12)
    np.testing.assert_allclose(Q.quaternion_angle(a, b), (R.inv() * S).magnitude(), atol=1e-7)
    half = Q.slerp_rows(a, b, np.full(10, 0.5))
    np.testing.assert_allclose(Q.quaternion_angle(a, half), Q.quaternion_angle(a, b) / 2, atol=1e-7)
    for k in range(10):
        assert np.isclose(abs(Q.slerp_pair(a[k], b[k], 1.0) @ b[k]), 1.0)


def test_a_stack_of_matrices_gives_the_quaternions_of_one_by_one() -> None:
    rng = np.random.default_rng(3)
    R = Rotation.random(300, random_state=1).as_matrix()
    axes = rng.normal(size=(20, 3))
    half_turns = Rotation.from_rotvec(np.pi * axes / np.linalg.norm(axes, axis=1)[:, None])
    # not exactly orthonormal, as MuJoCo's products are
    noisy = R @ Rotation.from_rotvec(1e-9 * rng.normal(size=(300, 3))).as_matrix()
    for stack in (R, noisy, half_turns.as_matrix(), np.eye(3)[None]):
        one_by_one = np.array([Q.wxyz_from_matrix(m) for m in stack])
        assert np.array_equal(Q.wxyz_from_matrices(stack), one_by_one)
    assert Q.wxyz_from_matrices(np.zeros((0, 3, 3))).shape == (0, 4)
