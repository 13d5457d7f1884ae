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

import fwmg
from experiments.motion import FittedMotion
from experiments.orientations import orientation_reference_order, with_orientations
from experiments.plan_options import DEFAULT_ORIENTATION, SHARED_RULES, PlanOptions
from experiments.plan_rules import shared_order, source_step, turned_source
from experiments.segments import SEGMENT_FRAMES, TRANSPORT
from fwmg import Demonstration, Frame, Trajectory
from fwmg.trajectory import gripper_closed

if TYPE_CHECKING:
    pass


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
        orientation: the demo the plan's orientations come from.
        source_turn: the turn (rad) of the situation's source frame about its axis to the
            equivalent frame the method is given (``experiments.plan_rules``); None: the
            frame as given (the ``paper`` rules).
        yaw_offset: the turned source's yaw minus the orientation demo's source yaw (rad).
        withdrawal: the plan goes on with the generated withdrawal (``shared`` rules); else
            it ends at the release with the demos' hold (``paper`` rules).
        entry_hold: the orientations come from the demos held from their place event on
            (``shared`` rules, in a task whose place holds the orientation:
            ``FittedMotion.demo_segments``).
    """

    segments: tuple[int, ...] | None
    orientation: int
    source_turn: float | None = None
    yaw_offset: float | None = None
    withdrawal: bool = False
    entry_hold: bool = False

    @property
    def is_first(self) -> bool:
        """Every reference is demo 0 (the authors' rule)."""
        return self.orientation == 0 and all(r == 0 for r in self.segments or ())

    def frames_for(self, frames: Sequence[Frame]) -> list[Frame]:
        """The situation's frames as the method sees them for this candidate."""
        if self.source_turn is None:
            return list(frames)
        return turned_source(frames, self.source_turn)

    def row_fields(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "reference": None if self.segments is None else list(self.segments),
            "orientation_reference": self.orientation,
        }
        if self.source_turn is not None:  # the paper rules' rows keep their fields
            out["source_turn_deg"] = round(float(np.degrees(self.source_turn)), 6)
            out["yaw_offset_deg"] = round(float(np.degrees(self.yaw_offset or 0.0)), 6)
        return out


def plan_candidates(
    motion: FittedMotion, frames: Sequence[Frame], rules: str = "paper"
) -> list[PlanCandidate]:
    """Every method's candidate plans under ``rules``, in the order they are tried.

    ``shared`` (``experiments.plan_rules``): one demo and one equivalent source frame per
    candidate, the same order for every method, its orientations held from the demos' place
    event on where the task's place holds them (``release-orientation``: never). ``paper``: for
    the frame-weighted family the
    choices of one reference demo per paper segment (``fwmg.Segmented.reference_candidates``),
    orientations from the transport reference; for every other method the demo its
    orientations come from (:func:`orientation_reference_order` in the transport frames).
    """
    per_segment = getattr(motion.model, "reference_candidates", None)
    segmented = isinstance(motion.model, fwmg.Segmented)
    if rules in SHARED_RULES:
        choices = [] if per_segment is None else list(per_segment(list(frames)))
        n = len(choices[0]) if choices else 0
        shared = shared_order(motion.demos, frames, source_step(motion.spec.task))
        hold = rules == "shared"
        return [
            PlanCandidate((r,) * n if n else None, r, turn, offset, True, hold)
            for r, turn, offset in shared
        ]
    if per_segment is not None and segmented:
        choices = list(per_segment(list(frames), len(SEGMENT_FRAMES)))
    else:
        choices = [] if per_segment is None else list(per_segment(list(frames)))
    if choices:
        # The transport segment's reference (a whole-demo model has one reference).
        return [PlanCandidate(tuple(c), int(c[-1])) for c in choices]
    a, b = SEGMENT_FRAMES[TRANSPORT]
    transports = [s[TRANSPORT] for s in motion.demo_segments()]
    order = orientation_reference_order(transports, [frames[a], frames[b]])
    return [PlanCandidate(None, i) for i in order]


def until_release(traj: Trajectory) -> Trajectory:
    """``traj`` up to and including its release point (the first open point after the first
    close): a segmented motion without its withdrawal segment."""
    if traj.gripper is None:
        return traj
    closed = gripper_closed(traj.gripper)
    first = np.flatnonzero(closed)
    if not first.size:
        return traj
    reopened = np.flatnonzero(~closed[first[0] :])
    if not reopened.size:
        return traj
    m = int(first[0] + reopened[0]) + 1

    def cut(a: Any) -> Any:
        return None if a is None else a[:m]

    return Trajectory(
        positions=traj.positions[:m],
        orientations=cut(traj.orientations),
        gripper=cut(traj.gripper),
        time=cut(traj.time),
        covariances=cut(traj.covariances),
        progress=cut(traj.progress),
    )


def generate_motion(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    orientation: str = DEFAULT_ORIENTATION,
    candidate: PlanCandidate | None = None,
) -> Trajectory:
    """The full motion for ``frames``, in the candidate's frames (``frames_for``): positions
    from the method, gripper from the segments, orientations by the rule ``orientation``
    (:data:`fwmg.ORIENTATION_RULES`) from the candidate's orientation reference; then the
    generated withdrawal (``candidate.withdrawal``) or, cut at the release, the demos' hold.

    ``candidate``: one of :func:`plan_candidates` (None: the first of the ``paper`` rules).
    """
    if candidate is None:
        candidate = plan_candidates(motion, frames)[0]
    frames = candidate.frames_for(frames)
    if candidate.segments is None:
        traj = motion.model.generate(list(frames), rng=rng)
    else:
        references = list(candidate.segments)
        n_methods = len(getattr(motion.model, "methods", references))
        # the paper rules choose the paper segments' references; the withdrawal (cut off
        # below) takes the transport's
        references += references[-1:] * (n_methods - len(references))
        traj = motion.model.generate(list(frames), rng=rng, references=references)
    if not candidate.withdrawal and isinstance(motion.model, fwmg.Segmented):
        traj = until_release(traj)
    held = candidate.entry_hold
    learned = motion.learned_orientations(held) if orientation == "learned" else None
    traj = with_orientations(
        traj,
        frames,
        motion.demo_segments(held),
        orientation,
        candidate.orientation,
        learned,
        withdrawal=candidate.withdrawal,
    )
    if candidate.withdrawal:
        return traj
    return with_release_dwell(traj, *release_dwell(motion.demos))


PlanCheck = Callable[[Trajectory], "bool | float"]
"""Whether the robot can follow a generated motion: True or 1.0 (execute it), else False or
the fraction of the plan that passed (``experiments.plan_rules.shared_check``)."""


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


def choose_plan(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    options: PlanOptions,
    check: Callable[[], PlanCheck] | None = None,
) -> ChosenPlan:
    """The plan to execute for ``frames`` under ``options`` (:mod:`experiments.plan_options`),
    the same rule for every method.

    ``nearest``: the first of :func:`plan_candidates` (under ``options.rules``), unchecked;
    ``first``: the first candidate whose references are all demo 0, unchecked; ``feasible``:
    the candidates in order, the first that ``check()``'s predicate accepts, else the one it
    found the furthest along (ties to the earlier: the first, under a yes/no check).
    ``check`` makes the predicate (lazily: only when there is a choice to make); it is
    required for ``feasible``. A candidate whose plan equals one already checked (e.g.
    orientations the method makes itself) is not checked again.
    """
    candidates = plan_candidates(motion, frames, options.rules)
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
    best: tuple[float, Trajectory, PlanCandidate] | None = None
    seen: list[Trajectory] = []
    for n, candidate in enumerate(candidates, start=1):
        traj = generate_motion(motion, frames, rng, options.orientation, candidate)
        if best is None:
            best = (-1.0, traj, candidate)
        if any(_same_plan(traj, other) for other in seen):
            continue
        seen.append(traj)
        progress = float(feasible(traj))
        if progress >= 1.0:
            return ChosenPlan(traj, candidate, n, True)
        if progress > best[0]:
            best = (progress, traj, candidate)
    assert best is not None
    return ChosenPlan(best[1], best[2], len(candidates), False)


CHOICE_FIELDS = (
    "reference",
    "orientation_reference",
    "source_turn_deg",
    "yaw_offset_deg",
    "plans_checked",
    "plan_feasible",
)
"""The fields of a trial's row that :meth:`ChosenPlan.row_fields` writes."""


def replay_choice(
    motion: FittedMotion,
    frames: Sequence[Frame],
    rng: np.random.Generator,
    options: PlanOptions,
    row: dict[str, Any],
) -> ChosenPlan | None:
    """The plan :func:`choose_plan` chose for the trial whose row is ``row`` (its
    :data:`CHOICE_FIELDS`), without checking the candidates again: the candidates up to the
    chosen one are generated in the same order from the same ``rng`` (the chosen one's
    motion is then the same), the checks' verdicts are read from the row. None when the row
    does not say (no check was made, or the fields do not name one candidate): then call
    :func:`choose_plan`.
    """
    if options.reference != "feasible" or not row.get("plans_checked"):
        return None
    candidates = plan_candidates(motion, frames, options.rules)
    if len(candidates) == 1:
        return None
    wanted = {k: row.get(k) for k in CHOICE_FIELDS}
    if row.get("plan_feasible") is True:
        index = int(row["plans_checked"]) - 1
    else:
        named = [i for i, c in enumerate(candidates) if _fields_of(c, row) == wanted]
        if len(named) != 1:
            return None
        index = named[0]
    if not 0 <= index < len(candidates):
        return None
    for candidate in candidates[: index + 1]:
        traj = generate_motion(motion, frames, rng, options.orientation, candidate)
    feasible = row.get("plan_feasible") is True
    chosen = ChosenPlan(
        traj, candidates[index], index + 1 if feasible else len(candidates), feasible
    )
    fields = chosen.row_fields()
    if {k: fields.get(k) for k in CHOICE_FIELDS} != wanted:
        return None
    return chosen


def _fields_of(candidate: PlanCandidate, row: dict[str, Any]) -> dict[str, Any]:
    """:data:`CHOICE_FIELDS` of ``candidate`` chosen as the best of an infeasible lot."""
    fields = {
        **candidate.row_fields(),
        "plans_checked": row.get("plans_checked"),
        "plan_feasible": row.get("plan_feasible"),
    }
    return {k: fields.get(k) for k in CHOICE_FIELDS}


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
