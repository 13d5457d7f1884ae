"""Task scenes: compile, step under a hold controller, rest, hold the target, hold a grasp."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import envs
from envs.sampling import right_reach
from envs.sim import scene
from envs.sim.task_config import AnyTaskConfig
from envs.sim.task_env import SceneIds, _initial_qpos_ctrl, build_spec
from fwmg.frames import Frame

K = np.array([600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0])
D = np.array([50.0, 50.0, 50.0, 50.0, 20.0, 15.0, 8.0])
TASKS = envs.task_names()


def _hold(model, data, arm, q0, noise=None):
    """tau = K (q0 - q) - D qd + qfrc_bias (+ noise), clipped to the torque limits."""
    tau = K * (q0 - data.qpos[arm.qpos]) - D * data.qvel[arm.dof] + data.qfrc_bias[arm.dof]
    if noise is not None:
        tau = tau + noise
    lim = model.actuator_ctrlrange[arm.actuators, 1]
    data.ctrl[arm.actuators] = np.clip(tau, -lim, lim)


def _rollout(env, seconds, rng=None):
    """Hold both arms at their reset configuration; returns qpos (n, nq)."""
    m, d, ids = env.model, env.data, env.ids
    q_right, q_left = d.qpos[ids.right.qpos].copy(), d.qpos[ids.left.qpos].copy()
    out = []
    for _ in range(round(seconds / m.opt.timestep)):
        mujoco.mj_step1(m, d)
        noise = None if rng is None else rng.normal(0.0, 0.5, 7)
        _hold(m, d, ids.right, q_right, noise)
        _hold(m, d, ids.left, q_left)
        mujoco.mj_step2(m, d)
        out.append(d.qpos.copy())
    return np.array(out)


def _situations(task):
    return envs.situation_set(task, "train")[:1] + envs.situation_set(task, "validation")[:2]


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_scene_steps_two_seconds_at_rest(task):
    for situation in _situations(task):
        env = envs.make(task, situation)
        obj0, _ = env.object_pose()
        target0 = env.current_frames()[1]
        qpos = _rollout(env, 2.0)
        d = env.data
        assert np.all(np.isfinite(qpos)) and np.all(np.isfinite(d.qvel))
        assert [w.number for w in d.warning] == [0] * len(d.warning)
        obj1, _ = env.object_pose()
        assert np.linalg.norm(obj1 - obj0) < 1e-3, "object drifts in the source"
        target1 = env.current_frames()[1]
        assert np.linalg.norm(target1.b - target0.b) < 1e-3, "target moves with the left arm"
        assert np.allclose(target1.A, target0.A, atol=1e-3)
        np.testing.assert_allclose(target0.b, env.frames[1].b, atol=1e-12)


@pytest.mark.parametrize("task", TASKS)
def test_same_situation_same_noise_gives_identical_rollout(task):
    situation = envs.situation_set(task, "train")[0]
    runs = [_rollout(envs.make(task, situation), 0.3, np.random.default_rng(11)) for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])
    other = _rollout(envs.make(task, situation), 0.3, np.random.default_rng(12))
    assert not np.array_equal(runs[0], other)


@pytest.mark.parametrize("task", TASKS)
def test_scene_layout_names_and_ids(task):
    env = envs.make(task, envs.situation_set(task, "train")[0])
    m, d, ids = env.model, env.data, env.ids
    np.testing.assert_allclose(d.xpos[m.body("right/link0").id], scene.RIGHT_BASE_POS)
    np.testing.assert_allclose(d.xpos[m.body("left/link0").id], scene.LEFT_BASE_POS)
    for base in ("right/link0", "left/link0"):
        np.testing.assert_allclose(d.xmat[m.body(base).id].reshape(3, 3), np.eye(3), atol=1e-12)
    for cam in ("front", "top", "target"):
        assert m.camera(cam).id >= 0
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.timestep == env.config.physics_dt
    # One combined keyframe (attach's per-arm copies removed): the reset state.
    assert m.nkey == 1 and m.key(0).name == "initial"
    np.testing.assert_allclose(m.key_qpos[0], d.qpos)
    np.testing.assert_allclose(d.qpos[ids.right.qpos], scene.HOME_Q)
    np.testing.assert_allclose(d.qpos[ids.left.qpos], env.situation.left_q)
    names = {m.joint(j).name for j in range(m.njnt)}
    assert {f"right/joint{i}" for i in range(1, 8)} <= names
    assert {f"left/joint{i}" for i in range(1, 8)} <= names
    assert [m.actuator(a).name for a in ids.right.actuators] == [
        f"right/actuator{i}" for i in range(1, 8)
    ]
    for group in ("object_geoms", "source_geoms", "target_geoms"):
        assert len(getattr(ids, group)) > 0
    assert len(ids.right.pad_geoms) == 2 and len(ids.right.hand_geoms) > 0
    # Frames: sites at reset; z axes along the containers; source upright.
    f1, f2 = env.frames[:2]
    np.testing.assert_allclose(f1.A[:, 2], [0, 0, 1], atol=1e-12)
    tilt = np.arccos(f2.A[2, 2])
    assert abs(tilt - env.situation.target_tilt) < 2e-2
    pos, quat = env.tcp_pose()
    assert pos.shape == (3,) and quat.shape == (4,)
    assert abs(np.linalg.norm(quat) - 1) < 1e-9


def test_unknown_task_lists_the_registered_names():
    situation = envs.situation_set("flower_in_vase", "train")[0]
    with pytest.raises(envs.UnknownTaskError, match="roller_on_holder"):
        envs.make("juggling", situation)
    with pytest.raises(envs.SituationError, match="flower_in_vase"):
        envs.make("roller_on_holder", situation)


@pytest.mark.parametrize("task", TASKS)
def test_task_config_provides_every_field_of_any_task_config(task):
    """The registry's configs come from a module attribute, so mypy does not check them."""
    fields = [n for n, v in vars(AnyTaskConfig).items() if isinstance(v, property)]
    config = envs.get_task(task).config
    assert fields and [n for n in fields if not hasattr(config, n)] == []


