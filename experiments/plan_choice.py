"""The plan a trial executes: a fitted method's candidate plans and the rule that picks one.

A method's candidate plans (:func:`plan_candidates`) are what may vary in its executed plan
without changing its positions; :func:`choose_plan` picks one under the plan's rules
(:class:`~experiments.plan_options.PlanOptions`), the same rule for every method.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from experiments.motion import FittedMotion
from experiments.orientations import orientation_reference_order, with_orientations
from experiments.plan_options import DEFAULT_ORIENTATION, PlanOptions
from experiments.segments import SEGMENT_FRAMES, TRANSPORT
from fwmg import Demonstration, Frame, Trajectory
from fwmg.trajectory import gripper_closed

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv
    from envs.situation import Situation


def release_dwell(demos: Sequence[Demonstration]) -> tuple[float, float]:
    """(duration, sample spacing) in seconds of the demos' hold after the gripper opens.

    The segments end at the release; the demos then hold still while the fingers open. That
    hold is not a motion to learn but the plan needs it, otherwise the trial's retreat starts
    with the object still between the fingers.
    """
    durations, spacings = [], []
    for d in demos:
        if d.time is None or d.gripper is None:
            continue
        closed = gripper_closed(d.gripper)
        opened = np.flatnonzero(closed[:-1] & ~closed[1:]) + 1
        if opened.size:
            durations.append(float(d.time[-1] - d.time[opened[-1]]))
        spacings.append(float(np.median(np.diff(d.time))))
    if not durations:
        return 0.0, 0.01
    return float(np.mean(durations)), float(np.mean(spacings)) if spacings else 0.01


def with_release_dwell(traj: Trajectory, duration: float, spacing: float) -> Trajectory:
    """``traj`` extended by holding its last pose, gripper open, for ``duration`` seconds."""
    n = round(duration / spacing) if spacing > 0 else 0
    if n <= 0 or traj.time is None or traj.orientations is None:
        return traj
    hold = np.repeat(traj.positions[-1:], n, axis=0)
    return Trajectory(
        positions=np.vstack([traj.positions, hold]),
        orientations=np.vstack([traj.orientations, np.repeat(traj.orientations[-1:], n, axis=0)]),
        gripper=np.concatenate([np.asarray(traj.gripper), np.zeros(n)]),
        time=np.concatenate([traj.time, traj.time[-1] + spacing * np.arange(1, n + 1)]),
    )


@dataclass(frozen=True)
class PlanCandidate:
    """One way to execute a fitted method's output: what may vary in the executed plan.

    Attributes:
        segments: the reference demo of each segment, for methods that transform one (the
            frame-weighted family); None for the others (TP-GMM, DMP, plugged-in methods),
            whose positions do not depend on a reference.
        orientation: the demo the plan's orientations come from (the transport segment's
            reference where there is one).
    """

    segments: tuple[int, ...] | None
    orientation: int

    @property
    def is_first(self) -> bool:
        """Every reference is demo 0 (the authors' rule)."""
        return self.orientation == 0 and all(r == 0 for r in self.segments or ())

    def row_fields(self) -> dict[str, Any]:
        return {
            "reference": None if self.segments is None else list(self.segments),
            "orientation_reference": self.orientation,
        }


def plan_candidates(motion: FittedMotion, frames: Sequence[Frame]) -> list[PlanCandidate]:
    """Every method's candidate plans, nearest first: for the frame-weighted family the choices
    of one reference demo per segment (``fwmg.Segmented.reference_candidates``), orientations
    from the transport reference; for every other method the demo its orientations come from
    (:func:`orientation_reference_order` in the transport frames)."""
    per_segment = getattr(motion.model, "reference_candidates", None)
    choices = [] if per_segment is None else list(per_segment(list(frames)))
    if choices:
        # The transport segment's reference (the last; a whole-demo model has one reference).
        return [PlanCandidate(tuple(c), int(c[-1])) for c in choices]
    a, b = SEGMENT_FRAMES[TRANSPORT]
    transports = [s[TRANSPORT] for s in motion.demo_segments()]
    order = orientation_reference_order(transports, [frames[a], frames[b]])
    return [PlanCandidate(None, i) for i in order]


def generate_motion(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    orientation: str = DEFAULT_ORIENTATION,
    candidate: PlanCandidate | None = None,
) -> Trajectory:
    """The full motion for ``frames``: reach + transport positions from the method, gripper
    from the segments, orientations by the rule ``orientation`` (:data:`fwmg.ORIENTATION_RULES`)
    from the candidate's orientation reference, then the demos' hold after the release.

    ``candidate``: one of :func:`plan_candidates` (None: the first, the nearest).
    """
    if candidate is None:
        candidate = plan_candidates(motion, frames)[0]
    if candidate.segments is None:
        traj = motion.model.generate(list(frames), rng=rng)
    else:
        traj = motion.model.generate(list(frames), rng=rng, references=list(candidate.segments))
    learned = motion.learned_orientations() if orientation == "learned" else None
    traj = with_orientations(
        traj, frames, motion.demo_segments(), orientation, candidate.orientation, learned
    )
    return with_release_dwell(traj, *release_dwell(motion.demos))


PlanCheck = Callable[[Trajectory], bool]
"""Whether the robot can follow a generated motion (True: execute it)."""


@dataclass(frozen=True)
class ChosenPlan:
    """The motion a trial executes, and how it was chosen.

    Attributes:
        trajectory: the generated motion.
        candidate: the plan candidate it is (:func:`plan_candidates`).
        checked: plans checked before it (0: not checked, the ``nearest`` and ``first`` rules).
        feasible: what the check said of it; None when unchecked (False: no candidate passed,
            so the nearest is executed and fails as the check predicts).
    """

    trajectory: Trajectory
    candidate: PlanCandidate
    checked: int = 0
    feasible: bool | None = None

    @property
    def references(self) -> tuple[int, ...] | None:
        return self.candidate.segments

    def row_fields(self) -> dict[str, Any]:
        return {
            **self.candidate.row_fields(),
            "plans_checked": self.checked,
            "plan_feasible": self.feasible,
        }


def ik_check(task: str, situation: Situation, env: TaskEnv | None = None) -> PlanCheck:
    """The robot's own look before it moves: the trial's IK over the plan, without physics
    or contacts (``envs.check_ik``); feasible when the trial would not report ``ik_failed``.
    ``env``: an ``envs.make(task, situation)`` to use (reset before each check), or None."""
    import envs
    from envs.sim.plan import Plan

    env = envs.make(task, situation) if env is None else env

    def feasible(traj: Trajectory) -> bool:
        env.reset()
        failed_at, _ = envs.check_ik(task, situation, Plan.from_trajectory(traj), env=env)
        return failed_at is None

    return feasible


def choose_plan(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    options: PlanOptions,
    check: Callable[[], PlanCheck] | None = None,
) -> ChosenPlan:
    """The plan to execute for ``frames`` under ``options`` (:mod:`experiments.plan_options`),
    the same rule for every method.

    ``nearest``: the first of :func:`plan_candidates`, unchecked; ``first``: the candidate
    whose references are all demo 0, unchecked; ``feasible``: the candidates in order, the
    first that ``check()``'s predicate accepts, else the first. ``check`` makes the predicate
    (lazily: only when there is a choice to make); it is required for ``feasible``. A
    candidate whose plan equals one already checked (e.g. orientations the method makes
    itself) is not checked again.
    """
    candidates = plan_candidates(motion, frames)
    if options.reference == "nearest" or len(candidates) == 1:
        return ChosenPlan(
            generate_motion(motion, frames, rng, options.orientation, candidates[0]), candidates[0]
        )
    if options.reference == "first":
        first_demo = next(c for c in candidates if c.is_first)
        return ChosenPlan(
            generate_motion(motion, frames, rng, options.orientation, first_demo), first_demo
        )
    if check is None:
        raise ValueError("the 'feasible' reference rule needs a plan check.")
    feasible = check()
    first: Trajectory | None = None
    seen: list[Trajectory] = []
    for n, candidate in enumerate(candidates, start=1):
        traj = generate_motion(motion, frames, rng, options.orientation, candidate)
        first = traj if first is None else first
        if any(_same_plan(traj, other) for other in seen):
            continue
        seen.append(traj)
        if feasible(traj):
            return ChosenPlan(traj, candidate, n, True)
    assert first is not None
    return ChosenPlan(first, candidates[0], len(candidates), False)


def _same_plan(a: Trajectory, b: Trajectory) -> bool:
    return all(
        np.array_equal(x, y)  # type: ignore[arg-type]
        for x, y in (
            (a.positions, b.positions),
            (a.orientations, b.orientations),
            (a.gripper, b.gripper),
            (a.time, b.time),
        )
    )
