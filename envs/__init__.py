"""MuJoCo simulation of the bimanual Panda benchmark: scenes, tasks, control, success checks."""

import os
from typing import TYPE_CHECKING, Any

# Headless rendering by default (GLFW has no display here); read by `import mujoco`.
os.environ.setdefault("MUJOCO_GL", "egl")


from envs.errors import EnvsError, SituationError, UnknownSituationSetError, UnknownTaskError
from envs.moving_sets import MOVING_SETS, moving_situation_set
from envs.registry import TASKS, TaskSpec, get_task, task_names
from envs.render import RenderResult, render_trial
from envs.sampling import (
    SITUATION_SETS,
    check_situation,
    generate_situation_sets,
    make_situation,
    sample_situations,
    situation_set,
    solve_left_q,
)
from envs.sim.contacts import ContactEvent
from envs.sim.control import ControlConfig
from envs.sim.episode import Episode
from envs.sim.plan import InvalidPlanError, Plan, TimingConfig
from envs.sim.replanning import OnlineCommand, Replanner
from envs.sim.success import FAILURE_REASONS
from envs.sim.task_env import SceneIds, TaskEnv, make
from envs.sim.trial import TrialConfig, check_ik, run_trial
from envs.sim.trial_outcome import TrialLog, TrialOutcome
from envs.situation import Situation
from envs.target_motion import (
    TargetMotion,
    check_motion,
    sample_motion,
)
from envs.wrappers.gym_env import TaskGymEnv, gym_id, register_envs
from fwmg.demo_file import load_demos

GYM_IDS = register_envs()
"""The Gymnasium ids, one per task: ``gymnasium.make("fwmg/FlowerInVase-v0")``."""


if TYPE_CHECKING:
    from envs.wrappers.dm_env import TaskDmEnv as TaskDmEnv
    from envs.wrappers.dm_env import dm_env_for as dm_env_for


def __getattr__(name: str) -> Any:
    # envs.dm_env_for / envs.TaskDmEnv need the 'dm' extra: imported on first use, not with envs.
    if name in ("dm_env_for", "TaskDmEnv"):
        from envs.wrappers import dm_env

        return getattr(dm_env, name)
    raise AttributeError(f"module 'envs' has no attribute {name!r}")


__all__ = [
    "FAILURE_REASONS",
    "GYM_IDS",
    "MOVING_SETS",
    "SITUATION_SETS",
    "TASKS",
    "ContactEvent",
    "ControlConfig",
    "EnvsError",
    "Episode",
    "InvalidPlanError",
    "OnlineCommand",
    "Plan",
    "RenderResult",
    "Replanner",
    "SceneIds",
    "Situation",
    "SituationError",
    "TargetMotion",
    "TaskEnv",
    "TaskGymEnv",
    "TaskSpec",
    "TimingConfig",
    "TrialConfig",
    "TrialLog",
    "TrialOutcome",
    "UnknownSituationSetError",
    "UnknownTaskError",
    "check_ik",
    "check_motion",
    "check_situation",
    "generate_situation_sets",
    "get_task",
    "gym_id",
    "load_demos",
    "make",
    "make_situation",
    "moving_situation_set",
    "register_envs",
    "render_trial",
    "run_trial",
    "sample_motion",
    "sample_situations",
    "situation_set",
    "solve_left_q",
    "task_names",
]
