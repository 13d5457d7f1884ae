"""The one plan check: the look before moving that the expert and every method's plan get.

:func:`check_plan` runs the trial's own schedule (``envs.sim.trial.schedule_plan``: the plan, then
the trial's retreat when its ``TrialConfig`` has one) through the trial's own differential IK
(``envs.sim.episode.Episode``'s, open loop on ``q_d``), with no physics, and tests the clearance of
the desired configurations along the whole schedule, the withdrawal or retreat included:
the right arm against its own links, the left arm, the source, the target and the obstacle (in
a task with one), and the carried object against the left arm and the obstacle. Its IK tolerance (:data:`PLAN_IK_TOLERANCE`) is the trial's own
reach rule. ``envs.expert.run`` uses it to choose a grasp side, the plan
rules (``experiments.plan_rules``) to choose among a method's candidate plans.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs.sim.contacts import geom_label
from envs.sim.episode import Episode
from envs.sim.ik_replay import IKRecorder, ik_key
from envs.sim.plan import Plan, min_jerk
from envs.sim.reach_monitor import ReachMonitor
from envs.sim.trial import TrialConfig, pose_changes, schedule_plan, trial_control
from fwmg.frames import Frame
from fwmg.quaternion import wxyz_from_matrices

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds, TaskEnv


@dataclass(frozen=True)
class PlanCheck:
    """What :func:`check_plan` found.

    Attributes:
        ik_error: largest IK error up to where the check stopped (m, see :func:`check_plan`).
        collision: the first near-collision, or None.
        progress: fraction of the schedule checked before the first problem (1.0 if none).
    """

    ik_error: float
    collision: str | None
    progress: float

    @property
    def ok(self) -> bool:
        return self.progress >= 1.0


PLAN_IK_TOLERANCE: float | None = None
"""The IK tolerance of the plan rules' check, the expert's and every method's: None, the
trial's own reach rule (``envs.sim.reach_monitor.ReachMonitor`` with the trial's control settings:
the IK error above 5 cm or 0.5 rad for longer than 0.5 s), so that the check predicts the
trial's ``ik_failed`` exactly. When the expert records the protocol's demos it holds itself
to a stricter standard of its own (``ExpertConfig.ik_tolerance``, 8 mm), so its recorded plans
pass this check too."""

ORIENTATION_WEIGHT = 0.1
"""Metres of IK error per radian in :func:`check_plan` (0.01 rad counts as 1 mm)."""

CLEARANCE_MARGIN = 0.004
"""Distance (m) under which :func:`check_plan` counts a robot-container pair as colliding."""

CHECK_EVERY = 5
"""Control ticks between two collision checks of :func:`check_plan`."""

CHECK_BLOCK = 100
"""Control ticks whose IK :func:`check_plan` runs before their collision checks (the same
verdict as tick by tick; at most this many ticks of IK past a collision are wasted)."""

CLOSE_LINKS = 2
"""Links at most this many joints apart along the arm (the wrist's, which a margin would flag
at rest) count as touching only on overlap in :func:`check_plan`'s self-clearance rule."""


def _link_depths(model: mujoco.MjModel, geoms: NDArray[np.intp]) -> dict[int, int]:
    """{geom: depth of its body in the kinematic tree} for ``geoms`` (one serial arm, so the
    depth difference of two links is the number of joints between them)."""
    depths = {}
    for g in geoms.tolist():
        body, depth = int(model.geom_bodyid[g]), 0
        while body:
            body, depth = int(model.body_parentid[body]), depth + 1
        depths[int(g)] = depth
    return depths


def gripper_events(plan: Plan, trial: TrialConfig) -> tuple[float, float] | None:
    """Times (s) of the timed plan's first close command and of the first open command after
    it, or None when the plan never closes the gripper (the end counts as the opening when it
    never opens)."""
    timed = plan.timed(trial.timing)
    closed = np.flatnonzero(timed.gripper == 1.0)
    if closed.size == 0:
        return None
    after = np.flatnonzero(timed.gripper[closed[0] :] == 0.0)
    t_open = timed.duration if after.size == 0 else float(timed.time[closed[0] + after[0]])
    return float(timed.time[closed[0]]), t_open


