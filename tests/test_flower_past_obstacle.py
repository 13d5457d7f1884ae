"""flower_past_obstacle: the bar and frame 3, its ranges, a touch of the bar, the expert's carry
over it (set in frame 3), the obstacle as a frame of the transport segment, seeds."""

from __future__ import annotations

import dataclasses
import hashlib

import mujoco
import numpy as np
import pytest
from test_scenes import _rollout

import envs
from envs.expert.planner import exit_depth, expert_config, plan_expert
from envs.sim.contacts import alarm_matrix, geom_categories, pair_table
from envs.sim.poses import rot_z
from envs.sim.success import offending_contact
from envs.situation_files import set_seed
from envs.tasks import flower_past_obstacle as module
from experiments.segments import segment_frames_for, segments
from fwmg import Demonstration, Frame

TASK = module.NAME


def _situation() -> envs.Situation:
    return envs.situation_set(TASK, "train")[0]


def test_seed_word_is_a_hash_of_the_name_and_the_paper_tasks_keep_theirs() -> None:
    word = int.from_bytes(hashlib.sha256(TASK.encode()).digest()[:4], "big")
    assert module.SITUATION_SEED == word
    assert set_seed(TASK, "random20") == [3000, word]
    assert set_seed("roller_on_holder", "train") == [1000, 0]
    assert set_seed("flower_in_vase", "validation") == [2000, 1]
    assert envs.task_names()[:2] == ["roller_on_holder", "flower_in_vase"]


def test_frame_3_is_the_bar_and_the_scene_rests_without_warnings() -> None:
    situation = _situation()
    env = envs.make(TASK, situation)
    assert len(env.frames) == 3 and len(env.ids.obstacle_geoms) == 1
    bar = env.frames[2]
    x, y, z, yaw = situation.obstacle
    np.testing.assert_allclose(bar.b, [x, y, z], atol=1e-12)
    np.testing.assert_allclose(bar.A, rot_z(yaw), atol=1e-12)
    object0, _ = env.object_pose()
    qpos = _rollout(env, 0.5)
    assert np.all(np.isfinite(qpos))
    assert [w.number for w in env.data.warning] == [0] * len(env.data.warning)
    assert np.linalg.norm(env.object_pose()[0] - object0) < 1e-3
    # The bar stands between the source and the target, in the task's ranges.
    values = module.obstacle_parameters(*env.frames[:2], situation.obstacle)
    assert module.obstacle_out_of_range(env.config, *env.frames[:2], situation.obstacle) == []
    assert values["obstacle_to_target"] >= module.MIN_TO_TARGET


def test_ranges_reject_a_bar_out_of_place_or_missing() -> None:
    situation = _situation()
    x, y, z, yaw = situation.obstacle
    with pytest.raises(envs.SituationError, match="obstacle_height"):
        envs.make(TASK, dataclasses.replace(situation, obstacle=(x, y, 0.6, yaw)))
    with pytest.raises(envs.SituationError, match="obstacle_turn"):
        envs.make(TASK, dataclasses.replace(situation, obstacle=(x, y, z, yaw + 0.8)))
    # A bar at or above the target's opening: the forearm reaching into the vase would cross it.
    opening = envs.make(TASK, situation).frames[1].b[2]
    with pytest.raises(envs.SituationError, match=r"above the bar, less than 0\.03 m"):
        envs.make(TASK, dataclasses.replace(situation, obstacle=(x, y, opening - 0.02, yaw)))
    with pytest.raises(envs.SituationError, match="obstacle missing"):
        envs.make(TASK, dataclasses.replace(situation, obstacle=None))
    flower = envs.situation_set("flower_in_vase", "train")[0]
    with pytest.raises(envs.SituationError, match="obstacle given"):
        envs.make("flower_in_vase", dataclasses.replace(flower, obstacle=(x, y, z, yaw)))
    # The obstacle survives JSON; a situation without one keeps its old dict.
    assert envs.Situation.from_dict(situation.to_dict()) == situation
    assert "obstacle" not in flower.to_dict()


