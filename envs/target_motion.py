"""A moving target: the left arm carries the target container to a second pose during the transport.

The scenario ``moving`` (``fwmg evaluate --scenario moving``). A :class:`TargetMotion` is part of
its situation (``Situation.motion``): once the right hand holds the object (the trial's grasp
event, ``ContactHistory.grasp_time``), and ``delay_s`` later, the left arm moves the container,
under its own joint impedance (``envs.sim.episode``), from ``Situation.left_q`` to ``motion.left_q``
along a minimum-jerk path in joint space lasting ``duration_s``. The container ends at the second
pose (``target_position``, ``target_tilt``, ``target_yaw``), which ``motion.left_q`` holds. The
success rules do not change: contacts with the moving container count as with a still one.

A motion is valid (:func:`check_motion`) when

1. the second pose is at most :data:`MAX_SHIFT_M` and :data:`MAX_TURN_RAD` from the first (frame 2
   origins and rotations), ``delay_s`` lies in :data:`DELAY_S` and ``duration_s`` in
   :data:`DURATION_S` (the motion then ends within 6 s of the grasp, during a transport of about
   9 s);
2. the situation with the second pose in place of the first passes every static check
   (``envs.check_situation``: in the ranges, held by the left arm, the right arm reaches the grasp
   and the place pose with room to spare, nothing collides at rest or at the place pose);
3. the container never sweeps through the right arm's workspace at that moment: at
   :data:`PATH_CHECKS` instants of the motion, the left arm at its commanded configuration, the
   right arm at its nominal configuration at that instant of a :data:`NOMINAL_TRANSPORT_S`
   transport (joint-space interpolation from its grasp to its place configuration, the object in
   the hand) and everything else have no penetrating contact with the left arm or the
   container, and the container's frame-2 origin stays within :data:`MAX_PATH_DEVIATION_M` of
   the straight line between its two poses (``motion.left_q`` is solved from ``left_q``, the
   nearby solution, so the joint-space path does not swing the container around).

:func:`sample_motion` draws a valid motion for a situation: the shift uniform in the ball of
radius :data:`MAX_SHIFT_M`, tilt and yaw changes uniform within :data:`MAX_TURN_RAD` (turns over
the bound rejected), delay and duration uniform in their ranges; deterministic given the
Generator.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.errors import SituationError
from envs.registry import TaskSpec, get_task
from envs.sampling import check_situation, right_reach
from envs.sim import scene
from envs.sim.contacts import geom_label
from envs.sim.poses import target_frame
from envs.sim.reach import shared_ik, world_to_base
from envs.sim.task_config import Range
from envs.sim.task_env import TaskEnv
from envs.situation import Situation, TargetMotion
from envs.validation import left_tcp_target, situation_frames
from fwmg.frames import Frame

MAX_SHIFT_M = 0.15
"""Largest distance between the container's first and second frame-2 origins, m."""
MAX_TURN_RAD = math.radians(20.0)
"""Largest rotation between the container's first and second frame-2 orientations, rad."""
DELAY_S = (1.0, 3.0)
"""Range of the start of the motion after the grasp, s."""
DURATION_S = (1.0, 3.0)
"""Range of the duration of the motion, s."""
NOMINAL_TRANSPORT_S = 8.0
"""Duration of the right arm's nominal transport in the sweep check, s (the protocol's plans
take about 9 s from the grasp to the release, dwells included)."""
PATH_CHECKS = 9
"""Instants of the motion (both ends included) at which the sweep check looks for contacts."""
MAX_PATH_DEVIATION_M = 0.02
"""Largest distance of the container's frame-2 origin from the straight line between its two
poses during the motion, m (the joint-space path is not straight)."""
MAX_DRAWS = 200
"""Draws :func:`sample_motion` makes before it gives up on a situation."""


def second_situation(situation: Situation) -> Situation:
    """``situation`` with its motion's second pose in place of the first (no motion)."""
    motion = situation.motion
    if motion is None:
        raise SituationError("The situation has no target motion.")
    return replace(
        situation,
        target_position=motion.target_position,
        target_tilt=motion.target_tilt,
        target_yaw=motion.target_yaw,
        left_q=motion.left_q,
        motion=None,
    )


