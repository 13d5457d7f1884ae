"""Cup pour: take a cup of balls from a coaster on the table, pour them into the bowl in the
left hand, turn the cup upright again. Orientation decides the outcome.

Source (frame 1): a coaster, frame origin at its top face, z up. Object: a cup (object frame at
its bottom face, z up its axis) of :data:`N_BALLS` balls (free bodies ``ball0`` ...). Target
(frame 2, ``target_geoms``): a bowl on a stem in the left hand, origin at the rim's centre, z up
its axis. The right hand grasps the cup from the side and never lets go.

The pour is set in the bowl's frame (:func:`pour_cup_pose`): the cup's mouth over the bowl, the
cup turned about the bowl's x axis (horizontal) so that its axis makes :data:`POUR_ANGLE` with the
bowl's axis, mouth towards the bowl's -y. The cup has to stay upright until it is over the bowl:
tilted on the way, the balls fall out beside it.

Success (``final`` and ``monitor`` of :data:`CHECKS`, after the common terms of
``envs.sim.success``: grasp, lift-off, no collision, no loss):

* ``spilled``: before the pour starts, a ball is outside both the cup and the bowl. The pour
  starts at the first control tick at which the cup's mouth is over the bowl's opening (its
  centre within the bowl's inner radius of the bowl axis and above the rim) and the cup is
  tilted more than 25 degrees from the vertical (:data:`POUR_START_TILT`).
* at the final check (after the trial's retreat and 1 s of settling): the cup is still held
  (else ``dropped``) and at least 80 % of the balls (:data:`MIN_POURED`) are in the bowl (else
  ``not_poured``).
* collisions as in every task; the cup touching the bowl is ``collision_target`` (always).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.expert.config import ExpertConfig, ExpertNoise, PourPoses
from envs.sim.contacts import is_held
from envs.sim.geoms import GeomDef
from envs.sim.poses import frame_from
from envs.sim.success import LIFT_CLEARANCE, ContactHistory, TaskChecks, Verdict, judge, site_frame
from envs.sim.task_config import Range, SituationRanges, TaskConfig
from envs.tasks.common import left_hand_mount, side_grasp, situation_ranges
from envs.tasks.pouring import (
    add_balls,
    ball_bodies,
    balls_in_a_cone,
    balls_in_bowl,
    balls_in_cup,
    flared_cup_geoms,
    pour_cup_pose,
    pouring_poses,
    upright_cup,
    vessel_geoms,
)
from envs.tasks.symmetry import AxialSymmetry, TaskSymmetry
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds

NAME = "cup_pour"

GRASP_YAW_STEP = math.pi / 8
"""Grasp approach azimuths are multiples of 22.5 deg (the cup is round: any would do)."""

SITUATION_SEED = 488770042
"""The stored sets' seed word: the first 4 bytes (big-endian) of ``sha256(NAME)``."""

CUP_RGBA, BALL_RGBA = (0.85, 0.85, 0.9, 1.0), (0.95, 0.55, 0.1, 1.0)
BOWL_RGBA, COASTER_RGBA = (0.2, 0.45, 0.7, 1.0), (0.35, 0.25, 0.2, 1.0)

N_BALLS = 15
"""Balls in the cup: a ring of five on its floor, ten above them (`balls_in_a_cone`)."""
MIN_POURED = 0.8
"""Share of the balls that must end in the bowl."""
POUR_ANGLE = math.radians(125.0)
"""Angle between the cup's axis and the bowl's axis at the pour (the expert's: +-5 deg)."""
POUR_START_TILT = math.radians(25.0)
"""Tilt of the cup from the vertical from which, over the bowl, the pour has started (below the
tilt at which the first ball leaves the flared inside, 50-68 degrees in
results/beyond_tasks/linear_slerp_probe.md)."""


def _default_ranges() -> SituationRanges:
    # The bowl nearly level (tilt 0-20 deg), its rim 15-33 cm above the table.
    common = situation_ranges(target_z=Range(0.15, 0.33))
    return SituationRanges(**{**common.named(), "target_tilt": Range(0.0, math.radians(20.0))})