def commanded_grasp(plan: Plan, trial: TrialConfig) -> tuple[Frame, tuple[float, float]] | None:
    """The commanded TCP pose (world) at the plan's close command and its gripper events
    (:func:`gripper_events`); None when the plan never closes the gripper."""
    events = gripper_events(plan, trial)
    if events is None:
        return None
    p, q, _ = plan.timed(trial.timing).sample([events[0]])
    return Frame.from_pose(p[0], q[0]), events


def check_plan(
    env: TaskEnv,
    plan: Plan,
    ik_tolerance: float | None = PLAN_IK_TOLERANCE,
    trial: TrialConfig | None = None,
    grasp: tuple[Frame, tuple[float, float]] | None = None,
) -> PlanCheck:
    """Check ``plan`` kinematically, as the trial's controller would follow it.

    Args:
        env: the trial's scene, freshly built or reset (its state is the start).
        plan: the plan the trial would execute.
        ik_tolerance: the largest acceptable IK error, ``position + ORIENTATION_WEIGHT *
            angle`` (m; ``inf`` if the QP fails); None: the trial's own reach rule
            (:data:`PLAN_IK_TOLERANCE`).
        trial: the trial's settings (``TrialConfig()`` by default): its schedule is checked,
            the trial's retreat after the release included when it has one.
        grasp: the TCP pose at which the object is taken and the (close, open) times between
            which it is carried; None: the commanded pose at the plan's close command
            (:func:`commanded_grasp`).

    The right arm's own links: overlap counts; so does coming within ``CLEARANCE_MARGIN`` for
    links more than :data:`CLOSE_LINKS` joints apart, in a task whose spec asks for it
    (``envs.registry.TaskSpec.self_clearance``: the IK may pin a joint at its limit with the
    links just touching, and the arm, lagging the IK, then hits itself).

    IK: the trial's own differential IK, from the arm's current configuration. Collisions:
    every ``CHECK_EVERY`` ticks, the scene at ``q_d`` with the object carried rigidly between
    the close and the open command, on a copy of the model whose robot and object geoms have
    a margin of ``CLEARANCE_MARGIN``: the right arm against the source, the target, the left
    arm and the obstacle (in a task with one), the object against the left arm and the
    obstacle, and the right arm against itself (overlap only). (The object against the containers is left to the plan's geometry: it is inside
    them on purpose.) The check stops at the first IK error above ``ik_tolerance`` or the
    first near-collision (or, with ``ik_tolerance`` None, where the trial would report
    ``ik_failed``). ``ik_error`` is the largest ``position + ORIENTATION_WEIGHT * angle`` seen.
    """
    trial = TrialConfig() if trial is None else trial
    episode = Episode(env.task.name, env, trial, trial_control(trial, env.config), capacity=0)
    ik, dt = episode.ik, episode.dt
    schedule = schedule_plan(plan.timed(trial.timing), dt, trial)
    n_plan = schedule.n_plan
    n_ret = len(schedule) - n_plan - math.ceil(trial.settle_s / dt)
    t_plan = np.arange(n_plan) * dt
    t = np.concatenate([t_plan, t_plan[-1] + dt * np.arange(1, n_ret + 1)])
    P, Q = schedule.target_pos[:n_plan], schedule.target_quat[:n_plan]
    if n_ret:
        P, Q = _with_retreat(P, Q, n_ret, trial.retreat_distance)
    grasp = commanded_grasp(plan, trial) if grasp is None else grasp

    ids = env.ids
    model, data = clearance_model(env)
    mujoco.mj_forward(model, data)
    tcp_site = ids.right.tcp_site
    rules = _ClearanceRules(model, ids, env.task.self_clearance)
    a = ids.object_qpos
    rest = Frame.from_pose(data.qpos[a : a + 3], data.qpos[a + 3 : a + 7])
    # The object in the TCP frame at the grasp (it is carried rigidly from there).
    object_in_tcp = None if grasp is None else rest.relative_to(grasp[0])
    t_close, t_open = (math.inf, math.inf) if grasp is None else grasp[1]
    worst = 0.0
    monitor = None if ik_tolerance is not None else ReachMonitor(episode.control)
    changed = pose_changes(P, Q).tolist()
    carried = _Carried(model, data, tcp_site, object_in_tcp)
    n = len(t)
    # The plan's ticks, kept for the trial that follows this plan (``envs.sim.ik_replay``).
    recorder = IKRecorder(ik, n_plan)
    key = ik_key(ik, dt, P[:n_plan], Q[:n_plan])
    try:
        # The IK a block of ticks ahead, then the block's collision checks in order: the first
        # problem of either kind is the same as tick by tick (a tick's IK comes before its
        # collision check), and the carried object's poses are converted to quaternions at once.
        for k0 in range(0, n, CHECK_BLOCK):
            ik_failure: PlanCheck | None = None
            points: list[tuple[int, NDArray[np.float64], float]] = []  # (tick, q_d, worst)
            for k in range(k0, min(n, k0 + CHECK_BLOCK)):
                try:
                    e_pos, e_rot = ik.step(P[k], Q[k], dt, changed[k])
                except mink.NoSolutionFound:
                    ik_failure = PlanCheck(float("inf"), None, k / n)
                    break
                recorder.tick(e_pos, e_rot)
                worst = max(worst, e_pos + ORIENTATION_WEIGHT * e_rot)
                if monitor is None:
                    if worst > ik_tolerance:  # type: ignore[operator]
                        ik_failure = PlanCheck(worst, None, k / n)
                        break
                elif monitor.update(t[k], e_pos, e_rot) is not None:
                    ik_failure = PlanCheck(worst, None, k / n)
                    break
                if k % CHECK_EVERY == 0:
                    points.append((k, ik.q, worst))
            poses = carried.poses(
                ids.right.qpos, [(k, q) for k, q, _ in points if t_close < t[k] < t_open]
            )
            for k, q, worst_k in points:
                data.qpos[ids.right.qpos] = q
                if k in poses:
                    data.qpos[a : a + 7] = poses[k]
                detect_contacts(model, data)
                pair = rules.first_violation(data)
                if pair is not None:
                    x, y = pair
                    where = (
                        f"{geom_label(model, x)} near {geom_label(model, y)} at t = {t[k]:.2f} s"
                    )
                    return PlanCheck(worst_k, where, k / n)
            if ik_failure is not None:
                return ik_failure
        return PlanCheck(worst, None, 1.0)
    finally:
        recorder.record(key)


