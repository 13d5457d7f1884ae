"""Situations "within the kinematic limits of the task": checks, sampling and the fixed sets.

A situation is valid when (:func:`check_situation`):

1. every number lies in the task's :class:`~envs.sim.task_config.SituationRanges`;
2. ``left_q`` is inside the left arm's joint ranges and puts the left TCP where it must be to
   hold the target container at frame 2 (within 2 mm / 0.02 rad);
3. the right arm reaches the nominal grasp pose and the nominal place pose (mink IK on the
   robot-only model, started at home with the posture pulled towards home as the trial's IK
   does, converges within 1 mm / 0.01 rad, 0.05 rad inside the joint ranges), also with the
   pose moved 3 cm further from the shoulder (room for the controller's tracking error);
4. nothing collides at rest (the object's resting contact with the source excepted), with the
   right arm at its grasp configuration (gripper open), nor at its place configuration (object in
   the target, fingers on the object: those contacts and the object's resting contact with the
   target excepted). A collision is a contact with penetration (``dist < 0``). In a task with an
   obstacle, the right arm at both configurations, and after the trial's retreat from the place
   pose, keeps :data:`envs.validation.OBSTACLE_CLEARANCE` from it.

:func:`sample_situations` draws uniformly in the ranges, solves ``left_q`` with mink and keeps the
draws that pass the checks: deterministic given the Generator. The fixed sets ``train`` (2),
``validation`` (4) and ``random20`` (20) come from fixed seeds and are stored as JSON in
``envs/situations/``, and so is ``sampled200``, the 200 that ``sample_situations`` draws from
seed 0 (:func:`stored_sample`); ``python -m envs.make_situation_sets`` regenerates them. The ``train``
pair is drawn like two demonstrations by one person (:func:`sample_training_pair`): its frame-2
origins seen from frame 1 lie :data:`TRAIN_PAIR_DISTANCE` apart, as in the paper's real pair
(0.18 m), not anywhere in the ranges.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from pathlib import Path
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import SituationError
from envs.registry import TaskSpec, get_task
from envs.sim import scene
from envs.sim.contacts import geom_label
from envs.sim.poses import source_frame, target_frame
from envs.sim.reach import IKResult, seed_grid, shared_ik, world_to_base
from envs.sim.task_env import TaskEnv
from envs.sim.trial import TrialConfig
from envs.situation import Situation
from envs.situation_files import set_path, set_seed, write_situation_file
from envs.stored_sets import SAMPLED_SETS, SITUATION_SETS
from envs.task_list import task_names
from envs.validation import (
    check_obstacle_clearance,
    check_ranges,
    left_tcp_target,
    situation_frames,
)
from fwmg.frames import Frame
from fwmg.seeds import spawn_key

MAX_ATTEMPTS_PER_SITUATION = 100

TRAIN_PAIR_DISTANCE = (0.15, 0.21)
"""Range (m) of the distance between the two training situations' frame-2 origins seen from
frame 1 (the paper's real flower pair: 0.18 m)."""


def solve_left_q(
    task: str, target_position: Iterable[float], target_tilt: float, target_yaw: float
) -> NDArray[np.float64]:
    """Left arm configuration (7,) holding ``task``'s target container at the given pose.

    Raises:
        SituationError: the left arm cannot reach that pose.
    """
    spec = get_task(task)
    position = cast("tuple[float, float, float]", tuple(target_position))  # checked by Situation
    probe = Situation(task, (0.5, 0.0, 0.0), position, target_tilt, target_yaw,
                      tuple(scene.HOME_Q))  # fmt: skip
    _, frame2 = situation_frames(spec, probe)
    goal = world_to_base(left_tcp_target(spec, frame2), scene.LEFT_BASE_POS)
    result = shared_ik().solve_from_seeds(goal, seed_grid(goal))
    if not result.converged:
        raise SituationError(
            f"{task}: the left arm cannot hold the target at {np.round(frame2.b, 3).tolist()} "
            f"(tilt {target_tilt:.3f}, yaw {target_yaw:.3f} rad): IK error "
            f"{result.position_error * 1e3:.1f} mm / {result.orientation_error:.3f} rad."
        )
    return result.q


REACH_MARGIN = 0.03
"""The grasp and place poses must stay reachable when moved this far further out, m."""
SHOULDER = np.array([0.0, 0.0, 0.333])
"""The right arm's shoulder (joint 2 axis) in the world, m."""


def right_reach(env: TaskEnv) -> dict[str, IKResult]:
    """Right-arm IK results for the nominal grasp and place poses of ``env``.

    Each is solved from the home configuration with the posture pulled towards home, the way
    the trial's differential IK (``envs.sim.control``) settles: a pose that is reachable only on
    another branch of the arm (e.g. with joint 1 turned half a revolution) does not count. The
    pose moved :data:`REACH_MARGIN` further away from the shoulder must be reachable too (from
    the first solution): a tracking controller with centimetre errors needs that room. A result
    counts as converged only if both are.
    """
    ik = shared_ik()
    out = {}
    for name, pose in (("grasp", env.grasp_frame()), ("place", env.place_frame())):
        goal = world_to_base(pose, scene.RIGHT_BASE_POS)
        result = ik.solve(goal, scene.HOME_Q, posture=scene.HOME_Q)
        outward = (pose.b - SHOULDER) / np.linalg.norm(pose.b - SHOULDER)
        further = Frame(pose.A, pose.b + REACH_MARGIN * outward)
        spare = ik.solve(world_to_base(further, scene.RIGHT_BASE_POS), result.q, scene.HOME_Q)
        if result.converged and not spare.converged:
            result = dataclasses.replace(
                result,
                converged=False,
                position_error=spare.position_error,
                orientation_error=spare.orientation_error,
            )
        out[name] = result
    return out


def collisions(env: TaskEnv, allowed: set[frozenset[str]] | None = None) -> list[str]:
    """Penetrating contacts in ``env.data`` (after ``mj_forward``) not between allowed groups.

    Groups: ``object``, ``source``, ``target``, ``right_fingers``; ``allowed`` holds pairs of
    groups (as frozensets) whose contacts are fine.
    """
    m, d, ids = env.model, env.data, env.ids
    groups = {
        **{int(g): "object" for g in ids.object_geoms},
        **{int(g): "source" for g in ids.source_geoms},
        **{int(g): "target" for g in ids.target_geoms},
        **{int(g): "right_fingers" for g in ids.right.finger_geoms},
    }
    out = []
    for c in d.contact[: d.ncon]:
        if c.dist >= 0.0:
            continue
        pair = frozenset((groups.get(int(c.geom1), "other"), groups.get(int(c.geom2), "other")))
        if allowed and pair in allowed:
            continue
        out.append(f"{geom_label(m, c.geom1)} / {geom_label(m, c.geom2)} ({c.dist * 1e3:.2f} mm)")
    return out


def _set_object(env: TaskEnv, pose: Frame) -> None:
    a = env.ids.object_qpos
    env.data.qpos[a : a + 3] = pose.b
    env.data.qpos[a + 3 : a + 7] = pose.quat_wxyz


def check_situation(situation: Situation, spec: TaskSpec | None = None) -> None:
    """Raise :class:`SituationError` unless ``situation`` passes every check (module docstring).

    ``spec``: the task to check against, default the registered one (``envs.target_motion``
    passes one with wider ranges for a moving target's second pose).
    """
    spec = get_task(situation.task) if spec is None else spec
    env = TaskEnv(spec, situation)  # checks the ranges and left_q
    rest_contacts = collisions(env, {frozenset(("object", "source"))})
    if rest_contacts:
        raise SituationError(f"{spec.name}: collision at rest: {'; '.join(rest_contacts)}.")
    reach = right_reach(env)
    for name, result in reach.items():
        if not result.converged:
            raise SituationError(
                f"{spec.name}: the right arm cannot reach the {name} pose with "
                f"{REACH_MARGIN * 1e2:g} cm to spare: IK error "
                f"{result.position_error * 1e3:.1f} mm / {result.orientation_error:.3f} rad."
            )
    r = env.ids.right
    env.data.qpos[r.qpos] = reach["grasp"].q
    mujoco.mj_forward(env.model, env.data)
    grasp_contacts = collisions(env, {frozenset(("object", "source"))})
    if grasp_contacts:
        raise SituationError(
            f"{spec.name}: collision with the right arm at the grasp pose: {'; '.join(grasp_contacts)}."
        )
    check_obstacle_clearance(env, "grasp")
    place = env.place_frame()
    grasp = env.grasp_frame()
    obj_rest = env.frames[0].compose(spec.object_in_container())
    # The object follows the hand rigidly from the grasp to the place pose.
    obj_placed = place.compose(obj_rest.relative_to(grasp))
    env.data.qpos[r.qpos] = reach["place"].q
    env.data.qpos[r.finger_qpos] = spec.config.object_width / 2
    _set_object(env, obj_placed)
    mujoco.mj_forward(env.model, env.data)
    allowed = {frozenset(("object", "target")), frozenset(("object", "right_fingers"))}
    place_contacts = collisions(env, allowed)
    if place_contacts:
        raise SituationError(
            f"{spec.name}: collision at the place pose: {'; '.join(place_contacts)}."
        )
    check_obstacle_clearance(env, "place")
    if len(env.ids.obstacle_geoms):
        # And after the trial's retreat from the place pose (along the tool's -z axis).
        back = Frame(place.A, place.b - TrialConfig().retreat_distance * place.A[:, 2])
        retreat = shared_ik().solve(
            world_to_base(back, scene.RIGHT_BASE_POS), reach["place"].q, scene.HOME_Q
        )
        env.data.qpos[r.qpos] = retreat.q
        mujoco.mj_forward(env.model, env.data)
        check_obstacle_clearance(env, "retreat")
    env.reset()


def make_situation(
    task: str,
    source_xy_yaw: Iterable[float],
    target_position: Iterable[float],
    target_tilt: float,
    target_yaw: float,
    obstacle: Iterable[float] | None = None,
) -> Situation:
    """A checked situation; ``left_q`` is solved with mink. Raises :class:`SituationError`.

    ``obstacle``: (x, y, z, yaw) of the obstacle, for a task with one (``Situation.obstacle``).
    """
    spec = get_task(task)
    situation = Situation(  # Situation checks the lengths
        task,
        cast("tuple[float, float, float]", tuple(source_xy_yaw)),
        cast("tuple[float, float, float]", tuple(target_position)),
        target_tilt,
        target_yaw,
        tuple(scene.HOME_Q),
        obstacle=None
        if obstacle is None
        else cast("tuple[float, float, float, float]", tuple(obstacle)),
    )
    check_ranges(spec, situation)  # before the left arm's IK: the cheap rejections first
    left_q = solve_left_q(task, target_position, target_tilt, target_yaw)
    situation = dataclasses.replace(situation, left_q=tuple(left_q))
    check_situation(situation)
    return situation


def sample_situations(task: str, n: int, rng: np.random.Generator) -> list[Situation]:
    """``n`` valid situations of ``task`` drawn uniformly in its ranges (rejection sampling).

    Raises:
        SituationError: fewer than ``n`` valid draws in ``n * MAX_ATTEMPTS_PER_SITUATION``.
    """
    spec = get_task(task)
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}.")
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}.")
    r = spec.ranges
    out: list[Situation] = []
    attempts = 0
    while len(out) < n:
        if attempts >= max(1, n) * MAX_ATTEMPTS_PER_SITUATION:
            raise SituationError(
                f"{task}: only {len(out)} of {n} valid situations in {attempts} draws; "
                "the ranges are mostly unreachable."
            )
        attempts += 1
        source = (r.source_x.sample(rng), r.source_y.sample(rng), r.source_yaw.sample(rng))
        target = (r.target_x.sample(rng), r.target_y.sample(rng), r.target_z.sample(rng))
        tilt, yaw = r.target_tilt.sample(rng), r.target_yaw.sample(rng)
        obstacle = None
        if hasattr(spec.module, "sample_obstacle"):  # a task with an obstacle: drawn last
            frames = (
                source_frame(*source, scene.TABLE_TOP_Z + spec.config.opening_height),
                target_frame(target, tilt, yaw),
            )
            obstacle = spec.module.sample_obstacle(spec.config, rng, *frames)
        try:
            out.append(make_situation(task, source, target, tilt, yaw, obstacle))
        except SituationError:
            continue
    return out