@dataclass(frozen=True)
class CupPourConfig(TaskConfig):
    """Timesteps, geometry (m, kg) and situation ranges of the cup-pour task.

    The cup: 6.4 cm outer diameter (the right hand opens 8 cm), 4 mm wall, 10 cm tall, 0.1 kg; its
    inside is a flared dish 2.3 cm deep, its walls 35 degrees from the axis (from a 2.4 cm wide
    floor to the 5.6 cm rim), on a solid base: a ball against the wall rolls out once the cup is
    tilted past about 90 - 35 degrees, so the cup must stay upright until it is over the bowl.
    Balls: 5 mm radius, 3 g. The bowl: 16 cm across, 6 cm deep, on a 3 cm stem the left hand
    grips 13 cm below the rim. The coaster: 12 cm across, 6 mm thick.
    """

    cup_outer_radius: float = 0.032
    cup_wall: float = 0.004
    cup_height: float = 0.10
    cup_depth: float = 0.023
    """Depth of the inside, from the rim down to its floor, m."""
    cup_flare: float = math.radians(35.0)
    """Angle of the inside's wall from the cup's axis, rad."""
    cup_lining: float = 0.003
    """Thickness of the flared inside's wall, m."""
    cup_mass: float = 0.1
    ball_radius: float = 0.005
    ball_mass: float = 0.003
    bowl_inner_radius: float = 0.075
    bowl_wall: float = 0.004
    bowl_depth: float = 0.06
    bowl_bottom: float = 0.006
    bowl_mass: float = 0.3
    stem_radius: float = 0.015
    stem_length: float = 0.10
    coaster_radius: float = 0.06
    coaster_thickness: float = 0.006
    grasp_height: float = 0.06
    """Height of the grasp point above the cup's bottom face, m."""
    grasp_axis_sign: float = -1.0
    """TCP x axis = sign * object axis (the fingers close across the object either way)."""
    ranges: SituationRanges = field(default_factory=_default_ranges)

    @property
    def opening_height(self) -> float:
        """Height of frame ``C`` (the coaster's top face) above the table, m."""
        return self.coaster_thickness

    @property
    def exit_depth(self) -> float:
        """The cup stands on the coaster: nothing to rise out of, m."""
        return 0.0

    @property
    def left_grip_depth(self) -> float:
        """Distance from the bowl's rim down to the left TCP (on the stem), m."""
        return self.bowl_depth + self.bowl_bottom + 0.064

    @property
    def left_gripper_width(self) -> float:
        return 2 * self.stem_radius

    @property
    def object_width(self) -> float:
        """Width across the grasped cup, m."""
        return 2 * self.cup_outer_radius

    @property
    def cup_inner_radius(self) -> float:
        """Radius of the cup's mouth (inside the rim), m."""
        return self.cup_outer_radius - self.cup_wall

    @property
    def cup_floor(self) -> float:
        """Height of the inside's floor above the cup's bottom face, m."""
        return self.cup_height - self.cup_depth

    @property
    def cup_floor_radius(self) -> float:
        """Radius of the inside's floor, m."""
        return self.cup_inner_radius - self.cup_depth * math.tan(self.cup_flare)


def default_config() -> CupPourConfig:
    return CupPourConfig()


def container_geoms(config: CupPourConfig) -> list[GeomDef]:
    """The coaster (the source) in frame ``C`` (its top face's centre at the origin)."""
    t = config.coaster_thickness
    return [
        GeomDef(
            name="coaster",
            type="cylinder",
            size=(config.coaster_radius, t / 2),
            pos=(0.0, 0.0, -t / 2),
            rgba=COASTER_RGBA,
            mass=0.05,
        )
    ]


def target_geoms(config: CupPourConfig) -> list[GeomDef]:
    """The bowl on its stem (the target) in frame ``C`` (the rim's centre at the origin)."""
    d, bottom, mass = config.bowl_depth, config.bowl_bottom, config.bowl_mass
    bowl = vessel_geoms(
        config.bowl_inner_radius, config.bowl_wall, -d - bottom, 0.0, bottom, 24, BOWL_RGBA,
        0.85 * mass, wall_share=0.7,
    )  # fmt: skip
    stem = GeomDef(
        name="stem",
        type="cylinder",
        size=(config.stem_radius, config.stem_length / 2),
        pos=(0.0, 0.0, -d - bottom - config.stem_length / 2),
        rgba=BOWL_RGBA,
        mass=0.15 * mass,
    )
    return [*bowl, stem]