def test_the_flower_touching_the_bar_is_collision_obstacle() -> None:
    env = envs.make(TASK, _situation())
    m, d, ids = env.model, env.data, env.ids
    bar = env.frames[2]
    # The flower standing with its stem through the bar.
    a = ids.object_qpos
    d.qpos[a : a + 3] = bar.b - np.array([0.0, 0.0, 0.1])
    d.qpos[a + 3 : a + 7] = [1.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(m, d)
    categories = geom_categories(m, ids)
    for lifted in (False, True):
        alarms = alarm_matrix(categories, pair_table(after_lift_off=lifted, after_release=False))
        contact = offending_contact(m, d, ids, module.CHECKS, env.config, alarms)
        assert contact is not None and contact.reason == "collision_obstacle"
        assert "obstacle/bar" in (contact.geom1, contact.geom2)
    # Without the touch, nothing offends at rest.
    env.reset()
    alarms = alarm_matrix(categories, pair_table(after_lift_off=False, after_release=False))
    assert offending_contact(m, d, ids, module.CHECKS, env.config, alarms) is None


def _plan(env: envs.TaskEnv, obstacle: Frame, seed: int = 3) -> dict[str, np.ndarray]:
    source, target = env.frames[:2]
    config = expert_config(TASK)
    plan = plan_expert(
        env.tcp_pose(),
        env.grasp_pose(),
        source,
        target,
        exit_depth(env),
        config,
        np.random.default_rng(seed),
        obstacle=obstacle,
    )
    return plan.via_points


def test_the_expert_goes_over_the_bar_at_a_point_of_frame_3() -> None:
    env = envs.make(TASK, _situation())
    bar = env.frames[2]
    config = expert_config(TASK)
    via = _plan(env, bar)
    height = (via["over"] - bar.b) @ bar.A[:, 2]
    assert config.over_height - 0.02 < height < config.over_height + config.noise.path_height + 0.02
    # The over-point moves with frame 3 (rigidly), not with the containers.
    moved = Frame(rot_z(0.2) @ bar.A, bar.b + np.array([0.02, -0.01, 0.05]))
    via_moved = _plan(env, moved)
    np.testing.assert_allclose(
        moved.to_local(via_moved["over"][None]), bar.to_local(via["over"][None]), atol=1e-9
    )
    for name in ("grasp", "place"):
        np.testing.assert_allclose(via_moved[name], via[name], atol=1e-12)


def test_the_obstacle_is_a_frame_of_the_transport_segment() -> None:
    assert segment_frames_for(3) == [(0, 1), (1, 2)]
    assert segment_frames_for(4) == [(0, 1), (1, 2, 3)]
    frames = [Frame(np.eye(3), np.array([float(k), 0.0, 0.0])) for k in range(4)]
    t = np.linspace(0.0, 1.0, 40)
    demo = Demonstration(
        positions=np.column_stack([t, np.sin(t), t**2]),
        frames=frames,
        gripper=(t > 0.4).astype(float) * (t < 0.9),
    )
    reach, transport, withdrawal = segments(demo)
    assert len(reach.frames) == 2 and len(transport.frames) == 3
    assert [f.b[0] for f in withdrawal.frames] == [2.0, 2.0]  # the target frame alone
    assert [f.b[0] for f in transport.frames] == [1.0, 2.0, 3.0]


@pytest.mark.slow
def test_the_expert_demonstrates_the_task() -> None:
    from envs.expert.run import run_expert

    run = run_expert(TASK, _situation(), np.random.default_rng(0))
    assert run.outcome.success, run.outcome.detail
    assert run.record is not None and len(run.record.frames) == 4


@pytest.mark.slow
def test_the_plan_check_keeps_the_forearm_off_the_shoulder(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the source here (the first training situation of an earlier version of the task's
    ranges) the expert's preferred side folds the elbow to its limit on the approach, the
    forearm (link 5) touching the shoulder (link 1) at the desired configuration: overlap alone
    lets the plan pass, the trial then ends in ``self_collision``; the task's self-clearance
    (``PLAN_SELF_CLEARANCE``) catches it."""
    from envs.expert.check import check_plan
    from envs.expert.run import HORIZON_MARGIN_S
    from envs.sim.trial import TrialConfig

    situation = envs.make_situation(
        TASK,
        (0.4518995733677844, 0.1316714308279366, 0.16088974930110778),
        (0.40769884709616766, -0.5998895993422901, 0.25),
        0.6415554489752634,
        -0.16544002286784798,
        (0.4607670274984696, -0.10016711904430224, 0.20615430831261675, -0.16422764598908568),
    )
    env = envs.make(TASK, situation)
    source, target, bar = env.frames
    trial = TrialConfig()
    config = expert_config(TASK)
    horizon = env.config.horizon_s - trial.retreat_duration_s - trial.settle_s - HORIZON_MARGIN_S
    plan = plan_expert(
        env.tcp_pose(), env.grasp_pose(), source, target, exit_depth(env), config,
        np.random.default_rng(0), 0.0, max_duration=horizon, obstacle=bar,
    )  # fmt: skip
    assert env.task.self_clearance
    caught = check_plan(env, plan, config.ik_tolerance, trial)
    assert caught.collision is not None and "right/link1" in caught.collision
    assert "right/link5" in caught.collision
    monkeypatch.setattr(module, "PLAN_SELF_CLEARANCE", False)
    env.reset()
    assert check_plan(env, plan, config.ik_tolerance, trial).ok
    env.reset()
    outcome = envs.run_trial(TASK, situation, plan.plan, env=env)
    assert outcome.reason == "self_collision"
    assert outcome.contact is not None
    assert {outcome.contact.body1, outcome.contact.body2} == {"right/link1", "right/link5"}