def frame2_in_frame1(task: str, situation: Situation) -> NDArray[np.float64]:
    """(3,) origin of frame 2 (target) in frame 1 (source) of ``situation``, m."""
    source, target = situation_frames(get_task(task), situation)
    return np.asarray(source.to_local(target.b[None])[0])


def sample_training_pair(
    task: str,
    rng: np.random.Generator,
    distance: tuple[float, float] = TRAIN_PAIR_DISTANCE,
    max_draws: int = MAX_ATTEMPTS_PER_SITUATION,
) -> list[Situation]:
    """Two valid situations whose frame-2 origins, seen from frame 1, lie ``distance`` apart.

    The first is drawn as by :func:`sample_situations`; then draws go on until one lands in the
    distance range from it (the paper's two training demos differ like two demonstrations by
    one person, not like two random situations). If none of ``max_draws`` valid draws does, the
    first pair of those draws (the first excepted) in the range, in the order drawn.

    Raises:
        SituationError: no such pair within ``max_draws`` valid draws.
    """
    first = sample_situations(task, 1, rng)[0]
    anchor = frame2_in_frame1(task, first)
    lo, hi = distance
    drawn = [first]
    for _ in range(max_draws):
        candidate = sample_situations(task, 1, rng)[0]
        if lo <= float(np.linalg.norm(frame2_in_frame1(task, candidate) - anchor)) <= hi:
            return [first, candidate]
        drawn.append(candidate)
    # The first had no partner (it lies at the edge of the ranges): the first pair among the
    # draws, in the order drawn (no further draws; the sets found by the rule above stay).
    relative = [frame2_in_frame1(task, s) for s in drawn]
    for j in range(1, len(drawn)):
        for k in range(j + 1, len(drawn)):
            if lo <= float(np.linalg.norm(relative[k] - relative[j])) <= hi:
                return [drawn[j], drawn[k]]
    raise SituationError(
        f"{task}: no second training situation {lo}-{hi} m from the first (nor any pair) in "
        f"{max_draws} valid draws."
    )