def object_geoms(config: CupPourConfig) -> list[GeomDef]:
    """The cup in the object frame (its bottom face's centre at the origin, z up its axis): a
    round wall on a solid base up to the inside's floor, the flared inside within the wall."""
    return flared_cup_geoms(
        config.cup_inner_radius, config.cup_wall, config.cup_height, config.cup_floor,
        config.cup_floor_radius, config.cup_lining, CUP_RGBA, config.cup_mass,
    )  # fmt: skip


def ball_positions_in_cup(config: CupPourConfig) -> NDArray[np.float64]:
    """(N_BALLS, 3) the balls' starting centres in the cup frame, in rings on the inside's floor
    and above it."""
    return balls_in_a_cone(
        N_BALLS, config.ball_radius, config.cup_floor, config.cup_floor_radius, config.cup_flare
    )


def add_loose_bodies(world: mujoco.MjsBody, config: CupPourConfig, cup_rest: Frame) -> None:
    """The balls, free bodies ``ball<i>`` (geoms ``ball<i>/ball``), in the cup at ``cup_rest``."""
    centres = cup_rest.to_world(ball_positions_in_cup(config))
    add_balls(world, centres, config.ball_radius, config.ball_mass, BALL_RGBA)


def object_in_container(config: CupPourConfig) -> Frame:
    """The cup standing on the coaster, in frame ``C``."""
    return frame_from(np.eye(3), [0.0, 0.0, 0.0])


def grasp_in_object(config: CupPourConfig, approach_yaw: float) -> Frame:
    """Nominal TCP pose in the cup frame: side grasp ``grasp_height`` above the bottom."""
    R = side_grasp(approach_yaw, config.grasp_axis_sign)
    return frame_from(R, [0.0, 0.0, config.grasp_height])


def left_tcp_in_container(config: CupPourConfig) -> Frame:
    return left_hand_mount(config.left_grip_depth)


# The pour (in the bowl's frame) ------------------------------------------------------------

MOUTH_IN_BOWL = np.array([0.0, 0.02, 0.11])
"""Where the centre of the cup's mouth is at the pour, in the bowl frame, m."""
PREPOUR_IN_BOWL = np.array([0.0, 0.05, 0.06])
"""How far the TCP stands off the pouring pose before and after the tilt (bowl frame), m."""


def pour_cup(
    bowl: Frame, upright: NDArray[np.float64], config: CupPourConfig, angle: float = POUR_ANGLE
) -> Frame:
    """The cup's pose (world) at the pour (``envs.tasks.pouring.pour_cup_pose``): its axis at
    ``angle`` to the bowl's, mouth towards the bowl's -y, the mouth's centre at
    :data:`MOUTH_IN_BOWL`."""
    return pour_cup_pose(bowl, upright, angle, MOUTH_IN_BOWL, config.cup_height)


def place_frame(config: CupPourConfig, frames: list[Frame], grasp: Frame) -> Frame:
    """The TCP at the nominal pour (``envs.TaskEnv.place_frame``): the cup as it rests on the
    coaster, grasped at ``grasp``, carried upright to the bowl and tilted."""
    source, bowl = frames[0], frames[1]
    cup = source.compose(object_in_container(config))
    tcp_in_cup = grasp.relative_to(cup)
    pour = pour_cup(bowl, upright_cup(bowl, cup, tcp_in_cup), config)
    return pour.compose(tcp_in_cup)


# Success predicates (module docstring) --------------------------------------------------------


def _ball_bodies(model: mujoco.MjModel) -> NDArray[np.int64]:
    return ball_bodies(model, N_BALLS)


def pour_started(config: CupPourConfig, data: mujoco.MjData, ids: SceneIds) -> bool:
    """The cup's mouth is over the bowl's opening and the cup tilted past ``POUR_START_TILT``."""
    b, A = data.xpos[ids.object_body], data.xmat[ids.object_body].reshape(3, 3)
    mouth = b + config.cup_height * A[:, 2]
    bowl_b, bowl_A = site_frame(data, ids.target_site)
    local = (mouth - bowl_b) @ bowl_A
    over = math.hypot(local[0], local[1]) < config.bowl_inner_radius and local[2] > 0.0
    return bool(over and math.acos(float(np.clip(A[2, 2], -1.0, 1.0))) > POUR_START_TILT)