def _shake_rollout(task):
    """Grasp the object with the right hand welded to a mocap body, lift it, shake it."""
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    q_grasp = right_reach(env)["grasp"].q
    spec = build_spec(env.task, situation)
    spec.worldbody.add_body(name="shaker", mocap=True)
    weld = spec.add_equality(
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1="right/hand",
        name2="shaker",
    )
    weld.data[:] = 0.0
    weld.data[6] = 1.0  # relpose quaternion w: identity, the mocap frame is the hand frame
    weld.data[10] = 1.0  # torquescale
    m = spec.compile()
    d = mujoco.MjData(m)
    ids = SceneIds.of(m)
    d.qpos[:], d.ctrl[:] = _initial_qpos_ctrl(m, env.task, situation, env.config)
    d.qpos[ids.right.qpos] = q_grasp
    mujoco.mj_forward(m, d)
    hand = ids.right.hand_body
    p0 = d.xpos[hand].copy()
    d.mocap_pos[0], d.mocap_quat[0] = p0, d.xquat[hand]
    q_left = np.asarray(situation.left_q)
    dt = m.opt.timestep

    def step():
        mujoco.mj_step1(m, d)
        _hold(m, d, ids.left, q_left)
        lim = m.actuator_ctrlrange[ids.right.actuators, 1]
        d.ctrl[ids.right.actuators] = np.clip(d.qfrc_bias[ids.right.dof], -lim, lim)
        d.ctrl[ids.right.gripper_actuator] = scene.GRIPPER_CLOSED
        mujoco.mj_step2(m, d)

    def object_in_hand():
        R = d.xmat[hand].reshape(3, 3)
        return (
            R.T @ (d.xpos[ids.object_body] - d.xpos[hand]),
            R.T @ d.xmat[ids.object_body].reshape(3, 3),
        )

    for _ in range(round(0.6 / dt)):
        step()
    for i in range(round(1.0 / dt)):
        u = (i + 1) * dt
        d.mocap_pos[0] = p0 + np.array([0.0, 0.0, 0.22 * (10 * u**3 - 15 * u**4 + 6 * u**5)])
        step()
    for _ in range(round(0.3 / dt)):
        step()
    r0, R0 = object_in_hand()
    amplitude, peak_acc = 0.05, 2.0
    w = np.sqrt(peak_acc / amplitude)
    direction = np.array([1.0, 0.6, 0.8]) / np.linalg.norm([1.0, 0.6, 0.8])
    centre = d.mocap_pos[0].copy()
    hand_path = []
    for i in range(round(3.0 / dt)):
        d.mocap_pos[0] = centre + amplitude * (1 - np.cos(w * i * dt)) * direction
        step()
        hand_path.append(d.xpos[hand].copy())
    r1, R1 = object_in_hand()
    path = np.array(hand_path)[::10]
    acc = np.diff(path, 2, axis=0) / (10 * dt) ** 2
    angle = np.arccos(np.clip((np.trace(R0.T @ R1) - 1) / 2, -1, 1))
    return env, d, ids, r1 - r0, angle, np.linalg.norm(acc, axis=1).max()


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_gripper_holds_the_object_while_the_hand_accelerates(task):
    env, d, ids, slip, angle, max_acc = _shake_rollout(task)
    assert max_acc > 1.8, "the shake did not reach ~2 m/s^2"
    width = d.qpos[ids.right.finger_qpos].sum()
    assert abs(width - env.config.object_width) < 3e-3, "fingers are not on the object"
    assert np.linalg.norm(slip) < 2e-3, f"object slips {np.linalg.norm(slip) * 1e3:.2f} mm"
    assert angle < 0.02
    rest_z = env.object_pose()[0][2]
    assert d.xpos[ids.object_body][2] > rest_z + 0.15, "object was not lifted"
    assert [w.number for w in d.warning] == [0] * len(d.warning)


