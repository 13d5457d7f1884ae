"""The expert at work: choose a grasp side, run the trial, keep the demo it performed.

Choosing the grasp side (:func:`run_expert`): the objects are symmetric about their axis, so
the expert may take them from any side (in steps of 22.5 degrees, the roller's 16 faces). It
prefers the side of ``env.grasp_pose()``, whose approach axis is the axis the object is tilted
about on the way to the target (``envs.sim.poses.grasp_approach_yaw``: the flower then turns
in the plane of the fingers instead of creeping in the grasp), tries the others in order of
their distance from it (then
all of them again, slower, if none works), and executes the first plan that the arm can
follow, checked kinematically with the trial's own IK and a clearance check against the
containers and the left arm (:func:`check_plan`), as a person looks before moving. The trial
is then run once; its outcome is the expert's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.expert.check import check_plan
from envs.expert.config import ExpertConfig
from envs.expert.planner import (
    DEFAULT_STYLE,
    ExpertPlan,
    check_style,
    exit_depth,
    expert_config,
    plan_expert,
)
from envs.expert.pour import POUR_SIDES, plan_pour, pour_turns
from envs.sampling import sample_situations
from envs.sim.plan_check import PlanCheck
from envs.sim.task_env import make
from envs.sim.trial import TrialConfig, run_trial
from envs.sim.trial_outcome import TrialLog, TrialOutcome
from fwmg.demo_file import DemoRecord
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv
    from envs.situation import Situation

Vec = NDArray[np.float64]

PlanChecker = Callable[["TaskEnv", ExpertPlan], PlanCheck]
"""How :func:`run_expert` checks a candidate plan in a scene (reset before each call)."""


def _log_array(log: TrialLog | dict[str, ArrayLike], *names: str) -> Vec:
    for name in names:
        value = log.get(name) if isinstance(log, dict) else getattr(log, name, None)
        if value is not None:
            return np.asarray(value, dtype=np.float64)
    raise KeyError(f"trial log has none of {names}")


def demo_from_outcome(
    outcome: TrialOutcome, frames: Sequence[Frame], end_time: float, metadata: dict[str, Any]
) -> DemoRecord:
    """The demo the robot actually performed: the trial log up to ``end_time`` (the plan's end).

    ``frames`` are the situation's [source, target]; the start frame is the logged TCP pose at
    ``t = 0``. The trial's own retreat and settling after the plan are not part of the demo.
    """
    log = outcome.log
    time = _log_array(log, "time")
    keep = time <= end_time + 1e-9
    arrays = {
        "time": time,
        "tcp_positions": _log_array(log, "tcp_pos", "tcp_positions"),
        "tcp_orientations": _log_array(log, "tcp_quat", "tcp_orientations"),
        "gripper_command": _log_array(log, "gripper_cmd", "gripper_command"),
        "gripper_width": _log_array(log, "gripper_width"),
        "joint_positions": _log_array(log, "q", "right_q", "joint_positions"),
        "object_poses": _log_array(log, "object_pose", "object_poses"),
    }
    arrays = {k: v[keep] for k, v in arrays.items()}
    q = arrays["tcp_orientations"]
    start = Frame.from_pose(arrays["tcp_positions"][0], q[0])
    return DemoRecord(**arrays, frames=[start, *frames], metadata=metadata)


class ExpertFailedError(RuntimeError):
    """The expert did not succeed in a situation within its attempts."""


@dataclass(frozen=True, eq=False)
class ExpertRun:
    """One attempt of the expert: its plan, the trial outcome, the demo if it succeeded, how
    many candidate plans it checked and whether the executed one passed the check."""

    plan: ExpertPlan
    outcome: TrialOutcome
    record: DemoRecord | None
    checked: int = 0
    feasible: bool = False


SECOND_ROUND_SLOWDOWN = 0.6
"""Speed and rotation-rate factor of :func:`run_expert`'s second round of grasp sides."""

HORIZON_MARGIN_S = 1.0
"""Seconds of the task's horizon left unused by the expert's plan (after retreat and settle)."""


def run_expert(
    task: str,
    situation: Situation,
    rng: np.random.Generator,
    config: ExpertConfig | None = None,
    metadata: dict[str, Any] | None = None,
    style: str = DEFAULT_STYLE,
    trial: TrialConfig | None = None,
    check: PlanChecker | None = None,
) -> ExpertRun:
    """Plan one demo in ``situation``, execute it with ``envs.run_trial``; never raises on failure.

    Like a person choosing how to take the object, the expert tries the grasp sides of
    ``config.grasp_rotations`` in order (each with fresh variability) and executes the first
    plan that the arm can follow without touching the containers or the left arm
    (:func:`check_plan`), or else the one that gets furthest. ``style``
    (:data:`EXPERT_STYLES`) picks the default ``config`` and is recorded in the demo.
    ``trial``: the trial's settings, checked and executed (``TrialConfig()``: with the
    trial's retreat, as the protocol's demos were recorded; ``envs.sim.trial.NO_RETREAT``: the
    plan's own withdrawal is the end). ``check``: how a candidate plan is checked (default:
    :func:`check_plan` at ``config.ik_tolerance`` under ``trial``, the recording standard).
    """
    config = config or expert_config(task, style)
    env = make(task, situation)
    frames = list(env.frames)
    depth = exit_depth(env)
    trial = TrialConfig() if trial is None else trial
    # Room in the task's horizon for the trial's retreat and settling, plus a margin.
    max_duration = (
        float(env.config.horizon_s) - trial.retreat_duration_s - trial.settle_s - HORIZON_MARGIN_S
    )
    best: tuple[float, ExpertPlan] | None = None
    # A second round, slower (more time for the wrist near the joint limits), if no side works.
    slow = replace(
        config,
        speed=config.speed * SECOND_ROUND_SLOWDOWN,
        rotation_rate=config.rotation_rate * SECOND_ROUND_SLOWDOWN,
    )
    # A pouring task (``pour_poses`` in its module) is demonstrated by pouring, each grasp
    # side with the wrist turning one way, then the other (``envs.expert.pour.POUR_SIDES``);
    # only if no side and speed can pour the first way, with the bowl's frame turned
    # (``envs.expert.pour.POUR_TURNS``).
    pour_poses = getattr(env.task.module, "pour_poses", None)
    planner_rounds: list[list[Callable[..., ExpertPlan]]] = (
        [[plan_expert]]
        if pour_poses is None
        else [
            [
                partial(plan_pour, geometry=pour_poses, flip=flip, bowl_turn=turn)
                for flip in POUR_SIDES
            ]
            for turn in pour_turns(env.task.symmetry.container)
        ]
    )
    candidates = [
        (c, offset, planner)
        for planners in planner_rounds
        for c in (config, slow)
        for offset in config.grasp_rotations
        for planner in planners
    ]
    checked, ok = 0, False
    for cfg, offset, planner in candidates:
        candidate = planner(
            env.tcp_pose(),
            env.grasp_pose(),
            frames[0],
            frames[1],
            depth,
            cfg,
            rng,
            offset,
            max_duration=max_duration,
            obstacle=frames[2] if len(frames) > 2 else None,
        )
        if check is None:
            result = check_plan(env, candidate, config.ik_tolerance, trial)
        else:
            result = check(env, candidate)
        checked += 1
        if best is None or result.progress > best[0]:
            best = (result.progress, candidate)
        if result.ok:
            ok = True
            break
    assert best is not None
    expert = best[1]
    outcome = run_trial(task, situation, expert.plan, config=trial, env=env)
    record = None
    if outcome.success:
        meta = {
            "task": task,
            "situation": situation.to_dict(),
            "source": "scripted",
            "style": check_style(style),
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "expert": {
                "events": [e if math.isfinite(e) else None for e in expert.events],
                "via_points": {k: v.tolist() for k, v in expert.via_points.items()},
                "grasp_rotation": expert.grasp_rotation,
            },
            **(metadata or {}),
        }
        record = demo_from_outcome(outcome, frames, expert.duration, meta)
    return ExpertRun(expert, outcome, record, checked, ok)


def record_expert_demo(
    task: str,
    situation: Situation,
    rng: np.random.Generator,
    config: ExpertConfig | None = None,
    metadata: dict[str, Any] | None = None,
    max_attempts: int = 5,
    style: str = DEFAULT_STYLE,
) -> DemoRecord:
    """A successful expert demo in ``situation``: retries with fresh variability draws.

    Raises:
        ExpertFailedError: if ``max_attempts`` attempts all fail (the reasons are listed).
    """
    reasons = []
    for attempt in range(1, max_attempts + 1):
        meta = {**(metadata or {}), "attempts": attempt}
        run = run_expert(task, situation, rng, config, meta, style)
        if run.record is not None:
            return run.record
        reasons.append(run.outcome.reason)
    raise ExpertFailedError(
        f"the expert failed {max_attempts} times in {task} situation {situation.to_dict()}: {reasons}"
    )


def measure_success_rate(
    task: str,
    n: int,
    seed: int,
    progress: Callable[[int, ExpertRun], None] | None = None,
    indices: Sequence[int] | None = None,
    style: str = DEFAULT_STYLE,
) -> list[dict[str, Any]]:
    """Run the expert once (no retry) in ``n`` situations of ``sample_situations(task, n,
    default_rng(seed))``, demo ``i`` seeded ``[seed, i]``; one JSON-safe row per situation.
    ``indices`` selects some of the ``n`` (to split the measurement across processes)."""
    situations = sample_situations(task, n, np.random.default_rng(seed))
    rows = []
    for i in range(n) if indices is None else indices:
        situation = situations[i]
        run = run_expert(task, situation, np.random.default_rng([seed, i]), style=style)
        rows.append(
            {
                "task": task,
                "style": style,
                "index": i,
                "success": run.outcome.success,
                "reason": run.outcome.reason,
                "detail": run.outcome.detail,
                "grasp_rotation_deg": float(np.degrees(run.plan.grasp_rotation)),
                "plan_duration_s": run.plan.duration,
                "wall_time_s": run.outcome.wall_time_s,
            }
        )
        if progress is not None:
            progress(i, run)
    return rows
