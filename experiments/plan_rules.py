"""The ``shared`` plan rules (docs/design.md section 5): candidates over the source frame's turns
to other grasp sides and the reference demos, each consistent, and the one plan check.

- **Grasp sides.** The hand may take the object from any of its sides (the round stem, the
  roller's 16 faces, the cup's 16 walls), so the source frame's yaw about its axis carries no
  meaning for the task: a turn of it by a multiple of ``step`` (the task module's
  ``GRASP_YAW_STEP``, 22.5 degrees for every task: the sides the scripted expert grasps from,
  checked against the grasped geometry by a test) gives the same grasp at another side. The
  rest of the source body need not repeat at that step (the square stem weight, the holder's
  square base): nothing the hand does depends on it, and the check tests the clearance of
  everything it passes. For a
  reference demo, the turns ``k step`` of the situation's source frame are ordered by how near
  the turned frame's yaw comes to the demo's source yaw (both measured in the world, the right
  arm's base frame, in which every situation's start frame is the same), ties in the order 0,
  +step, -step, ...; the :data:`MAX_TURNS` nearest are tried (half a turn of sides, centred on
  the demo's; a body of revolution with step 0 gets the demo's own yaw and quarter turns).
- **References.** The demos are ordered by the distance between the target's position seen
  from the source frame (turned to the demo's nearest yaw) in the new situation and in the
  demo, nearest first, ties by index: the same order for every method.
- **Candidates.** Turn rank first, reference second: (nearest turn, nearest demo), (nearest
  turn, next demo), ..., then the second-nearest turns, and so on. A candidate's frames are
  the situation's with the source turned; every segment of it (reach, transport, withdrawal)
  takes its reference demo (methods that transform one) and its orientations from the
  candidate's demo: positions and orientations never come from two demos. A rotated approach
  that no demo performed comes after every demo-like one.
- **The insertion's orientation.** In a task whose place is an insertion along the target's
  axis (``envs.registry.TaskSpec.place_holds_orientation``), every segment's orientations come
  from the candidate's demo with its orientation at its place event (the object's entry into
  the target, ``envs.sim.demo_events``) kept to the end: after the entry the demo records the
  arm giving way to the contact (the roller's demo 0 tilts the hand by 3.3 degrees), which a
  plan would otherwise command before the object is in. ``release-orientation`` keeps the
  rules without it.
- **Withdrawal.** The plan goes on after the release with the withdrawal segment the method
  generates in the target frame; the trial adds no retreat (``envs.sim.trial.NO_RETREAT``).
- **Check.** ``feasible`` runs :func:`envs.sim.plan_check.check_plan` (the expert's check: the
  trial's IK within 8 mm and the clearance of the desired configurations along the whole plan,
  withdrawal included) on each candidate in order and executes the first that passes, else the
  one checked furthest (ties to the earlier).

The grid of sides was a quarter turn (the source body's own symmetry,
``envs.tasks.symmetry.source_yaw_step``)
until the failure analysis of docs/benchmark.md: on the development situations the demo's own
side failed the reach and the quarter turns the place, where a side in between passes both.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from experiments.plan_options import SHARED_RULES
from fwmg import Demonstration, Frame, Trajectory

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv
    from envs.sim.trial import TrialConfig
    from envs.situation import Situation

MAX_TURNS = 8
"""Source turns tried per reference demo: 8 sides of 22.5 degrees, half a turn around the demo's
own side (the quarter turns' rule tried 4: 0, +-90 and 180 degrees)."""


def world_yaw(frame: Frame) -> float:
    """Azimuth (rad) of ``frame``'s x axis in the world's horizontal plane."""
    x = frame.A[:, 0]
    return math.atan2(float(x[1]), float(x[0]))


def wrap(angle: float) -> float:
    """``angle`` in (-pi, pi]."""
    out = math.remainder(angle, 2.0 * math.pi)
    return math.pi if out == -math.pi else out


def source_turns(source: Frame, demo_source: Frame, step: float) -> list[float]:
    """Turns (rad, in (-pi, pi]) of ``source`` about its axis to equivalent frames, nearest
    ``demo_source``'s yaw first (module docstring); ``step`` 0: a body of revolution."""
    wanted = wrap(world_yaw(demo_source) - world_yaw(source))
    if step <= 0.0:
        turns = [wrap(wanted + o) for o in (0.0, math.pi / 2, -math.pi / 2, math.pi)]
    else:
        order = max(1, round(2.0 * math.pi / step))
        offsets = [0] + [s * k for k in range(1, order) for s in (1, -1)]
        turns = list(dict.fromkeys(wrap(o * step) for o in offsets[:order]))
    return sorted(turns, key=lambda t: round(abs(wrap(t - wanted)), 9))[:MAX_TURNS]


def turned_source(frames: Sequence[Frame], turn: float) -> list[Frame]:
    """[start, source turned by ``turn`` about its axis, target]."""
    from envs.tasks.symmetry import rotated_about_axis

    start, source, *rest = frames
    return [start, rotated_about_axis(source, turn), *rest]


def _relation(source: Frame, target: Frame) -> np.ndarray:
    return np.asarray(source.A.T @ (target.b - source.b))


def shared_order(
    demos: Sequence[Demonstration], frames: Sequence[Frame], step: float
) -> list[tuple[int, float, float]]:
    """The candidates (demo index, turn of the source (rad), turn's distance from the demo's
    yaw (rad)) in the order of the module docstring. ``demos``: 3-frame demos [start,
    source, target]; ``frames``: the situation's."""
    turns = [source_turns(frames[1], d.frames[1], step) for d in demos]
    distances = []
    for d, ts in zip(demos, turns):
        mine = _relation(turned_source(frames, ts[0])[1], frames[2])
        distances.append(float(np.linalg.norm(mine - _relation(d.frames[1], d.frames[2]))))
    refs = [int(i) for i in np.argsort(distances, kind="stable")]
    out = []
    for rank in range(max(len(t) for t in turns)):
        for r in refs:
            if rank < len(turns[r]):
                t = turns[r][rank]
                off = wrap(world_yaw(frames[1]) + t - world_yaw(demos[r].frames[1]))
                out.append((r, t, off))
    return out


def source_step(task: str) -> float:
    """The step (rad) of the source turns: the task's grasp sides (``GRASP_YAW_STEP``)."""
    import envs

    return envs.get_task(task).grasp_yaw_step


def ik_check(
    task: str, situation: Situation, env: TaskEnv | None = None
) -> Callable[[Trajectory], bool]:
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


def shared_check(env: TaskEnv) -> Callable[[Trajectory], float]:
    """The one plan check (``envs.sim.plan_check.check_plan``, no retreat: the plan withdraws by
    itself) in ``env`` (reset before each check): the fraction of the plan that passed."""
    from envs.sim.plan import Plan
    from envs.sim.plan_check import check_plan
    from envs.sim.trial import NO_RETREAT

    def progress(traj: Trajectory) -> float:
        env.reset()
        return check_plan(env, Plan.from_trajectory(traj), trial=NO_RETREAT).progress

    return progress


def plan_check_for(
    rules: str, task: str, situation: Situation, env: TaskEnv | None = None
) -> Callable[[], Callable[[Trajectory], bool | float]]:
    """The ``feasible`` rule's check under ``rules`` (made lazily, in ``env`` or a scene built
    for ``situation``): :func:`shared_check`, or for ``paper`` the trial's IK alone
    (:func:`ik_check`)."""
    import envs

    def make() -> Callable[[Trajectory], bool | float]:
        scene = envs.make(task, situation) if env is None else env
        return shared_check(scene) if rules in SHARED_RULES else ik_check(task, situation, scene)

    return make


def trial_config(rules: str) -> TrialConfig:
    """The trial's settings under ``rules``: no retreat for ``shared`` plans (they withdraw
    by themselves), the fixed retreat for ``paper`` ones."""
    from envs.sim.trial import NO_RETREAT, TrialConfig

    return NO_RETREAT if rules in SHARED_RULES else TrialConfig()
