"""The one plan check (envs.sim.plan_check): the expert's and every method's, withdrawal included."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scripted_plans import expert_plan_in

import envs
from envs.expert.check import check_plan as check_expert_plan
from envs.expert.planner import expert_config
from envs.sim.plan import Plan
from envs.sim.plan_check import (
    CLEARANCE_MARGIN,
    CLOSE_LINKS,
    PLAN_IK_TOLERANCE,
    _ClearanceRules,
    _link_depths,
    check_plan,
    clearance_model,
    commanded_grasp,
    detect_contacts,
)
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
        expert = expert_plan_in(env, rotation, config)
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


def _brute_force_violation(model, data, ids, self_clearance):  # type: ignore[no-untyped-def]
    """The clearance rule read contact by contact, in contact order, both orders of each."""
    robot = set(ids.right.arm_geoms.tolist())
    depth = _link_depths(model, ids.right.arm_geoms) if self_clearance else None
    obj = set(ids.object_geoms.tolist())
    containers = set(ids.source_geoms.tolist()) | set(ids.target_geoms.tolist())
    obstacle = set(ids.obstacle_geoms.tolist())
    left = (set(ids.left.arm_geoms.tolist()) - containers) | obstacle
    others = containers | obstacle
    for i in range(data.ncon):
        g1, g2 = (int(g) for g in data.contact.geom[i])
        own = g1 in robot and g2 in robot
        if own and data.contact.dist[i] >= 0:
            own = depth is not None and abs(depth[g1] - depth[g2]) > CLOSE_LINKS
        for x, y in ((g1, g2), (g2, g1)):
            if own or (x in robot and (y in others or y in left)) or (x in obj and y in left):
                return x, y
    return None


@pytest.mark.parametrize("task", ["flower_in_vase", "flower_past_obstacle"])
@pytest.mark.parametrize("self_clearance", [False, True])
def test_the_clearance_tables_match_a_contact_by_contact_reading(task, self_clearance) -> None:  # type: ignore[no-untyped-def]
    """The vectorised rule of the check finds the same first counting contact, in the same
    order, as reading the contacts one by one, over random arm poses (many touch something)."""
    env = envs.make(task, envs.situation_set(task, "random20")[0])
    ids = env.ids
    model, data = clearance_model(env)
    assert np.all(model.geom_margin[ids.right.arm_geoms] == CLEARANCE_MARGIN)
    rules = _ClearanceRules(model, ids, self_clearance)
    rng = np.random.default_rng(3)
    low, high = model.jnt_range[:, 0], model.jnt_range[:, 1]
    arm_joints = [int(model.dof_jntid[d]) for d in ids.right.dof]
    found = 0
    for _ in range(300):
        data.qpos[ids.right.qpos] = rng.uniform(low[arm_joints], high[arm_joints])
        detect_contacts(model, data)
        contacts = (data.contact.geom.copy(), data.contact.dist.copy())
        mujoco.mj_forward(model, data)  # the full forward pass finds the same contacts
        assert np.array_equal(contacts[0], data.contact.geom)
        assert np.array_equal(contacts[1], data.contact.dist)
        expected = _brute_force_violation(model, data, ids, self_clearance)
        assert rules.first_violation(data) == expected
        found += expected is not None
    assert 30 < found < 300  # both verdicts are exercised
