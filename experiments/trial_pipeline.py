"""The runner's pipeline for simulated trials (:class:`SimPipeline`) and the trial specs of
a task (:func:`trial_specs`): fit per segment, choose the plan, execute it, score it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from experiments.demos import load_demonstration
from experiments.expert_method import EXPERT_METHOD, TRIAL_FIELDS, ExpertModel, expert_trial
from experiments.motion import FittedMotion, fit_segmented, jdtw
from experiments.plan_choice import (
    ChosenPlan,
    PlanCandidate,
    choose_plan,
    generate_motion,
    replay_choice,
)
from experiments.plan_options import REPLAN_RATE_HZ, PlanOptions
from experiments.plan_rules import plan_check_for, trial_config
from experiments.results import Row
from experiments.revision import code_revision
from experiments.runner import FitSpec, TrialSpec
from experiments.segments import transport_part, transport_segment
from experiments.situations import situation_frames, situation_from_dict
from fwmg import Frame, Trajectory

if TYPE_CHECKING:
    from envs.sim.replanning import Replanner
    from envs.sim.task_env import TaskEnv
    from envs.sim.trial import TrialConfig
    from envs.situation import Situation


def choose_spec_plan(
    model: FittedMotion, spec: TrialSpec, env: TaskEnv | None = None, row: Row | None = None
) -> ChosenPlan:
    """:func:`choose_plan` for trial ``spec`` (its situation, seed and ``variant``).

    Args:
        model: the fitted method.
        spec: the trial.
        env: the trial's scene, freshly built (``envs.make(spec.task, situation)``): the start
            frame is read from it and the IK check runs in it; None builds one.
        row: the trial's row, when it ran already (e.g. to film it): the choice it records is
            made again without checking the candidates (:func:`replay_choice`; the same plan).
    """
    import envs

    situation = situation_from_dict(spec.situation_params)
    env = envs.make(spec.task, situation) if env is None else env
    options = PlanOptions.from_variant(spec.variant)
    frames = situation_frames(spec.task, situation, env)[: model.n_frames]
    if row is not None:
        replayed = replay_choice(model, frames, spec.rng(), options, row)
        if replayed is not None:
            return replayed
    check = plan_check_for(options.rules, spec.task, situation, env)
    return choose_plan(model, frames, spec.rng(), options, check)


def online_replanner(
    model: FittedMotion,
    frames: Sequence[Frame],
    candidate: PlanCandidate,
    options: PlanOptions,
    rng: Callable[[], np.random.Generator],
) -> Replanner:
    """The ``online`` rule's re-generation (``envs.sim.replanning``): the whole motion by
    :func:`generate_motion` in the frames [start, source, frame 2 observed], with the chosen
    candidate's references and the plan's orientation rule, a fresh ``rng()`` each time (the
    same numbers as the first plan's), at :data:`REPLAN_RATE_HZ`."""
    from envs.sim.replanning import Replanner

    start, source, others = frames[0], frames[1], list(frames[3:])

    def generate(frame2: Frame) -> Trajectory:
        return generate_motion(
            model, [start, source, frame2, *others], rng(), options.orientation, candidate
        )

    return Replanner(generate, REPLAN_RATE_HZ)


def spec_trial_config(spec: TrialSpec) -> TrialConfig:
    """The trial settings of ``spec``'s plan rules (``experiments.plan_rules.trial_config``)."""
    return trial_config(PlanOptions.from_variant(spec.variant).rules)


def spec_replanner(
    model: FittedMotion, spec: TrialSpec, chosen: ChosenPlan, env: TaskEnv | None = None
) -> Replanner | None:
    """:func:`online_replanner` for trial ``spec`` when its variant has the ``online`` rule,
    else None. ``env``: the trial's scene (the start frame is read from it)."""
    options = PlanOptions.from_variant(spec.variant)
    if options.replan != "online":
        return None
    situation = situation_from_dict(spec.situation_params)
    frames = situation_frames(spec.task, situation, env)[: model.n_frames]
    return online_replanner(model, frames, chosen.candidate, options, spec.rng)


@dataclass(frozen=True)
class SimPipeline:
    """The runner's pipeline for simulated trials: fit per segment, generate, execute."""

    def fit(self, spec: FitSpec) -> FittedMotion | ExpertModel:
        if spec.method == EXPERT_METHOD:
            return ExpertModel()
        return fit_segmented(spec)

    def trial(self, model: FittedMotion | ExpertModel, spec: TrialSpec) -> Row:
        import envs
        from envs.sim.plan import Plan
        from envs.sim.trial import run_trial

        if isinstance(model, ExpertModel):
            return expert_trial(spec)
        situation = situation_from_dict(spec.situation_params)
        env = envs.make(spec.task, situation)  # one scene for the plan check and the trial
        chosen = choose_spec_plan(model, spec, env)
        traj = chosen.trajectory
        plan = Plan.from_trajectory(traj)
        replanner = spec_replanner(model, spec, chosen, env)
        env.reset()
        config = spec_trial_config(spec)
        outcome = run_trial(spec.task, situation, plan, config=config, env=env, replanner=replanner)
        result = outcome.to_dict(include_log=False)
        row: Row = {k: result.get(k) for k in TRIAL_FIELDS}
        if "replan" in result:  # open-loop rows keep their fields
            row["replan"] = result["replan"]
        row.update(chosen.row_fields())
        row["settings"] = model.settings()
        row["success"] = bool(outcome.success)
        row["trial_wall_time_s"] = result.get("wall_time_s")
        row["plan_points"] = len(plan)
        row["dtw"] = None
        if spec.ground_truth:
            gt = transport_segment(load_demonstration(spec.ground_truth))
            row["dtw"] = jdtw(transport_part(traj, chosen.candidate.withdrawal), gt.positions)
        return row


def trial_specs(
    task: str,
    methods: Sequence[str],
    situation_set: str,
    situations: Sequence[Situation],
    train_demos: Sequence[str],
    seed: int,
    ground_truth: Sequence[str] | None = None,
    options: PlanOptions | None = None,
) -> list[TrialSpec]:
    """One trial per (method, situation) of a task; ``options`` are the plans' rules
    (:class:`~experiments.plan_options.PlanOptions`), recorded as the trials' ``variant``."""
    variant = (options or PlanOptions()).variant
    revision = code_revision()
    specs = []
    for m in methods:
        fit = FitSpec(task=task, method=m, demos=tuple(str(p) for p in train_demos), seed=seed)
        for i, s in enumerate(situations):
            specs.append(
                TrialSpec(
                    task=task,
                    method=m,
                    situation_set=situation_set,
                    situation=i,
                    seed=seed,
                    fit=fit,
                    situation_params=s.to_dict(),
                    ground_truth=None if ground_truth is None else str(ground_truth[i]),
                    variant=variant,
                    revision=revision,
                )
            )
    return specs
