"""Our Panda's TCP against an independent modified-DH (Craig) forward kinematics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from envs.sim import scene

# Franka's modified DH table (a_{i-1}, d_i, alpha_{i-1}), joints 1..7, then the flange.
DH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
]
FLANGE_D = 0.107
HAND_ROT_Z = -np.pi / 4
TCP_D = 0.1034
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])


def _rot_x(a: float) -> np.ndarray:
    T = np.eye(4)
    T[1:3, 1:3] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return T


def _rot_z(a: float) -> np.ndarray:
    T = np.eye(4)
    T[0:2, 0:2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return T


def _trans(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def dh_tcp(q: np.ndarray) -> np.ndarray:
    """TCP pose (4, 4) in the base frame: prod RotX(alpha) TransX(a) RotZ(q) TransZ(d)."""
    T = np.eye(4)
    for (a, d, alpha), qi in zip(DH, q, strict=True):
        T = T @ _rot_x(alpha) @ _trans(a, 0, 0) @ _rot_z(qi) @ _trans(0, 0, d)
    return T @ _trans(0, 0, FLANGE_D) @ _rot_z(HAND_ROT_Z) @ _trans(0, 0, TCP_D)


@pytest.fixture(scope="module")
def panda() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(scene.PANDA_XML))
    return model, mujoco.MjData(model)


def test_model_joint_ranges_are_the_published_ones(panda):
    model, _ = panda
    np.testing.assert_allclose(model.jnt_range[:7, 0], Q_MIN)
    np.testing.assert_allclose(model.jnt_range[:7, 1], Q_MAX)


def test_tcp_matches_dh_at_50_random_configurations(panda):
    model, data = panda
    rng = np.random.default_rng(20261213)
    site = model.site("tcp").id
    for _ in range(50):
        q = rng.uniform(Q_MIN, Q_MAX)
        data.qpos[:7] = q
        mujoco.mj_kinematics(model, data)
        T = dh_tcp(q)
        np.testing.assert_allclose(data.site_xpos[site], T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), T[:3, :3], atol=1e-6)


def test_home_tcp_is_the_real_robots(panda):
    model, data = panda
    data.qpos[:7] = scene.HOME_Q
    mujoco.mj_kinematics(model, data)
    site = model.site("tcp").id
    np.testing.assert_allclose(data.site_xpos[site], [0.307, 0.0, 0.487], atol=2e-3)
    # Pointing down: TCP z = -world z.
    np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3)[:, 2], [0, 0, -1], atol=1e-3)


def test_both_arms_in_the_scene_follow_dh_from_their_bases():
    import envs

    situation = envs.situation_set("flower_in_vase", "train")[0]
    env = envs.make("flower_in_vase", situation)
    rng = np.random.default_rng(3)
    for prefix, base, arm in (
        ("right/", scene.RIGHT_BASE_POS, env.ids.right),
        ("left/", scene.LEFT_BASE_POS, env.ids.left),
    ):
        for _ in range(5):
            q = rng.uniform(Q_MIN, Q_MAX)
            env.data.qpos[arm.qpos] = q
            mujoco.mj_kinematics(env.model, env.data)
            T = dh_tcp(q)
            np.testing.assert_allclose(env.data.site_xpos[arm.tcp_site], T[:3, 3] + base, atol=1e-6)
            np.testing.assert_allclose(
                env.data.site_xmat[arm.tcp_site].reshape(3, 3), T[:3, :3], atol=1e-6
            )
        assert env.model.site(arm.tcp_site).name == prefix + "tcp"