class _Carried:
    """The carried object's poses (position, wxyz) at given right-arm configurations: the TCP
    composed with the object's pose in the TCP frame at the grasp (``Frame.compose``'s
    products, without re-validating MuJoCo's rotations), the quaternions of a whole block at
    once (``wxyz_from_matrices``: the same as one by one)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        tcp_site: int,
        object_in_tcp: Frame | None,
    ) -> None:
        self.model, self.data = model, data
        self.tcp_pos, self.tcp_mat = (
            data.site_xpos[tcp_site],
            data.site_xmat[tcp_site].reshape(3, 3),
        )
        self.grasp = object_in_tcp

    def poses(
        self, right_qpos: NDArray[np.intp], points: list[tuple[int, NDArray[np.float64]]]
    ) -> dict[int, NDArray[np.float64]]:
        """{tick: (7,) object pose} for the (tick, right-arm q) ``points``."""
        if self.grasp is None or not points:
            return {}
        A, b = self.grasp.A, self.grasp.b
        positions, rotations = [], []
        for _, q in points:
            self.data.qpos[right_qpos] = q
            mujoco.mj_kinematics(self.model, self.data)
            positions.append(self.tcp_mat @ b + self.tcp_pos)
            rotations.append(self.tcp_mat @ A)
        quats = wxyz_from_matrices(np.array(rotations))
        return {
            k: np.concatenate([p, quat])
            for (k, _), p, quat in zip(points, positions, quats, strict=True)
        }


def clearance_model(env: TaskEnv) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A copy of ``env``'s model whose right-arm and object geoms have the margin
    :data:`CLEARANCE_MARGIN`, and its data at ``env``'s configuration (not yet forwarded)."""
    ids = env.ids
    model = copy.deepcopy(env.model)
    model.geom_margin[ids.right.arm_geoms] = CLEARANCE_MARGIN
    model.geom_margin[ids.object_geoms] = CLEARANCE_MARGIN
    data = mujoco.MjData(model)
    data.qpos[:] = env.data.qpos
    return model, data


