"""``--method expert``: the scripted expert re-planned in each situation, the ceiling row.

Not a learner: it plans from the task frames (``envs.expert.planner``), chooses among its grasp sides
and speeds with the rules' plan check (``shared``: the one plan check of every method,
``envs.sim.plan_check``; ``paper``: its own recording check, 8 mm) and executes, as when it records
the demos, with the trial settings of the plan rules (``experiments.plan_rules.trial_config``:
under ``shared`` the plan ends with its own withdrawal and no retreat; under ``paper`` the
trial's fixed retreat follows, as in the protocol's recordings). Its random draws come from
the trial's own generator (``TrialSpec.rng``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from experiments.plan_options import SHARED_RULES, PlanOptions
from experiments.plan_rules import trial_config
from experiments.results import Row
from experiments.situations import situation_from_dict

if TYPE_CHECKING:
    from envs.expert.planner import ExpertPlan
    from envs.expert.run import ExpertRun
    from envs.sim.plan_check import PlanCheck
    from envs.sim.task_env import TaskEnv
    from experiments.trial_spec import TrialSpec

EXPERT_METHOD = "expert"
"""The method name of the scripted expert's rows."""


@dataclass(frozen=True)
class ExpertModel:
    """What "fitting" the expert gives: nothing (it plans from the frames in each trial)."""

    def settings(self) -> list[dict[str, object]]:
        return []


TRIAL_FIELDS = (
    "success",
    "reason",
    "detail",
    "contact",
    "tracking_error",
    "events",
    "sim_time_s",
    "plan_duration_s",
    "build_time_s",
    "stage",
)
"""Fields of ``TrialOutcome.to_dict()`` copied into a trial row."""


def run_expert_spec(spec: TrialSpec) -> ExpertRun:
    """The expert's run of trial ``spec``: plan, check, execute (module docstring)."""
    from envs.expert.check import check_plan as check_expert_plan
    from envs.expert.run import run_expert
    from envs.sim.plan_check import PLAN_IK_TOLERANCE

    situation = situation_from_dict(spec.situation_params)
    rules = PlanOptions.from_variant(spec.variant).rules
    trial = trial_config(rules)
    check = None  # paper: the expert's own check, as when it records the demos
    if rules in SHARED_RULES:

        def check(env: TaskEnv, plan: ExpertPlan) -> PlanCheck:
            env.reset()
            return check_expert_plan(env, plan, PLAN_IK_TOLERANCE, trial)

    return run_expert(spec.task, situation, spec.rng(), trial=trial, check=check)


def expert_trial(spec: TrialSpec) -> Row:
    """The expert's trial ``spec`` as a trial row (:func:`run_expert_spec`)."""
    run = run_expert_spec(spec)
    result = run.outcome.to_dict(include_log=False)
    row: Row = {k: result.get(k) for k in TRIAL_FIELDS}
    row.update(
        success=bool(run.outcome.success),
        reference=None,
        orientation_reference=None,
        plans_checked=run.checked,
        plan_feasible=run.feasible,
        grasp_rotation_deg=float(np.degrees(run.plan.grasp_rotation)),
        settings=[],
        trial_wall_time_s=result.get("wall_time_s"),
        plan_points=len(run.plan.plan),
        dtw=None,
    )
    return row