def pose_change(situation: Situation) -> tuple[float, float]:
    """(shift in m, turn in rad) of frame 2 between the first and the second pose."""

    spec = get_task(situation.task)
    _, first = situation_frames(spec, replace(situation, motion=None))
    _, second = situation_frames(spec, second_situation(situation))
    R = first.A.T @ second.A
    turn = math.acos(min(1.0, max(-1.0, (float(np.trace(R)) - 1.0) / 2.0)))
    return float(np.linalg.norm(second.b - first.b)), turn


def _sweep_contacts(situation: Situation) -> list[str]:
    """Penetrating contacts of the moving container or the left arm at the sweep check's
    instants (module docstring, rule 3)."""
    import mujoco

    motion = situation.motion
    assert motion is not None
    spec = get_task(situation.task)
    static = replace(situation, motion=None)
    env = TaskEnv(spec, static)
    m, d, ids = env.model, env.data, env.ids
    reach = right_reach(env)
    q_grasp, q_place = reach["grasp"].q, reach["place"].q
    obj_in_tcp = (
        env.grasp_frame().inverse().compose(env.frames[0].compose(spec.object_in_container()))
    )
    moving = {int(g) for g in (*ids.target_geoms, *ids.left.arm_geoms)}
    q0 = np.asarray(static.left_q)
    found: list[str] = []
    _, first = situation_frames(spec, static)
    _, second = situation_frames(spec, second_situation(situation))
    chord = second.b - first.b
    for i in range(PATH_CHECKS):
        s = i / (PATH_CHECKS - 1)
        since_grasp = motion.delay_s + s * motion.duration_s
        tau = min(since_grasp / NOMINAL_TRANSPORT_S, 1.0)
        d.qpos[ids.left.qpos] = motion.left_command(q0, since_grasp)[0]
        d.qpos[ids.right.qpos] = (1.0 - tau) * q_grasp + tau * q_place
        d.qpos[ids.right.finger_qpos] = spec.config.object_width / 2
        mujoco.mj_forward(m, d)
        origin = d.site_xpos[ids.target_site]
        along = float(np.clip((origin - first.b) @ chord / max(chord @ chord, 1e-12), 0.0, 1.0))
        off = float(np.linalg.norm(origin - (first.b + along * chord)))
        if off > MAX_PATH_DEVIATION_M:
            found.append(
                f"at s = {s:.2f}: the container is {off * 1e2:.1f} cm off the straight path "
                f"(at most {MAX_PATH_DEVIATION_M * 1e2:g} cm)"
            )
        obj = Frame.from_pose(*env.tcp_pose()).compose(obj_in_tcp)
        a = ids.object_qpos
        d.qpos[a : a + 3] = obj.b
        d.qpos[a + 3 : a + 7] = obj.quat_wxyz
        mujoco.mj_forward(m, d)
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if c.dist < 0.0 and (g1 in moving or g2 in moving):
                found.append(
                    f"at s = {s:.2f}: {geom_label(m, g1)} / {geom_label(m, g2)} "
                    f"({c.dist * 1e3:.1f} mm)"
                )
    return found


def moving_spec(task: str) -> TaskSpec:
    """``task``'s spec with its target ranges widened by :data:`MAX_SHIFT_M` (position) and
    :data:`MAX_TURN_RAD` (tilt, yaw): where a second pose may lie; the arms' reach decides."""

    spec = get_task(task)
    r = spec.ranges

    def wider(rng: Range, by: float) -> Range:
        return Range(rng.low - by, rng.high + by)

    ranges = replace(
        r,
        target_x=wider(r.target_x, MAX_SHIFT_M),
        target_y=wider(r.target_y, MAX_SHIFT_M),
        target_z=wider(r.target_z, MAX_SHIFT_M),
        target_tilt=wider(r.target_tilt, MAX_TURN_RAD),
        target_yaw=wider(r.target_yaw, MAX_TURN_RAD),
    )
    config: Any = spec.config  # a task config dataclass (``AnyTaskConfig`` is its protocol)
    return replace(spec, config=replace(config, ranges=ranges))


