"""Replaying a timed plan through the Gymnasium and dm_env interfaces (shared by the tests)."""

from __future__ import annotations

from typing import Any

import gymnasium

import envs
from envs.sim.plan import Plan


def replay_gym(
    task: str, situation: envs.Situation, plan: Plan
) -> tuple[float, bool, dict[str, Any]]:
    """(return, terminated, last info) of ``plan`` sent through ``step`` of the task's Gym env."""
    env = gymnasium.make(envs.gym_id(task)).unwrapped
    env.reset(options={"situation": situation})
    total, terminated, info = 0.0, False, {}
    for action in env.plan_actions(plan):
        _, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        if terminated or truncated:
            break
    return total, terminated, info


def replay_dm(
    task: str, situation: envs.Situation, plan: Plan
) -> tuple[float, Any, dict[str, Any]]:
    """(return, last TimeStep, last info) of ``plan`` through the task's dm_env interface."""
    import numpy as np

    env = envs.dm_env_for(task, np.random.default_rng(0), situation=situation)
    time_step = env.reset()
    policy = env.plan_policy(plan)
    total = 0.0
    while not time_step.last():
        time_step = env.step(policy(time_step))
        total += float(time_step.reward)
    return total, time_step, env.info