def spill_monitor(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: CupPourConfig
) -> Callable[[float], str | None]:
    """The per-trial watch (``TaskChecks.monitor``): ``spilled`` at the first control tick
    before the pour starts at which a ball is outside both the cup and the bowl."""
    balls = _ball_bodies(model)
    started = [False]

    def watch(t: float) -> str | None:
        if started[0]:
            return None
        if pour_started(config, data, ids):
            started[0] = True
            return None
        centres = data.xpos[balls]
        loose = ~balls_in_cup(config, data, ids, centres) & ~balls_in_bowl(
            config, data, ids, centres
        )
        return "spilled" if loose.any() else None

    return watch


def poured_share(
    config: CupPourConfig, model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds
) -> float:
    """Share of the balls in the bowl."""
    return float(balls_in_bowl(config, data, ids, data.xpos[_ball_bodies(model)]).mean())


def final_verdict(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    history: ContactHistory,
    config: CupPourConfig,
    categories: NDArray[np.intp],
) -> Verdict:
    """The final check (``TaskChecks.final``): the cup still held, 80 % of the balls in the bowl."""
    if not is_held(model, data, categories):
        return Verdict(False, "dropped")
    if poured_share(config, model, data, ids) < MIN_POURED - 1e-9:
        return Verdict(False, "not_poured")
    return Verdict(True, None)


def out_of_source(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: CupPourConfig
) -> bool:
    """Lift-off: the cup's bottom face is ``LIFT_CLEARANCE`` above the coaster."""
    b = data.xpos[ids.object_body]
    frame = site_frame(data, ids.source_site)
    return bool((b - frame[0]) @ frame[1][:, 2] > LIFT_CLEARANCE)


def target_contact_allowed(*_: object) -> bool:
    """(model, data, ids, config, point) -> False: the cup never rests in the bowl, no cup-bowl
    contact is allowed."""
    return False


def placed(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: CupPourConfig
) -> bool:
    """At least :data:`MIN_POURED` of the balls are in the bowl (teleop's "done" display)."""
    return poured_share(config, model, data, ids) >= MIN_POURED - 1e-9


CHECKS = TaskChecks(
    out_of_source, target_contact_allowed, placed, final=final_verdict, monitor=spill_monitor
)
"""The geometric tests the trial's monitor and ``envs.sim.success.judge`` use."""


def success(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    history: ContactHistory,
    config: CupPourConfig,
) -> Verdict:
    """Cup-pour success predicate (module docstring); a spill is the trial's own verdict."""
    return judge(CHECKS, model, data, ids, history, config)


# The scripted expert's settings -------------------------------------------------------------

EXPERT = ExpertConfig(clearance=0.03, noise=ExpertNoise(path_height=0.06), withdraw_distance=0.0)
"""The pick-and-place defaults for the reach, grasp and lift; the pour is ``envs.expert.pour``."""

PLAN_SELF_CLEARANCE = True
"""The plan check keeps the right arm's links apart by its margin (``envs.registry.TaskSpec``)."""

SYMMETRY = TaskSymmetry(AxialSymmetry(None, "round coaster"), AxialSymmetry(16, "16 wall boxes"))
"""The coaster and cup repeat every 22.5 deg (``envs.tasks.symmetry``; loose balls not counted)."""

POUR_ANGLE_NOISE = math.radians(5.0)
"""The expert's pour angle varies by up to this much about :data:`POUR_ANGLE`."""


def pour_poses(
    source: Frame, bowl: Frame, grasp: Frame, rng: np.random.Generator, flip: bool = False
) -> PourPoses:
    """The expert's pouring poses (``envs.expert.pour``: a task with ``pour_poses`` pours), in
    the bowl's frame (``envs.tasks.pouring.pouring_poses``), the angle about :data:`POUR_ANGLE`."""
    config = default_config()
    angle = POUR_ANGLE + rng.uniform(-POUR_ANGLE_NOISE, POUR_ANGLE_NOISE)
    cup = source.compose(object_in_container(config))
    mouth, prepour = MOUTH_IN_BOWL, PREPOUR_IN_BOWL
    return pouring_poses(bowl, cup, grasp, angle, mouth, prepour, config.cup_height, flip)
