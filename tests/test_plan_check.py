"""The one plan check (envs.sim.plan_check): the expert's and every method's, withdrawal included."""

from __future__ import annotations

import numpy as np
import pytest

import envs
from envs.expert.check import check_plan as check_expert_plan
from envs.expert.planner import exit_depth, expert_config, plan_expert
from envs.sim.plan import Plan
from envs.sim.plan_check import PLAN_IK_TOLERANCE, check_plan, commanded_grasp
from envs.sim.trial import NO_RETREAT, TrialConfig, schedule_plan

TASK = "flower_in_vase"


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    """A situation, the first of the expert's plans there that passes its check, the frames."""
    situation = envs.situation_set(TASK, "random20")[0]
    env = envs.make(TASK, situation)
    frames = list(env.frames)
    config = expert_config(TASK)
    for rotation in config.grasp_rotations:
        expert = plan_expert(
            env.tcp_pose(),
            env.grasp_pose(),
            frames[0],
            frames[1],
            exit_depth(env),
            config,
            np.random.default_rng(0),
            rotation,
        )
        env.reset()
        if check_expert_plan(env, expert, config.ik_tolerance).ok:
            return env, expert, frames
    raise AssertionError("no expert plan passes in random20[0]")


def test_the_rules_tolerance_is_the_trials_reach_rule(scene) -> None:  # type: ignore[no-untyped-def]
    """One IK tolerance for the expert and every method: the trial's own reach rule. A plan
    the expert records to its stricter 8 mm standard passes it; a plan that the IK cannot
    follow (the hand sent out of reach for its last second) fails it where the trial would."""
    env, expert, _ = scene
    assert PLAN_IK_TOLERANCE is None
    env.reset()
    assert check_plan(env, expert.plan).ok
    plan = expert.plan
    assert plan.time is not None
    far = plan.positions.copy()
    late = plan.time > plan.time[-1] - 1.0
    far[late] += np.array([0.9, 0.0, 0.4])  # out of reach
    env.reset()
    result = check_plan(env, Plan(far, plan.orientations, plan.gripper, plan.time))
    assert not result.ok and result.ik_error > 0.05
    env.reset()
    strict = check_plan(env, Plan(far, plan.orientations, plan.gripper, plan.time), 0.008)
    assert strict.progress < result.progress  # the 0.5 s grace of the trial's rule


def test_the_commanded_grasp_is_the_experts_grasp(scene) -> None:  # type: ignore[no-untyped-def]
    env, expert, _ = scene
    grasp, (t_close, t_open) = commanded_grasp(expert.plan, TrialConfig())
    np.testing.assert_allclose(grasp.b, expert.via_points["grasp"], atol=1e-9)
    assert (t_close, t_open) == pytest.approx(expert.events, abs=0.011)
    env.reset()
    assert check_plan(env, expert.plan).ok  # carried from the commanded grasp: the same verdict


def test_no_retreat_under_the_shared_rules(scene) -> None:  # type: ignore[no-untyped-def]
    _, expert, _ = scene
    timed = expert.plan.timed(TrialConfig().timing)
    with_retreat = schedule_plan(timed, 0.01, TrialConfig())
    without = schedule_plan(timed, 0.01, NO_RETREAT)
    assert len(with_retreat) - len(without) == 80  # the 0.8 s retreat, gone
    np.testing.assert_array_equal(without.target_pos[-1], without.target_pos[without.n_plan - 1])


def test_a_withdrawal_into_the_left_hand_fails_the_check(scene) -> None:  # type: ignore[no-untyped-def]
    """The check covers the plan after the release: a withdrawal that goes down the target's
    axis (into the vase and the left hand holding it) is refused after the release."""
    env, expert, frames = scene
    plan = expert.plan
    assert plan.time is not None
    z_t = frames[1].A[:, 2]
    n = 60
    down = plan.positions[-1] - 0.25 * np.linspace(0, 1, n + 1)[1:, None] * z_t
    bad = Plan(
        np.vstack([plan.positions, down]),
        np.vstack([plan.orientations, np.repeat(plan.orientations[-1:], n, axis=0)]),
        np.concatenate([plan.gripper, np.zeros(n)]),
        np.concatenate([plan.time, plan.time[-1] + 0.02 * np.arange(1, n + 1)]),
    )
    env.reset()
    result = check_plan(env, bad, trial=NO_RETREAT)
    assert not result.ok
    release_fraction = expert.events[1] / bad.timed(NO_RETREAT.timing).duration
    assert result.progress > release_fraction
    assert result.collision is not None or result.ik_error > PLAN_IK_TOLERANCE
