"""A plan of the frame-weighted method, replayed through the Gymnasium and dm_env interfaces,
ends as it does through ``run_trial`` (the environments run the benchmark's own trial)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import envs
from envs.plan import Plan
from experiments.plan_choice import choose_plan, ik_check
from experiments.plan_options import PlanOptions
from experiments.runner import FitSpec
from experiments.situations import situation_frames
from experiments.trial_pipeline import SimPipeline

TASK = "flower_in_vase"


@pytest.fixture(scope="module")
def fwmg_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[envs.Situation, Plan]:
    """fwmg fitted on the expert's two training demos; its plan for random20 #0, where the
    trial succeeds."""
    from envs.recording import record_dataset
    from experiments.demos import dataset_files

    folder = tmp_path_factory.mktemp("demos") / TASK / "train"
    record_dataset(TASK, "train", folder, seed=0)
    motion = SimPipeline().fit(FitSpec(TASK, "fwmg", tuple(dataset_files(folder)), 0))
    situation = envs.situation_set(TASK, "random20")[0]
    chosen = choose_plan(
        motion,
        situation_frames(TASK, situation),
        np.random.default_rng(0),
        PlanOptions(),
        lambda: ik_check(TASK, situation),
    )
    plan = Plan.from_trajectory(chosen.trajectory)
    assert envs.run_trial(TASK, situation, plan).success
    return situation, plan


@pytest.mark.slow
def test_fwmg_plan_through_gymnasium_step_succeeds(fwmg_plan: tuple[envs.Situation, Plan]) -> None:
    situation, plan = fwmg_plan
    env = gymnasium.make(envs.gym_id(TASK)).unwrapped
    env.reset(options={"situation": situation})
    total = 0.0
    for action in env.plan_actions(plan):
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            break
    assert terminated and info["success"] and total == 1.0


@pytest.mark.slow
def test_fwmg_plan_through_dm_env_succeeds(fwmg_plan: tuple[envs.Situation, Plan]) -> None:
    pytest.importorskip("dm_env")
    situation, plan = fwmg_plan
    env = envs.dm_env_for(TASK, np.random.default_rng(0), situation=situation)
    time_step = env.reset()
    policy = env.plan_policy(plan)
    total = 0.0
    while not time_step.last():
        time_step = env.step(policy(time_step))
        total += time_step.reward
    assert env.info["success"] and total == 1.0 and time_step.discount == 0.0