def detect_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """``data.contact`` at ``data.qpos``: the two stages of ``mj_forward`` that make it (the
    poses, then collision detection), without the dynamics the check does not read."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)


class _ClearanceRules:
    """Which contacts of :func:`check_plan`'s margin model count, as geom lookup tables.

    A contact ``(x, y)`` counts when both are right-arm links that overlap (or, in a task
    with self-clearance, come within the margin while more than :data:`CLOSE_LINKS` joints
    apart: the margin alone would flag the wrist's close links), when ``x`` is a right-arm
    link and ``y`` a container, the left arm or the obstacle, or when ``x`` is the carried
    object and ``y`` the left arm or the obstacle; both orders of a contact are tried.
    """

    def __init__(self, model: mujoco.MjModel, ids: SceneIds, self_clearance: bool) -> None:
        n = model.ngeom
        self.robot = _member(n, ids.right.arm_geoms)
        obj = _member(n, ids.object_geoms)
        obstacle = _member(n, ids.obstacle_geoms)
        containers = _member(n, ids.source_geoms) | _member(n, ids.target_geoms)
        # The target hangs in the left hand: its geoms are containers, not the left arm.
        left = (_member(n, ids.left.arm_geoms) & ~containers) | obstacle
        # counts[x, y]: x a right-arm link and y a container, the left arm or the obstacle,
        # or x the carried object and y the left arm or the obstacle.
        self.counts = np.outer(self.robot, containers | left) | np.outer(obj, left)
        self.depth: NDArray[np.intp] | None = None
        if self_clearance:
            self.depth = np.zeros(n, dtype=np.intp)
            for g, d in _link_depths(model, ids.right.arm_geoms).items():
                self.depth[g] = d

    def first_violation(self, data: mujoco.MjData) -> tuple[int, int] | None:
        """The first counting contact of ``data`` as (x, y) in the order it counts, or None."""
        if data.ncon == 0:
            return None
        geoms = data.contact.geom[: data.ncon]
        g1, g2 = geoms[:, 0], geoms[:, 1]
        own = self.robot[g1] & self.robot[g2]
        apart = data.contact.dist[: data.ncon] >= 0
        if self.depth is None:
            own &= ~apart
        else:
            own &= ~apart | (np.abs(self.depth[g1] - self.depth[g2]) > CLOSE_LINKS)
        forward = own | self.counts[g1, g2]
        hits = np.flatnonzero(forward | self.counts[g2, g1])
        if hits.size == 0:
            return None
        i = int(hits[0])
        a, b = int(g1[i]), int(g2[i])
        return (a, b) if forward[i] else (b, a)


def _member(n: int, geoms: NDArray[np.intp]) -> NDArray[np.bool_]:
    """(n,) True at ``geoms``."""
    out = np.zeros(n, dtype=bool)
    out[geoms] = True
    return out


def _with_retreat(
    P: NDArray[np.float64], Q: NDArray[np.float64], n_ret: int, distance: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The plan's poses and the trial's retreat along the tool's -z axis after them.

    The retreat with scipy's rotation matrix, as the check has always had it (the trial's
    ``mju_quat2Mat`` differs in the last bits): the expert's choices stay bit-identical.
    """
    s_ret = min_jerk(np.arange(1, n_ret + 1) / n_ret)
    tool_z = Rotation.from_quat(Q[-1][[1, 2, 3, 0]]).as_matrix()[:, 2]
    P = np.concatenate([P, P[-1] - distance * s_ret[:, None] * tool_z])
    Q = np.concatenate([Q, np.repeat(Q[-1:], n_ret, axis=0)])
    return P, Q
