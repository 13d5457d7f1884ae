"""A scripted expert that demonstrates both tasks like a person would, from the task frames.

It plans independently of ``fwmg``'s learning (no frame-weighted transformation, no learned
weights), so that the benchmark is not circular. The plan, in the world frame:

1. **Approach.** From the start pose, a cubic Bezier curve that comes down onto an approach
   point behind the pre-grasp pose (the grasp pose backed off along the tool's -z axis by
   ``approach_distance``); the orientation slerps from the start to the grasp orientation.
   Then straight in along the tool axis to the pre-grasp pose and, slower, to the grasp pose
   (``env.grasp_pose()``, shifted along the object axis by ``grasp_offset``).
2. **Grasp.** The gripper closes; the hand dwells ``grasp_dwell_s``.
3. **Lift** along the source container's axis ``z_s`` (frame 1's z) until the object's lowest
   point is ``clearance`` (plus a random extra) beyond the container's opening: the lift is
   ``exit_depth + clearance``, ``exit_depth`` the depth of the object's lowest point below the
   opening at rest (from the object's collision geoms, :func:`exit_depth`).
4. **Carry** (over an obstacle, in a task with one: through a point above it in frame 3,
   upright until there, ``_carry_over``) along a cubic Bezier curve that leaves along ``z_s`` and arrives along the target
   container's axis ``z_t`` (frame 2's z) at the pre-placement pose, ``exit_depth +
   clearance`` (plus a random extra) out along ``z_t`` from the placement pose, so the object
   is clear of the target before it goes in. The orientation slerps from the grasp
   orientation to the placement orientation ``R_align R_grasp``, where ``R_align`` is the smallest rotation taking ``z_s``
   onto ``z_t`` (the paper's robot: keep the grasp, align the object with the target).
5. **Place** straight along ``-z_t`` to the placement pose: the grasp pose carried rigidly
   from frame 1 to frame 2 by ``R_align``, ``place_height`` above where the object rests in
   the source (the containers are the same shape in both frames), so it settles on release.
6. **Release.** The gripper opens; the hand dwells ``release_dwell_s``, then slides out along
   ``z_t`` by ``withdraw_distance``, clear of the object and of the left hand below it. (The
   trial then retreats along the tool's -z axis by itself.)

Styles (:data:`EXPERT_STYLES`): every via-point above is placed in frame 1 or frame 2 (offsets
along their axes, and frame 1's z is the world's vertical), so the two task frames explain the
demo's shape, as the paper's method assumes. ``direct`` (default) is exactly that.
``base-avoiding`` adds a world-fixed rule: the carry's inner control points are pushed outwards
until the curve's midpoint is at least ``carry_min_radius`` from the right arm's base axis, a
person sweeping the object around the robot's shoulder. That is a natural task with the robot
base as a third frame, which neither two-frame method can see (for later work on K > 2 frames).

Every segment follows a minimum-jerk profile in arc length, with a duration that keeps the
TCP speed below ``speed`` and the rotation rate below ``rotation_rate``; knots every ``dt``.

Human-like variability comes from a seeded ``numpy.random.Generator``: a shift of the grasp
along the object's axis, Gaussian perturbations of every via-point, random lift, pre-place and
path heights, and random speed and dwell times. Each ``ExpertNoise`` field gives a range.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs.expert.config import ExpertConfig
from envs.expert.path import Builder, curve, line
from envs.registry import get_task
from envs.sim.plan import Plan, slerp
from fwmg.frames import Frame
from fwmg.quaternion import rotations_from_wxyz, wxyz_from_matrix

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv

Vec = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ExpertPlan:
    """The expert's plan and the via-points it was built from (world frame, ``wxyz``).

    Attributes:
        plan: The timed plan handed to ``envs.run_trial``.
        via_points: Named TCP positions: start, approach, pregrasp, grasp, lift, preplace,
            place.
        grasp_quat: TCP orientation at the grasp.
        place_quat: TCP orientation at the placement.
        events: Times (s) of the gripper closing and opening.
        grasp_rotation: Rotation (rad) of the grasp about the source axis used.
    """

    plan: Plan
    via_points: dict[str, Vec]
    grasp_quat: Vec
    place_quat: Vec
    events: tuple[float, float]
    grasp_rotation: float = 0.0

    @property
    def duration(self) -> float:
        assert self.plan.time is not None
        return float(self.plan.time[-1])


def _unit(v: Vec) -> Vec:
    return np.asarray(v / np.linalg.norm(v))


def align_rotation(a: Vec, b: Vec) -> Vec:
    """The smallest rotation (3, 3) taking unit direction ``a`` onto unit direction ``b``.

    The same rotation as ``envs.sim.poses.minimal_rotation`` (and defined for opposite
    directions), computed differently: the two differ in the last bits in most cases, and the
    expert's recorded demonstrations depend on these bits through the simulation, so this copy
    stays until a change may move recorded numbers (then use ``minimal_rotation``).
    """
    a, b = _unit(a), _unit(b)
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(np.clip(a @ b, -1.0, 1.0))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        # Opposite directions: half a turn about any axis perpendicular to a.
        perp = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        return np.asarray(Rotation.from_rotvec(np.pi * _unit(perp)).as_matrix())
    return np.asarray(Rotation.from_rotvec(axis / s * np.arctan2(s, c)).as_matrix())


def _outward_bulge(P: Vec, min_radius: float) -> Vec:
    """Offset (3,) for the inner control points of the cubic Bezier ``P`` (4, 3) that puts the
    curve's midpoint at least ``min_radius`` from the right arm's base axis (the world z axis),
    so the carry sweeps around the robot instead of cutting past its shoulder."""
    mid = (P[0] + 3 * P[1] + 3 * P[2] + P[3]) / 8
    radial = np.array([mid[0], mid[1], 0.0])
    r = float(np.linalg.norm(radial))
    if r >= min_radius:
        return np.zeros(3)
    direction = radial / r if r > 1e-9 else np.array([1.0, 0.0, 0.0])
    # Both inner points move by delta: the midpoint moves by 6/8 delta.
    return np.asarray((min_radius - r) / 0.75 * direction)


def plan_expert(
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
) -> ExpertPlan:
    """Plan a whole demonstration (see the module docstring).

    Args:
        start_pose: TCP (position (3,), ``wxyz`` quaternion (4,)) at the start.
        grasp_pose: nominal TCP grasp pose on the object, same convention.
        source: frame 1, the source container; its z axis is the container axis.
        target: frame 2, the target container; its z axis is the container axis.
        exit_depth: depth of the object's lowest point below the container opening (frame
            origin) at rest, m; the object must travel this far along the axis to be clear.
        config: nominal geometry, timing and variability ranges.
        rng: source of the variability.
        grasp_rotation: rotation (rad) of the grasp about the source axis, relative to
            ``grasp_pose`` (the objects are symmetric about it): which side the hand takes.
        max_duration: longest plan, s (a longer one is uniformly sped up); None for no limit.
        obstacle: frame 3 of a task with an obstacle (z up, x along a bar), or None: the carry
            then passes through the over-point ``config.over_height`` (plus a random extra)
            up the obstacle's z axis, crossing along its y axis, with the object kept in its
            grasp orientation until there (module docstring, step 4).

    Returns:
        The timed plan and its via-points.
    """
    nz = config.noise
    p_start, q_start = np.asarray(start_pose[0], float), np.asarray(start_pose[1], float)
    z_s, z_t = source.A[:, 2], target.A[:, 2]
    p_grasp_nominal = np.asarray(grasp_pose[0], float) + config.grasp_offset * z_s
    R_turn = np.asarray(Rotation.from_rotvec(grasp_rotation * z_s).as_matrix())
    R_grasp = R_turn @ rotations_from_wxyz(grasp_pose[1]).as_matrix()
    p_grasp_nominal = source.b + R_turn @ (p_grasp_nominal - source.b)
    q_grasp = wxyz_from_matrix(R_grasp)
    up = np.array([0.0, 0.0, 1.0])

    def jitter() -> Vec:
        return rng.normal(0.0, nz.via_point_std, 3)

    speed_scale = rng.uniform(*nz.speed_scale)
    speed, rot_rate = config.speed * speed_scale, config.rotation_rate * speed_scale
    p_grasp = p_grasp_nominal + rng.uniform(-nz.grasp_shift, nz.grasp_shift) * z_s
    tool_z = R_grasp[:, 2]
    p_pregrasp = p_grasp - config.approach_distance * tool_z + jitter()

    R_align = align_rotation(z_s, z_t)
    q_place = wxyz_from_matrix(R_align @ R_grasp)
    if q_place @ q_grasp < 0:
        q_place = -q_place
    p_place = target.b + R_align @ (p_grasp_nominal - source.b) + config.place_height * z_t
    lift = exit_depth + config.clearance + rng.uniform(0.0, nz.lift_extra)
    p_lift = p_grasp + lift * z_s
    preplace = exit_depth + config.clearance - config.place_height
    p_preplace = p_place + (preplace + rng.uniform(0.0, nz.preplace_extra)) * z_t

    # Come down behind the pre-grasp pose, then in along the tool axis: the hand stays clear
    # of the object (the flower's head) on its way to the grasp.
    p_approach = p_pregrasp - config.approach_distance * rng.uniform(1.0, 1.5) * tool_z + jitter()
    b = Builder(config.dt)
    b.start(p_start, q_start, 0.0)
    b.move(
        curve(
            np.array(
                [
                    p_start,
                    p_start + 0.5 * (p_approach - p_start) + jitter(),
                    p_approach + rng.uniform(0.05, 0.1) * up,
                    p_approach,
                ]
            )
        ),
        q_start,
        q_grasp,
        speed,
        rot_rate,
        rotation_end=0.9,
    )
    b.move(line(p_approach, p_pregrasp), q_grasp, q_grasp, speed, rot_rate)
    b.move(line(p_pregrasp, p_grasp), q_grasp, q_grasp, 0.5 * speed, rot_rate)
    t_close = b.dwell(config.grasp_dwell_s * rng.uniform(*nz.dwell_scale), 1.0)
    b.move(line(p_grasp, p_lift), q_grasp, q_grasp, 0.6 * speed, rot_rate)
    height = rng.uniform(0.0, nz.path_height) * up
    handle = config.carry_handle * rng.uniform(0.8, 1.3)
    carry = np.array(
        [
            p_lift,
            p_lift + handle * z_s + height + jitter(),
            p_preplace + handle * z_t + height + jitter(),
            p_preplace,
        ]
    )
    if config.carry_min_radius is not None:
        carry[1:3] += _outward_bulge(carry, config.carry_min_radius + rng.uniform(0.0, 0.05))
    if obstacle is None:
        b.move(curve(carry), q_grasp, q_place, speed, rot_rate, rotation_end=0.85)
    else:
        p_over = _carry_over(b, obstacle, carry, q_grasp, q_place, config, rng, speed, rot_rate)
    b.move(line(p_preplace, p_place), q_place, q_place, 0.4 * speed, rot_rate)
    t_open = b.dwell(config.release_dwell_s * rng.uniform(*nz.dwell_scale), 0.0)
    if config.withdraw_distance > 0:
        withdraw = config.withdraw_distance * rng.uniform(1.0, 1.3)
        p_end = p_place + withdraw * z_t
        b.move(line(p_place, p_end), q_place, q_place, 0.5 * speed, rot_rate)
    via = {
        "start": p_start,
        "approach": p_approach,
        "pregrasp": p_pregrasp,
        "grasp": p_grasp,
        "lift": p_lift,
        "preplace": p_preplace,
        "place": p_place,
    }
    if obstacle is not None:
        via["over"] = p_over
    # A person in a hurry: a plan longer than max_duration is played faster.
    scale = 1.0 if max_duration is None else min(1.0, max_duration / b.t)
    events = (t_close * scale, t_open * scale)
    return ExpertPlan(b.plan(scale), via, q_grasp, q_place, events, grasp_rotation)


OVER_TURN = 0.3
"""Share of the carry's rotation done on the way up to the over-point of an obstacle."""


