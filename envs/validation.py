"""A situation's frames and its cheap checks: numbers in range, ``left_q`` holding the target.

``envs.make`` runs these on every situation; ``envs.check_situation`` adds the right arm's
reachability and the collision checks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from envs.errors import SituationError
from envs.registry import TaskSpec
from envs.sim import scene
from envs.sim.contacts import geom_label
from envs.sim.poses import rot_z, source_frame, target_frame
from envs.sim.reach import shared_ik, world_to_base
from envs.situation import Situation
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.task_env import TaskEnv

LEFT_POSITION_TOLERANCE = 2e-3
"""How far the left TCP at ``left_q`` may be from where it must hold the target, m."""
LEFT_ORIENTATION_TOLERANCE = 2e-2
"""The same for its orientation, rad."""


def situation_frames(task: TaskSpec, situation: Situation) -> tuple[Frame, Frame]:
    """(frame 1, frame 2) of ``situation`` in the world, from its numbers alone."""
    x, y, yaw = situation.source_xy_yaw
    source = source_frame(x, y, yaw, scene.TABLE_TOP_Z + task.config.opening_height)
    target = target_frame(situation.target_position, situation.target_tilt, situation.target_yaw)
    return source, target


def obstacle_frame(situation: Situation) -> Frame | None:
    """Frame 3, the obstacle, in the world from ``situation.obstacle`` (x, y, z, yaw): origin
    at (x, y, z), rotated by yaw about the vertical; None in a situation without one."""
    if situation.obstacle is None:
        return None
    x, y, z, yaw = situation.obstacle
    return Frame(rot_z(yaw), np.array([x, y, z]))


def left_tcp_target(task: TaskSpec, target: Frame) -> Frame:
    """The left TCP pose (world) that holds the target container at frame ``target``."""
    return target.compose(task.left_tcp_in_container())


def _rotation_angle(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(A.T @ B) - 1.0) / 2.0, -1.0, 1.0)))


def check_ranges(task: TaskSpec, s: Situation) -> None:
    """Raise :class:`SituationError` naming every number outside the task's ranges."""
    values = {
        "source_x": s.source_xy_yaw[0],
        "source_y": s.source_xy_yaw[1],
        "source_yaw": s.source_xy_yaw[2],
        "target_x": s.target_position[0],
        "target_y": s.target_position[1],
        "target_z": s.target_position[2],
        "target_tilt": s.target_tilt,
        "target_yaw": s.target_yaw,
    }
    bad = [
        f"{name} = {values[name]:.4g} not in {r}"
        for name, r in task.ranges.named().items()
        if not r.contains(values[name])
    ]
    has_obstacle = hasattr(task.module, "obstacle_geoms")
    if has_obstacle and s.obstacle is None:
        bad.append("obstacle missing (the task has an obstacle)")
    elif not has_obstacle and s.obstacle is not None:
        bad.append("obstacle given (the task has none)")
    elif s.obstacle is not None:
        bad.extend(
            task.module.obstacle_out_of_range(task.config, *situation_frames(task, s), s.obstacle)
        )
    if bad:
        raise SituationError(f"{task.name}: situation outside the task's ranges: {'; '.join(bad)}.")


def check_left_q(task: TaskSpec, s: Situation) -> None:
    """Raise :class:`SituationError` unless ``left_q`` holds the target container at frame 2."""
    ik = shared_ik()
    q = np.asarray(s.left_q)
    lo, hi = ik.model.jnt_range[:7, 0], ik.model.jnt_range[:7, 1]
    if np.any(q < lo - 1e-6) or np.any(q > hi + 1e-6):
        raise SituationError(
            f"{task.name}: left_q {np.round(q, 3).tolist()} is outside the left arm's joint "
            f"ranges (with margin) {np.round(np.column_stack([lo, hi]), 3).tolist()}."
        )
    _, frame2 = situation_frames(task, s)
    goal = world_to_base(left_tcp_target(task, frame2), scene.LEFT_BASE_POS)
    reached = ik.fk(q)
    dp = float(np.linalg.norm(reached.b - goal.b))
    da = _rotation_angle(reached.A, goal.A)
    if dp > LEFT_POSITION_TOLERANCE or da > LEFT_ORIENTATION_TOLERANCE:
        raise SituationError(
            f"{task.name}: left_q does not hold the target at frame 2: the left TCP is "
            f"{dp * 1e3:.1f} mm / {da:.3f} rad off (tolerance {LEFT_POSITION_TOLERANCE * 1e3:g} mm"
            f" / {LEFT_ORIENTATION_TOLERANCE:g} rad); solve it with envs.solve_left_q."
        )


OBSTACLE_CLEARANCE = {"grasp": 0.08, "place": 0.12, "retreat": 0.12}
"""Least distance (m) of the right arm from the obstacle (a task with an obstacle) at its grasp
and place configurations and after the retreat from the place: an arm that rests next to the
bar would brush it on its way; more room where the forearm reaches back over it."""


def check_obstacle_clearance(env: TaskEnv, pose: str) -> None:
    """Raise :class:`SituationError` if the right arm in ``env.data`` (kinematics current) at
    ``pose`` is nearer than its :data:`OBSTACLE_CLEARANCE` to the obstacle."""
    ids = env.ids
    clearance = OBSTACLE_CLEARANCE[pose]
    fromto = np.zeros(6)
    for o in ids.obstacle_geoms.tolist():
        for g in ids.right.arm_geoms.tolist():
            d = mujoco.mj_geomDistance(env.model, env.data, g, o, clearance, fromto)
            if d < clearance:
                raise SituationError(
                    f"{env.task.name}: the right arm at the {pose} pose is {d * 1e3:.0f} mm "
                    f"from the obstacle ({geom_label(env.model, g)}), less than "
                    f"{clearance * 1e3:.0f} mm."
                )
