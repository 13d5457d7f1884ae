"""The expert's look before it moves: a kinematic check of a plan, as the trial would follow it.

:func:`check_plan` runs the trial's own schedule (``envs.sim.trial.schedule_plan``: the plan, then the
trial's retreat) through the trial's own differential IK (``envs.sim.episode.Episode``'s), with no
physics, and adds a clearance check of the robot against the containers and the left arm.
``envs.expert.run.run_expert`` uses it to choose a grasp side.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mink
import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from envs.expert.planner import ExpertPlan
from envs.sim.contacts import geom_label
from envs.sim.episode import Episode
from envs.sim.plan import min_jerk
from envs.sim.trial import TrialConfig, schedule_plan, trial_control
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv


@dataclass(frozen=True)
class PlanCheck:
    """What :func:`check_plan` found.

    Attributes:
        ik_error: largest IK error up to where the check stopped (m, see :func:`check_plan`).
        collision: the first near-collision, or None.
        progress: fraction of the plan's duration checked before the first problem (1.0 if
            none).
    """

    ik_error: float
    collision: str | None
    progress: float

    @property
    def ok(self) -> bool:
        return self.progress >= 1.0


ORIENTATION_WEIGHT = 0.1
"""Metres of IK error per radian in :func:`check_plan` (0.01 rad counts as 1 mm)."""

CLEARANCE_MARGIN = 0.004
"""Distance (m) under which :func:`check_plan` counts a robot-container pair as colliding."""

CHECK_EVERY = 5
"""Control ticks between two collision checks of :func:`check_plan`."""


def check_plan(env: TaskEnv, expert: ExpertPlan, ik_tolerance: float) -> PlanCheck:
    """Check ``expert``'s plan kinematically, as the trial's controller would follow it.

    The schedule is the trial's (``envs.sim.trial.schedule_plan`` with ``TrialConfig()``): the plan,
    then the retreat along the tool's -z axis after the release (not the settling).
    IK: the trial's own differential IK (an ``envs.sim.episode.Episode``'s, open loop on ``q_d``,
    so this predicts the trial's IK exactly), from the arm's current configuration; the error
    is the largest ``position + ORIENTATION_WEIGHT * angle`` (``inf`` if the QP fails).
    Collisions: every ``CHECK_EVERY`` ticks, the scene at ``q_d`` with the object carried
    rigidly between grasp and release, on a copy of the model whose robot geoms have a margin
    of ``CLEARANCE_MARGIN``: the right arm against the source, the target, the left arm and
    the obstacle (in a task with one), the object against the left arm and the obstacle, and
    the right arm against itself (overlap only). (The
    object against the containers is left to the plan's geometry: it is inside them on
    purpose.) The check stops at the first IK error above ``ik_tolerance`` or the first
    near-collision.
    """
    trial = TrialConfig()
    episode = Episode(env.task.name, env, trial, trial_control(trial, env.config), capacity=0)
    ik, dt = episode.ik, episode.dt
    schedule = schedule_plan(expert.plan.timed(trial.timing), dt, trial)
    n_plan = schedule.n_plan
    n_ret = len(schedule) - n_plan - math.ceil(trial.settle_s / dt)
    t_plan = np.arange(n_plan) * dt
    t = np.concatenate([t_plan, t_plan[-1] + dt * np.arange(1, n_ret + 1)])
    P, Q = schedule.target_pos[:n_plan], schedule.target_quat[:n_plan]
    # The retreat with scipy's rotation matrix, as the check has always had it (the trial's
    # ``mju_quat2Mat`` differs in the last bits): the expert's choices stay bit-identical.
    s_ret = min_jerk(np.arange(1, n_ret + 1) / n_ret)
    tool_z = Rotation.from_quat(Q[-1][[1, 2, 3, 0]]).as_matrix()[:, 2]
    P = np.concatenate([P, P[-1] - trial.retreat_distance * s_ret[:, None] * tool_z])
    Q = np.concatenate([Q, np.repeat(Q[-1:], n_ret, axis=0)])

    ids = env.ids
    model = copy.deepcopy(env.model)
    model.geom_margin[ids.right.arm_geoms] = CLEARANCE_MARGIN
    model.geom_margin[ids.object_geoms] = CLEARANCE_MARGIN
    data = mujoco.MjData(model)
    data.qpos[:] = env.data.qpos
    mujoco.mj_forward(model, data)
    tcp_site = ids.right.tcp_site
    robot = set(ids.right.arm_geoms.tolist())
    obj = set(ids.object_geoms.tolist())
    others = set(ids.source_geoms.tolist()) | set(ids.target_geoms.tolist())
    left = set(ids.left.arm_geoms.tolist()) - others  # the target hangs in the left hand
    obstacle = set(ids.obstacle_geoms.tolist())
    others |= obstacle
    left |= obstacle  # the object must keep clear of the obstacle too
    # The object in the TCP frame at the grasp (it is carried rigidly from there).
    grasp = Frame.from_pose(expert.via_points["grasp"], expert.grasp_quat)
    a = ids.object_qpos
    rest = Frame.from_pose(data.qpos[a : a + 3], data.qpos[a + 3 : a + 7])
    object_in_tcp = rest.relative_to(grasp)
    t_close, t_open = expert.events
    worst = 0.0
    for k, (p, q) in enumerate(zip(P, Q, strict=True)):
        try:
            e_pos, e_rot = ik.step(p, q, dt)
        except mink.NoSolutionFound:
            return PlanCheck(float("inf"), None, k / len(t))
        worst = max(worst, e_pos + ORIENTATION_WEIGHT * e_rot)
        if worst > ik_tolerance:
            return PlanCheck(worst, None, k / len(t))
        if k % CHECK_EVERY:
            continue
        data.qpos[ids.right.qpos] = ik.q
        if t_close < t[k] < t_open:
            mujoco.mj_kinematics(model, data)
            tcp = Frame(data.site_xmat[tcp_site].reshape(3, 3), data.site_xpos[tcp_site])
            carried = tcp.compose(object_in_tcp)
            data.qpos[a : a + 3] = carried.b
            data.qpos[a + 3 : a + 7] = carried.quat_wxyz
        mujoco.mj_forward(model, data)
        for c in data.contact[: data.ncon]:
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            # Own links: only a real overlap (the margin would flag the wrist's close links).
            own = g1 in robot and g2 in robot and c.dist < 0
            for x, y in ((g1, g2), (g2, g1)):
                if own or (x in robot and (y in others or y in left)) or (x in obj and y in left):
                    where = (
                        f"{geom_label(model, x)} near {geom_label(model, y)} at t = {t[k]:.2f} s"
                    )
                    return PlanCheck(worst, where, k / len(t))
    return PlanCheck(worst, None, 1.0)