def _carry_over(
    b: Builder,
    obstacle: Frame,
    carry: Vec,
    q_grasp: Vec,
    q_place: Vec,
    config: ExpertConfig,
    rng: np.random.Generator,
    speed: float,
    rot_rate: float,
) -> Vec:
    """The carry over an obstacle: two cubic Bezier curves through the over-point, a point of
    frame 3 (``config.over_height`` plus up to ``noise.path_height`` up its z axis), crossed
    along its y axis (the side facing the target first). The object turns only
    :data:`OVER_TURN` of the way from the grasp to the placement orientation up to the
    over-point (it stays nearly upright over the obstacle), the rest after it. ``carry``
    (4, 3): the direct carry's control points (lift, two handles, pre-placement). Returns the
    over-point (3,)."""
    p_lift, p_preplace = carry[0], carry[3]
    across = obstacle.A[:, 1]
    if across @ (p_preplace - p_lift) < 0:
        across = -across
    height = config.over_height + rng.uniform(0.0, config.noise.path_height)
    offset = np.array([0.0, 0.0, height]) + rng.normal(0.0, config.noise.via_point_std, 3)
    p_over = obstacle.b + obstacle.A @ offset  # in frame 3, jitter included
    handle = config.carry_handle * rng.uniform(0.8, 1.3)
    first = np.array([p_lift, carry[1], p_over - handle * across, p_over])
    second = np.array([p_over, p_over + handle * across, carry[2], p_preplace])
    q_over = slerp(q_grasp[None], q_place[None], np.array([OVER_TURN]))[0]
    b.move(curve(first), q_grasp, q_over, speed, rot_rate)
    b.move(curve(second), q_over, q_place, speed, rot_rate, rotation_end=0.85)
    return np.asarray(p_over)


