"""A plan of the frame-weighted method, replayed through the Gymnasium and dm_env interfaces,
ends as it does through ``run_trial`` (the environments run the benchmark's own trial)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from plan_replay import replay_dm, replay_gym

import envs
from envs.sim.plan import Plan
from experiments.plan_choice import choose_plan
from experiments.plan_options import PlanOptions
from experiments.plan_rules import ik_check
from experiments.runner import FitSpec
from experiments.situations import situation_frames
from experiments.trial_pipeline import SimPipeline

TASK = "flower_in_vase"


@pytest.fixture(scope="module")
def fwmg_plan(train_demos_copy: Callable[[str], Path]) -> tuple[envs.Situation, Plan]:
    """fwmg fitted on the expert's two training demos; its plan for random20 #0, where the
    trial succeeds."""
    from experiments.demos import dataset_files

    folder = train_demos_copy(TASK) / TASK / "train"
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
    total, terminated, info = replay_gym(TASK, *fwmg_plan)
    assert terminated and info["success"] and total == 1.0


@pytest.mark.slow
def test_fwmg_plan_through_dm_env_succeeds(fwmg_plan: tuple[envs.Situation, Plan]) -> None:
    pytest.importorskip("dm_env")
    total, time_step, info = replay_dm(TASK, *fwmg_plan)
    assert info["success"] and total == 1.0 and time_step.discount == 0.0
