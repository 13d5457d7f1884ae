"""MuJoCo simulation of the bimanual Panda benchmark: scenes, tasks, control, success checks.

``import envs`` loads only the names of the tasks and of the stored situation sets and registers
the Gymnasium ids (``gymnasium.make("fwmg/FlowerInVase-v0")``; :mod:`envs.wrappers.gym_ids`);
every other name below is imported on first use (PEP 562), so that ``fwmg list`` answers
without MuJoCo, scipy or even numpy.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

# Headless rendering by default (GLFW has no display here); read by `import mujoco`.
os.environ.setdefault("MUJOCO_GL", "egl")

from envs.errors import EnvsError, SituationError, UnknownSituationSetError, UnknownTaskError
from envs.stored_sets import MOVING_SETS, SAMPLED_SETS, SITUATION_SETS
from envs.task_list import task_names
from envs.wrappers.gym_ids import gym_id, register_envs, register_when_imported
from fwmg.lazy_names import lazy_names

GYM_IDS = register_when_imported()
"""The Gymnasium ids, one per task: ``gymnasium.make("fwmg/FlowerInVase-v0")``, registered
now if Gymnasium is imported, else when it is."""

EXPORTS: dict[str, tuple[str, ...]] = {
    "envs.moving_sets": ("moving_situation_set",),
    "envs.registry": ("TASKS", "TaskSpec", "get_task"),
    "envs.render": ("RenderResult", "render_trial"),
    "envs.sampling": (
        "check_situation",
        "generate_situation_sets",
        "make_situation",
        "sample_situations",
        "sampled_rng",
        "solve_left_q",
    ),
    "envs.situation_files": ("situation_set", "stored_sample"),
    "envs.sim.contacts": ("ContactEvent",),
    "envs.sim.control": ("ControlConfig",),
    "envs.sim.episode": ("Episode",),
    "envs.sim.plan": ("InvalidPlanError", "Plan", "TimingConfig"),
    "envs.sim.replanning": ("OnlineCommand", "Replanner"),
    "envs.sim.success": ("FAILURE_REASONS",),
    "envs.sim.task_env": ("SceneIds", "TaskEnv", "make"),
    "envs.sim.trial": ("TrialConfig", "check_ik", "run_trial"),
    "envs.sim.trial_outcome": ("TrialLog", "TrialOutcome"),
    "envs.situation": ("Situation", "TargetMotion"),
    "envs.target_motion": ("check_motion", "sample_motion"),
    "envs.wrappers.gym_env": ("TaskGymEnv",),
    "fwmg.demo_file": ("load_demos",),
}
"""The public names imported on first use, by the module that defines them (the imports under
TYPE_CHECKING repeat them for type checkers; a test keeps the two equal)."""

OPTIONAL_EXPORTS: dict[str, tuple[str, ...]] = {
    "envs.wrappers.dm_env": ("TaskDmEnv", "dm_env_for"),
}
"""Names that need an extra (``dm``): imported on first use like :data:`EXPORTS`, not in
``__all__``."""

__getattr__, __dir__ = lazy_names("envs", {**EXPORTS, **OPTIONAL_EXPORTS}, globals())


if TYPE_CHECKING:
    from envs.moving_sets import moving_situation_set
    from envs.registry import TASKS, TaskSpec, get_task
    from envs.render import RenderResult, render_trial
    from envs.sampling import (
        check_situation,
        generate_situation_sets,
        make_situation,
        sample_situations,
        sampled_rng,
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
    from envs.situation import Situation, TargetMotion
    from envs.situation_files import situation_set, stored_sample
    from envs.target_motion import check_motion, sample_motion
    from envs.wrappers.dm_env import TaskDmEnv as TaskDmEnv
    from envs.wrappers.dm_env import dm_env_for as dm_env_for
    from envs.wrappers.gym_env import TaskGymEnv
    from fwmg.demo_file import load_demos


__all__ = [
    "FAILURE_REASONS",
    "GYM_IDS",
    "MOVING_SETS",
    "SAMPLED_SETS",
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
    "sampled_rng",
    "situation_set",
    "solve_left_q",
    "stored_sample",
    "task_names",
]