def exit_depth(env: TaskEnv) -> float:
    """Depth (m) of the object's lowest point below the source opening, along the source axis.

    From the object's collision geoms at rest, each bounded by its bounding sphere (exact along
    the axis for the flower's stem, a few millimetres conservative for boxes).
    """
    source = env.frames[0]
    geoms = np.asarray(env.ids.object_geoms)
    heights = (env.data.geom_xpos[geoms] - source.b) @ source.A[:, 2] - env.model.geom_rbound[geoms]
    return float(-heights.min())


EXPERT_STYLES = ("direct", "base-avoiding")
"""The expert's styles (module docstring), the default first."""

DEFAULT_STYLE = EXPERT_STYLES[0]

BASE_AVOIDING_RADIUS = 0.5
"""``carry_min_radius`` of the ``base-avoiding`` style, m."""


class UnknownStyleError(ValueError):
    """An expert style that does not exist (the message lists the valid ones)."""


def check_style(style: str) -> str:
    """``style`` if it is one of :data:`EXPERT_STYLES`.

    Raises:
        UnknownStyleError: otherwise.
    """
    if style not in EXPERT_STYLES:
        raise UnknownStyleError(
            f"unknown expert style {style!r}; valid styles: {', '.join(EXPERT_STYLES)}."
        )
    return style


def expert_config(task: str, style: str = DEFAULT_STYLE) -> ExpertConfig:
    """The expert's nominal configuration for ``task`` (the task module's ``EXPERT``: lift and
    placement clearances) in ``style`` (:data:`EXPERT_STYLES`)."""
    config = get_task(task).expert
    if check_style(style) == "base-avoiding":
        config = replace(config, carry_min_radius=BASE_AVOIDING_RADIUS)
    return config