def sampled_rng(task: str, seed: int) -> np.random.Generator:
    """The stream from which ``N situations sampled from seed`` are drawn (``fwmg evaluate
    --situations N --seed seed``): ``spawn_key(seed, task, "situations")``."""
    return np.random.default_rng(spawn_key(seed, task, "situations"))


def generate_situation_sets(
    tasks: Iterable[str] | None = None, names: Iterable[str] | None = None
) -> list[Path]:
    """Sample the fixed sets ``names`` (default all: :data:`SITUATION_SETS`, then
    :data:`SAMPLED_SETS`) from their seeds and write them atomically as JSON; returns paths.
    ``train`` is :func:`sample_training_pair`."""
    paths = []
    for task in tasks or task_names():
        for name in names or (*SITUATION_SETS, *SAMPLED_SETS):
            if name in SAMPLED_SETS:
                size, base = SAMPLED_SETS[name]
                seed, rng = [base], sampled_rng(task, base)
            else:
                size, seed = SITUATION_SETS[name][0], set_seed(task, name)
                rng = np.random.default_rng(seed)
            if name == "train":
                situations = sample_training_pair(task, rng)
            else:
                situations = sample_situations(task, size, rng)
            path = set_path(task, name)
            write_situation_file(path, task, name, seed, situations)
            paths.append(path)
    return paths
