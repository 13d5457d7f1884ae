"""Whole trials: scripted plans succeed, outcomes are deterministic, JSON-safe and demo-ready."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

import numpy as np
import pytest

import envs
from envs.registry import get_task
from envs.sim.trial import TrialConfig
from fwmg.demo_file import DemoRecord
from fwmg.frames import Frame
from fwmg.trajectory import Trajectory

if TYPE_CHECKING:
    from conftest import ScriptedRun


@pytest.mark.slow
@pytest.mark.parametrize("task", envs.task_names())
@pytest.mark.parametrize("index", [0, 1])
def test_scripted_plan_succeeds_in_train_situations(
    task: str, index: int, scripted_run: ScriptedRun
) -> None:
    _, outcome = scripted_run(task, index)
    assert outcome.success, (outcome.reason, outcome.detail)
    assert outcome.reason is None and outcome.contact is None
    events = outcome.events
    assert outcome.tracking_error["rms_m"] < 0.01
    assert outcome.sim_time_s == pytest.approx(outcome.log.time[-1])
    if get_task(task).checks.final is not None:  # a pour: grasped, lifted, never released
        assert events["grasp_time"] < events["lift_off_time"]
        assert events["release_time"] is None
        return
    assert events["grasp_time"] < events["lift_off_time"] < events["release_time"]
    # Retreat (0.8 s) and settling (1 s) follow the plan.
    assert outcome.sim_time_s >= outcome.plan_duration_s + 1.8 - 0.02


@pytest.mark.slow
def test_same_plan_same_situation_same_outcome(scripted_run: ScriptedRun) -> None:
    task = "flower_in_vase"
    plan, first = scripted_run(task, 0)
    again = envs.run_trial(task, envs.situation_set(task, "train")[0], plan)
    assert first.same_result(again)
    assert np.array_equal(first.log.q, again.log.q)


@pytest.mark.slow
def test_outcome_is_json_safe_and_makes_a_demo_record(scripted_run: ScriptedRun) -> None:
    task = "flower_in_vase"
    _, outcome = scripted_run(task, 0)
    text = json.dumps(outcome.to_dict(), allow_nan=False)
    back = json.loads(text)
    assert back["success"] is True and back["reason"] is None
    log = outcome.log
    n = len(log)
    assert log.tcp_pos.shape == (n, 3) and log.tcp_quat.shape == (n, 4)
    assert log.q.shape == (n, 7) and log.object_pose.shape == (n, 7)
    assert np.all(np.diff(log.time) > 0)
    assert np.allclose(np.linalg.norm(log.tcp_quat, axis=1), 1.0)
    # The gripper command follows the plan: closed between grasp and release.
    assert set(np.unique(log.gripper_cmd)) == {0.0, 1.0}
    env = envs.make(task, envs.situation_set(task, "train")[0])
    keep = log.time <= outcome.plan_duration_s
    record = DemoRecord(
        time=log.time[keep],
        tcp_positions=log.tcp_pos[keep],
        tcp_orientations=log.tcp_quat[keep],
        gripper_command=log.gripper_cmd[keep],
        gripper_width=log.gripper_width[keep],
        joint_positions=log.q[keep],
        object_poses=log.object_pose[keep],
        frames=[Frame.from_pose(log.tcp_pos[0], log.tcp_quat[0]), *env.frames],
        metadata={"task": task, "source": "scripted"},
    )
    assert len(record) == int(keep.sum())


def test_plan_from_trajectory_and_closing_in_the_air_is_grasp_failed() -> None:
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    X = np.linspace(p0, p0 + np.array([0.0, 0.0, 0.05]), 5)
    traj = Trajectory(X, orientations=np.tile(q0, (5, 1)), gripper=[0, 0, 1, 1, 1])
    outcome = envs.run_trial(task, situation, traj, env=env)
    assert outcome.reason == "grasp_failed"
    assert outcome.events["grasp_time"] is None
    assert "not held" in (outcome.detail or "")


def test_horizon_gives_timeout() -> None:
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    plan = envs.Plan(np.array([p0, p0]), np.array([q0, q0]), np.zeros(2), time=np.array([0.0, 5.0]))
    outcome = envs.run_trial(task, situation, plan, config=TrialConfig(horizon_s=1.0), env=env)
    assert outcome.reason == "timeout"
    assert outcome.sim_time_s == pytest.approx(1.0, abs=0.011)


def test_driving_the_hand_into_the_source_vase_is_collision_source() -> None:
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    source = env.frames[0]
    pg, qg = env.grasp_pose()
    # The grasp orientation, 5 cm below the vase mouth, 4 cm past the vase axis: the open
    # fingers pass beside the 7 cm vase, the hand's palm runs into its wall.
    tool_z = Frame.from_pose(pg, qg).A[:, 2]
    low = pg - (pg - source.b) @ source.A[:, 2] * source.A[:, 2] - 0.05 * source.A[:, 2]
    plan = envs.Plan(
        np.array([p0, low - 0.15 * tool_z, low + 0.04 * tool_z]),
        np.array([q0, qg, qg]),
        np.zeros(3),
    )
    outcome = envs.run_trial(task, situation, plan, env=env)
    assert outcome.reason == "collision_source"
    contact = outcome.contact
    assert contact is not None
    assert "source/" in contact.geom1 + contact.geom2
    assert contact.body1.startswith("right/") or contact.body2.startswith("right/")
    assert 0.0 < contact.time <= outcome.sim_time_s
    assert outcome.to_dict()["contact"]["reason"] == "collision_source"


def test_a_reused_scene_is_reset_and_must_be_the_trials_situation() -> None:
    """A trial on an env that an earlier trial left at its end starts from the situation's
    start all the same (before, the second self-collision came 6 ms later and a third, after
    another plan, 2 s later); an env of another situation is refused, not run."""
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()

    def reach(target: list[float], scene: envs.TaskEnv | None) -> dict:
        plan = envs.Plan(np.array([p0, target]), np.array([q0, q0]), np.zeros(2))
        outcome = envs.run_trial(task, situation, plan, env=scene).to_dict(include_log=False)
        return {k: v for k, v in outcome.items() if not k.endswith("time_s") or k == "sim_time_s"}

    fresh = reach([0.15, 0.0, 0.1], None)
    assert fresh["reason"] == "self_collision"
    assert reach([0.15, 0.0, 0.1], env) == fresh
    reach([0.15, 0.0, 0.05], env)
    assert reach([0.15, 0.0, 0.1], env) == fresh
    other = envs.make(task, envs.situation_set(task, "train")[1])
    with pytest.raises(envs.SituationError, match="another situation"):
        reach([0.15, 0.0, 0.1], other)
    with pytest.raises(envs.SituationError, match="another situation"):
        envs.check_ik(
            "roller_on_holder",
            situation,
            envs.Plan(np.array([p0]), np.array([q0]), np.zeros(1)),
            env=env,
        )


def test_reaching_into_the_base_column_is_self_collision() -> None:
    """A plan that takes the hand down beside the robot's own base: the arm folds and link5
    runs into link1 (no obstacle avoidance; the trial reports what the plan did)."""
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    p0, q0 = env.tcp_pose()
    plan = envs.Plan(np.array([p0, [0.15, 0.0, 0.1]]), np.array([q0, q0]), np.zeros(2))
    outcome = envs.run_trial(task, situation, plan, env=env)
    assert outcome.reason == "self_collision"
    contact = outcome.contact
    assert contact is not None
    assert contact.body1.startswith("right/link") and contact.body2.startswith("right/link")
    assert outcome.to_dict()["contact"]["reason"] == "self_collision"