def check_motion(situation: Situation) -> None:
    """Raise :class:`SituationError` unless the situation's motion is valid (module docstring)."""

    motion = situation.motion
    if motion is None:
        raise SituationError("The situation has no target motion.")
    shift, turn = pose_change(situation)
    problems = []
    if shift > MAX_SHIFT_M + 1e-9:
        problems.append(f"shift {shift:.3f} m > {MAX_SHIFT_M} m")
    if turn > MAX_TURN_RAD + 1e-9:
        problems.append(f"turn {math.degrees(turn):.1f} deg > {math.degrees(MAX_TURN_RAD):.0f} deg")
    if not DELAY_S[0] <= motion.delay_s <= DELAY_S[1]:
        problems.append(f"delay {motion.delay_s:.2f} s not in {list(DELAY_S)}")
    if not DURATION_S[0] <= motion.duration_s <= DURATION_S[1]:
        problems.append(f"duration {motion.duration_s:.2f} s not in {list(DURATION_S)}")
    if problems:
        raise SituationError(f"{situation.task}: invalid target motion: {'; '.join(problems)}.")
    try:
        check_situation(second_situation(situation), moving_spec(situation.task))
    except SituationError as exc:
        raise SituationError(f"{situation.task}: the motion's second pose: {exc}") from None
    sweep = _sweep_contacts(situation)
    if sweep:
        raise SituationError(
            f"{situation.task}: the target motion sweeps into the scene: {'; '.join(sweep[:3])}."
        )


def solve_left_q_near(
    situation: Situation, position: NDArray[np.float64], tilt: float, yaw: float
) -> NDArray[np.float64]:
    """The left arm configuration (7,) holding the target at the second pose, solved from the
    situation's ``left_q`` with the posture pulled towards it: the nearby solution, so that the
    joint-space path between the two stays close to the straight one.

    Raises:
        SituationError: the IK does not converge there.
    """

    spec = get_task(situation.task)
    frame2 = target_frame(position, tilt, yaw)
    goal = world_to_base(left_tcp_target(spec, frame2), scene.LEFT_BASE_POS)
    q0 = np.asarray(situation.left_q)
    result = shared_ik().solve(goal, q0, posture=q0)
    if not result.converged:
        raise SituationError(
            f"{situation.task}: the left arm cannot move the target to "
            f"{np.round(frame2.b, 3).tolist()} from its first configuration: IK error "
            f"{result.position_error * 1e3:.1f} mm / {result.orientation_error:.3f} rad."
        )
    return result.q


def sample_motion(situation: Situation, rng: np.random.Generator) -> Situation:
    """``situation`` with a valid target motion drawn from ``rng`` (module docstring).

    Raises:
        SituationError: no valid motion in :data:`MAX_DRAWS` draws.
    """
    static = replace(situation, motion=None)
    for _ in range(MAX_DRAWS):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        shift = MAX_SHIFT_M * rng.uniform() ** (1.0 / 3.0)
        position = np.asarray(static.target_position) + shift * direction
        tilt = static.target_tilt + rng.uniform(-MAX_TURN_RAD, MAX_TURN_RAD)
        yaw = static.target_yaw + rng.uniform(-MAX_TURN_RAD, MAX_TURN_RAD)
        delay = rng.uniform(*DELAY_S)
        duration = rng.uniform(*DURATION_S)
        try:
            left_q = solve_left_q_near(static, position, tilt, yaw)
            moving = replace(
                static,
                motion=TargetMotion(tuple(position), tilt, yaw, tuple(left_q), delay, duration),
            )
            check_motion(moving)
        except SituationError:
            continue
        return moving
    raise SituationError(
        f"{situation.task}: no valid target motion in {MAX_DRAWS} draws for the situation with "
        f"frame 2 at {list(np.round(static.target_position, 3))}."
    )
