"""The expert's look before it moves: :func:`envs.sim.plan_check.check_plan` on an expert plan.

The check is the one every plan gets (``envs.sim.plan_check``); the expert's own plans give it their
grasp via-point and gripper events instead of reading them from the plan's commands.
``envs.expert.run.run_expert`` uses it to choose a grasp side.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from envs.expert.planner import ExpertPlan
from envs.sim.plan_check import PlanCheck
from envs.sim.plan_check import check_plan as check_any_plan
from envs.sim.trial import TrialConfig
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv

__all__ = ["PlanCheck", "check_plan"]


def check_plan(
    env: TaskEnv,
    expert: ExpertPlan,
    ik_tolerance: float | None,
    trial: TrialConfig | None = None,
) -> PlanCheck:
    """:func:`envs.sim.plan_check.check_plan` of ``expert``'s plan, carried from its grasp
    via-point between its events, under ``trial`` (``TrialConfig()``: with the trial's
    retreat)."""
    grasp = Frame.from_pose(expert.via_points["grasp"], expert.grasp_quat)
    t_close, t_open = expert.events
    return check_any_plan(env, expert.plan, ik_tolerance, trial, (grasp, (t_close, t_open)))