PICK_AND_PLACE = [t for t in TASKS if not hasattr(envs.get_task(t).module, "place_frame")]
"""The tasks whose place pose is the grasp carried into the target (a pour has its own)."""


@pytest.mark.parametrize("task", PICK_AND_PLACE)
def test_grasp_and_place_poses_are_side_grasps_aligned_with_the_containers(task):
    for situation in envs.situation_set(task, "validation"):
        env = envs.make(task, situation)
        source, target = env.frames[:2]
        grasp, place = env.grasp_frame(), env.place_frame()
        # TCP x along the object's axis, approach (TCP z) horizontal and across it.
        assert abs(abs(grasp.A[:, 0] @ source.A[:, 2]) - 1) < 1e-9
        assert abs(grasp.A[2, 2]) < 1e-9
        assert abs(abs(place.A[:, 0] @ target.A[:, 2]) - 1) < 1e-9
        # The approach lies along the tilt axis within half a 22.5 deg step, facing outwards.
        tilt_axis = np.cross(source.A[:, 2], target.A[:, 2])
        cos = abs(grasp.A[:, 2] @ tilt_axis) / np.linalg.norm(tilt_axis)
        assert cos > np.cos(np.radians(11.25)) - 1e-9
        assert grasp.A[:2, 2] @ grasp.b[:2] > 0
        # The grasp point is where the object rests; place = grasp carried by the alignment.
        pos, quat = env.grasp_pose()
        np.testing.assert_allclose(pos, grasp.b)
        np.testing.assert_allclose(quat, grasp.quat_wxyz)
        obj_in_tcp = Frame.from_pose(*env.object_pose()).relative_to(grasp)
        placed = place.compose(obj_in_tcp)
        np.testing.assert_allclose(placed.A[:, 2], target.A[:, 2], atol=1e-9)
        rest_in_source = Frame.from_pose(*env.object_pose()).relative_to(source)
        np.testing.assert_allclose(placed.relative_to(target).b, rest_in_source.b, atol=1e-9)


@pytest.mark.parametrize("task", envs.task_names())
def test_rebuild_replaces_model_data_and_ids_together(task):
    """``TaskEnv.rebuild`` after a spec edit: the new body is in the model, the ids are the new
    model's, the state is the initial one and the frames have not moved."""
    env = envs.make(task, envs.sample_situations(task, 1, np.random.default_rng(0))[0])
    frames = [f.b.copy() for f in env.frames]
    old_model = env.model
    env.spec.worldbody.add_body(name="extra", mocap=True)
    env.rebuild()
    assert env.model is not old_model and env.model.body("extra").mocapid[0] >= 0
    assert env.data.qpos.shape == (env.model.nq,)
    assert env.ids.object_body == env.model.body("object").id
    assert env.ids.right.tcp_site == env.model.site("right/tcp").id
    np.testing.assert_array_equal(env.data.qpos, env.initial_qpos)
    np.testing.assert_array_equal([f.b for f in env.current_frames()], frames)
