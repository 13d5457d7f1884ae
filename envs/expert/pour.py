"""The scripted expert of a pouring task: reach, grasp and lift as ``envs.expert.planner.plan_expert``,
then carry the object upright to the target, tilt it there, pour, and turn it upright again.

Nothing is released: the gripper stays closed to the end. The plan, after the lift (world frame):

4. **Carry** along a cubic Bezier curve that leaves along the source axis ``z_s`` and arrives
   from above along the target's ``z_t`` at the pre-pour pose; the orientation turns about the
   vertical only (the object stays upright), to the carry orientation the task gives.
5. **Tilt**: straight to the pouring pose while the orientation slerps to the pouring
   orientation (both from the task, in the target's frame), at ``pour_rate``.
6. **Pour**: hold for ``pour_dwell_s`` (times a random factor).
7. **Upright**: back to the pre-pour pose and the carry orientation, then up along ``z_t`` by
   ``rise`` (the trial then retreats along the tool's -z axis by itself).

Every via-point of 4-7 is set in frame 2 (the task's pouring poses) or along its axis: the two
task frames explain the demo, as for the pick-and-place tasks.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from envs.expert.config import ExpertConfig, PourPoses
from envs.expert.path import Builder, curve, line
from envs.expert.planner import ExpertPlan, plan_expert
from envs.sim.poses import rot_z
from envs.tasks.symmetry import AxialSymmetry
from fwmg.frames import Frame
from fwmg.quaternion import wxyz_from_matrix

Vec = NDArray[np.float64]


PourGeometry = Callable[[Frame, Frame, Frame, np.random.Generator, bool], PourPoses]
"""(source, target, grasp TCP pose, rng, flip) -> the pouring poses (the task's rule, in frame
2; ``flip``: the hand on the other side of the cup over the bowl, the wrist turning the other
way, ``envs.tasks.pouring.upright_cup``)."""

POUR_SIDES = (False, True)
"""The ``flip`` values ``envs.expert.run.run_expert`` tries for each grasp side, in order."""

POUR_TURNS = (0.0, np.pi / 2, -np.pi / 2, np.pi)
"""Turns (rad) of the bowl's frame about its own axis under which ``run_expert`` tries the
pour, in order, each after every grasp side and speed failed under the one before: the pour's
direction is set in the bowl's frame, and the bowl, round, looks the same turned (the task's
``SYMMETRY``); the demos pour the first way wherever it can be done. Each turn is a multiple of
the bowl's symmetry (:func:`pour_turns`)."""


def pour_turns(bowl: AxialSymmetry) -> tuple[float, ...]:
    """The turns of :data:`POUR_TURNS` under which ``bowl`` looks the same (the first, none,
    always)."""
    if bowl.order is None:
        return POUR_TURNS
    step = 2 * np.pi / bowl.order
    return tuple(t for t in POUR_TURNS if abs(t / step - round(t / step)) < 1e-9)


POUR_RATE = 0.8
"""Nominal rotation rate of the tilt and the turn back, rad/s."""
POUR_DWELL_S = 1.6
"""Nominal hold at the pour, s."""
RISE = 0.04
"""Rise along the target axis after turning upright, m."""


def _quat_near(R: Vec, q_ref: Vec) -> Vec:
    q = wxyz_from_matrix(R)
    return q if q @ q_ref >= 0 else -q


def plan_pour(
    start_pose: tuple[Vec, Vec],
    grasp_pose: tuple[Vec, Vec],
    source: Frame,
    target: Frame,
    exit_depth: float,
    config: ExpertConfig,
    rng: np.random.Generator,
    grasp_rotation: float = 0.0,
    max_duration: float | None = None,
    obstacle: Frame | None = None,
    *,
    geometry: PourGeometry,
    flip: bool = False,
    bowl_turn: float = 0.0,
) -> ExpertPlan:
    """Plan a pouring demonstration (module docstring); arguments as
    ``envs.expert.planner.plan_expert``'s, plus the task's ``geometry``, its ``flip`` and the
    turn of the bowl's frame about its axis in which the pour is set (:data:`POUR_TURNS`).

    The reach, grasp and lift are ``plan_expert``'s own knots up to the end of the lift (its
    random draws included); events are (close time, ``inf``: no release).
    """
    base = plan_expert(
        start_pose, grasp_pose, source, target, exit_depth, config, rng, grasp_rotation
    )
    nz = config.noise
    p = base.plan
    assert p.time is not None and p.gripper is not None
    t_close = base.events[0]
    p_lift, p_grasp = base.via_points["lift"], base.via_points["grasp"]
    after = np.flatnonzero(p.time > t_close)
    k = int(after[np.argmin(np.linalg.norm(p.positions[after] - p_lift, axis=1))])
    b = Builder(
        config.dt,
        time=list(p.time[: k + 1]),
        pos=list(p.positions[: k + 1]),
        quat=list(p.orientations[: k + 1]),
        grip=list(p.gripper[: k + 1]),
    )
    q_grasp = base.grasp_quat
    bowl = Frame(target.A @ rot_z(bowl_turn), target.b)
    poses = geometry(source, bowl, Frame.from_pose(p_grasp, q_grasp), rng, flip)
    q_carry = _quat_near(poses.carry, q_grasp)
    q_pour = _quat_near(poses.pour.A, q_carry)
    speed_scale = rng.uniform(*nz.speed_scale)
    speed, rot_rate = config.speed * speed_scale, config.rotation_rate * speed_scale
    z_s, z_t = source.A[:, 2], target.A[:, 2]
    jitter = rng.normal(0.0, nz.via_point_std, 3)
    p_pre = poses.pre_pour.b + jitter
    p_pour = poses.pour.b + jitter
    handle = config.carry_handle * rng.uniform(0.8, 1.3)
    height = rng.uniform(0.0, nz.path_height) * np.array([0.0, 0.0, 1.0])
    carry = np.array([p_lift, p_lift + handle * z_s + height, p_pre + handle * z_t + height, p_pre])
    b.move(curve(carry), q_grasp, q_carry, speed, rot_rate)
    pour_rate = POUR_RATE * speed_scale
    b.move(line(p_pre, p_pour), q_carry, q_pour, speed, pour_rate)
    b.dwell(POUR_DWELL_S * rng.uniform(*nz.dwell_scale), 1.0)
    b.move(line(p_pour, p_pre), q_pour, q_carry, speed, pour_rate)
    p_end = p_pre + RISE * z_t
    b.move(line(p_pre, p_end), q_carry, q_carry, 0.5 * speed, rot_rate)
    via = {
        **{name: base.via_points[name] for name in ("start", "approach", "pregrasp", "grasp")},
        "lift": p_lift,
        "prepour": p_pre,
        "pour": p_pour,
        "end": p_end,
    }
    scale = 1.0 if max_duration is None else min(1.0, max_duration / b.t)
    events = (t_close * scale, float("inf"))
    return ExpertPlan(b.plan(scale), via, q_grasp, q_pour, events, grasp_rotation)
