"""The steppable core: driving an Episode tick by tick is run_trial."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pytest

import envs
from envs.sim.episode import Episode
from envs.sim.trial import TrialConfig, schedule_plan, trial_control

if TYPE_CHECKING:
    from conftest import ScriptedRun


@pytest.mark.slow
def test_episode_driven_by_the_schedule_reproduces_run_trial(scripted_run: ScriptedRun) -> None:
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    plan, outcome = scripted_run(task)
    config = TrialConfig()
    env = envs.make(task, situation)
    control = trial_control(config, env.config)
    sched = schedule_plan(plan.timed(config.timing), control.control_dt, config)
    ep = Episode(task, env, config, control, capacity=len(sched))
    for k in range(len(sched)):
        assert ep.tick(sched.gripper[k], (sched.target_pos[k], sched.target_quat[k]), True)
    ep.final_row(sched.gripper[-1], (sched.target_pos[-1], sched.target_quat[-1]))
    assert ep.judge().success and outcome.success
    rows = ep.logged()
    assert np.array_equal(rows.qpos[:, env.ids.right.qpos], outcome.log.q)
    assert np.array_equal(rows.time, outcome.log.time)


def test_a_tick_needs_a_command() -> None:
    task = "roller_on_holder"
    env = envs.make(task, envs.situation_set(task, "train")[0])
    config = TrialConfig()
    ep = Episode(task, env, config, trial_control(config, env.config), capacity=3)
    with pytest.raises(ValueError, match="pose target or a joint target"):
        ep.tick(0.0)
