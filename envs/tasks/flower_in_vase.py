"""Flower in vase: take a flower out of the vase on the table, put it into the vase in the left
hand.

Vase (source on the table, target in the left hand, identical): a hollow cylinder from a ring of
16 wall boxes and a bottom disc. Flower: a thin stem (capsule) with a stem weight at its foot
(a small box, as florists use, so the flower stands upright on the vase floor) and a head.
Frame origin ``C`` at the centre of the vase mouth, z up the vase axis. The right hand grasps
the stem from the side a few centimetres below the head; the left hand grips the vase body.

Success (the generic terms are ``envs.sim.success``'s; frame ``C`` of the source or target):

* **Lift-off** (``out_of_source``): the stem's lower end (the flower frame's origin) is more
  than 5 mm (``LIFT_CLEARANCE``) above the source rim, ``z_C > 0.005`` m.
* **In cavity** (:func:`flower_in_cavity`): the stem's lower end has ``-vase_height - 0.01 <
  z_C < -0.01`` m (at least 1 cm below the rim, not below the vase) and a distance ``r_C`` from
  the vase axis below the inner radius (3.1 cm).
* **Resting contact in the target** before release (``target_contact_allowed``): the flower is
  in the cavity and the contact point is inside the cavity too (``r_C <= inner radius + wall /
  2`` and ``z_C < -0.003`` m: inner wall or floor, not the rim top or the outer wall).
* **Placed** (``placed``): the flower is in the target's cavity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.expert.config import ExpertConfig
from envs.sim.success import (
    LIFT_CLEARANCE,
    ContactHistory,
    TaskChecks,
    Verdict,
    judge,
    site_frame,
    to_frame,
)
from envs.tasks.common import (
    GeomDef,
    Range,
    SituationRanges,
    TaskConfig,
    frame_from,
    left_hand_mount,
    ring_of_boxes,
    side_grasp,
    situation_ranges,
)
from envs.tasks.symmetry import AxialSymmetry, TaskSymmetry
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds

NAME = "flower_in_vase"

VASE_RGBA = (0.2, 0.45, 0.7, 1.0)
STEM_RGBA = (0.2, 0.55, 0.2, 1.0)
HEAD_RGBA = (0.9, 0.25, 0.35, 1.0)
CENTRE_RGBA = (0.95, 0.8, 0.2, 1.0)


def _default_ranges() -> SituationRanges:
    # Target: the real set-up's vase range (docs/design.md section 3), unchanged; about 62 % of the
    # uniform draws pass the reachability and collision checks (the rest: the left arm cannot
    # hold the vase, or the right arm cannot place with 3 cm to spare, about equally often).
    return situation_ranges(target_z=Range(0.07, 0.39))


@dataclass(frozen=True)
class FlowerInVaseConfig(TaskConfig):
    """Timesteps, geometry (m, kg) and situation ranges of the flower-in-vase task.

    The vase: 7 cm outer diameter (the left hand opens 8 cm), 4 mm wall, 14 cm tall, 0.3 kg.
    The flower: a 6 mm stem, 30 cm long, a 5 cm head, 35 g in all including a 15 g stem weight.
    """

    vase_outer_radius: float = 0.035
    vase_wall: float = 0.004
    vase_height: float = 0.14
    vase_bottom: float = 0.008
    vase_mass: float = 0.3
    vase_segments: int = 16
    stem_radius: float = 0.003
    stem_length: float = 0.30
    stem_mass: float = 0.01
    weight_half_size: float = 0.008
    weight_half_height: float = 0.004
    weight_mass: float = 0.015
    head_radius: float = 0.025
    head_mass: float = 0.01
    grasp_height: float = 0.25
    """Height of the grasp point above the stem's foot (6 cm below the head's centre), m."""
    grasp_axis_sign: float = -1.0
    """TCP x axis = sign * object axis (the fingers close across the object either way)."""
    ranges: SituationRanges = field(default_factory=_default_ranges)

    @property
    def opening_height(self) -> float:
        """Height of frame ``C`` (vase mouth) above the vase's bottom face, m."""
        return self.vase_height

    @property
    def exit_depth(self) -> float:
        """How far below the mouth the stem's foot rests, m (it must rise this much to leave)."""
        return self.vase_height - self.vase_bottom

    @property
    def left_grip_depth(self) -> float:
        """Distance from the vase mouth down to the left TCP (middle of the vase), m."""
        return self.vase_height / 2

    @property
    def left_gripper_width(self) -> float:
        return 2 * self.vase_outer_radius

    @property
    def object_width(self) -> float:
        """Width across the grasped stem, m."""
        return 2 * self.stem_radius

    @property
    def vase_inner_radius(self) -> float:
        return self.vase_outer_radius - self.vase_wall


def default_config() -> FlowerInVaseConfig:
    return FlowerInVaseConfig()


def container_geoms(config: FlowerInVaseConfig) -> list[GeomDef]:
    """Vase geoms in frame ``C`` (mouth centre at the origin)."""
    h = config.vase_height
    wall_mass = config.vase_mass * 0.8
    geoms = ring_of_boxes(
        "wall",
        config.vase_inner_radius,
        config.vase_outer_radius,
        -h,
        0.0,
        config.vase_segments,
        VASE_RGBA,
        wall_mass,
    )
    geoms.append(
        GeomDef(
            name="bottom",
            type="cylinder",
            size=(config.vase_inner_radius + 0.001, config.vase_bottom / 2),
            pos=(0.0, 0.0, -h + config.vase_bottom / 2),
            rgba=VASE_RGBA,
            mass=config.vase_mass - wall_mass,
        )
    )
    return geoms


def object_geoms(config: FlowerInVaseConfig) -> list[GeomDef]:
    """Flower geoms in the object frame (origin at the foot of the stem, z up the stem)."""
    L = config.stem_length
    wz = config.weight_half_height
    return [
        GeomDef(
            name="weight",
            type="box",
            size=(config.weight_half_size, config.weight_half_size, wz),
            pos=(0.0, 0.0, wz),
            rgba=STEM_RGBA,
            mass=config.weight_mass,
        ),
        GeomDef(
            name="stem",
            type="capsule",
            size=(config.stem_radius, (L - 2 * wz) / 2),
            pos=(0.0, 0.0, wz + L / 2),
            rgba=STEM_RGBA,
            mass=config.stem_mass,
        ),
        GeomDef(
            name="head",
            type="sphere",
            size=(config.head_radius,),
            pos=(0.0, 0.0, L + config.head_radius * 0.6),
            rgba=HEAD_RGBA,
            mass=config.head_mass,
        ),
        GeomDef(
            name="petals",
            type="cylinder",
            size=(config.head_radius * 1.5, 0.004),
            pos=(0.0, 0.0, L + config.head_radius * 0.9),
            rgba=HEAD_RGBA,
            collide=False,
        ),
        GeomDef(
            name="centre",
            type="sphere",
            size=(config.head_radius * 0.45,),
            pos=(0.0, 0.0, L + config.head_radius * 1.3),
            rgba=CENTRE_RGBA,
            collide=False,
        ),
    ]


def object_in_container(config: FlowerInVaseConfig) -> Frame:
    """The flower standing on the vase floor, in frame ``C``."""
    z = -config.vase_height + config.vase_bottom
    return frame_from(np.eye(3), [0.0, 0.0, z])


def grasp_in_object(config: FlowerInVaseConfig, approach_yaw: float) -> Frame:
    """Nominal TCP pose in the flower frame: side grasp on the stem below the head.

    ``approach_yaw``: azimuth of the approach in the object frame (see
    ``envs.sim.poses.grasp_approach_yaw``).
    """
    R = side_grasp(approach_yaw, config.grasp_axis_sign)
    return frame_from(R, [0.0, 0.0, config.grasp_height])


def left_tcp_in_container(config: FlowerInVaseConfig) -> Frame:
    return left_hand_mount(config.left_grip_depth)


# Success predicates (the terms of ``envs.sim.success``'s docstring) ------------------------------

RIM_DEPTH = 0.01
"""How far below the rim the stem's lower end must be to be inside the cavity, m."""


def flower_foot(data: mujoco.MjData, ids: SceneIds, site: int) -> NDArray[np.float64]:
    """(3,) the stem's lower end (flower frame origin) in the container frame of ``site``."""
    return to_frame(site_frame(data, site), data.xpos[ids.object_body])


def flower_in_cavity(config: FlowerInVaseConfig, foot_C: NDArray[np.float64]) -> bool:
    """The stem's lower end (frame ``C``) is inside the vase cavity: at least ``RIM_DEPTH``
    below the rim, not below the vase, nearer the axis than the inner radius."""
    r = math.hypot(foot_C[0], foot_C[1])
    floor = -config.vase_height
    return bool(floor - 0.01 < foot_C[2] < -RIM_DEPTH and r < config.vase_inner_radius)


def flower_out_of_vase(config: FlowerInVaseConfig, foot_C: NDArray[np.float64]) -> bool:
    """The stem's lower end is more than ``LIFT_CLEARANCE`` above the rim."""
    return bool(foot_C[2] > LIFT_CLEARANCE)


def flower_contact_inside(config: FlowerInVaseConfig, point_C: NDArray[np.float64]) -> bool:
    """A contact point (frame ``C``) on the cavity's inner wall or floor, not rim or outside."""
    r = math.hypot(point_C[0], point_C[1])
    return bool(r <= config.vase_inner_radius + config.vase_wall / 2 and point_C[2] < -0.003)


def out_of_source(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: FlowerInVaseConfig
) -> bool:
    """Lift-off: the stem's lower end is out of the source vase."""
    return flower_out_of_vase(config, flower_foot(data, ids, ids.source_site))


def target_contact_allowed(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    config: FlowerInVaseConfig,
    point: NDArray[np.float64],
) -> bool:
    """Resting contact in the target: the flower is in the cavity and the contact inside it."""
    frame = site_frame(data, ids.target_site)
    foot = to_frame(frame, data.xpos[ids.object_body])
    return flower_in_cavity(config, foot) and flower_contact_inside(config, to_frame(frame, point))


def placed(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: FlowerInVaseConfig
) -> bool:
    """The flower stands in the target vase's cavity."""
    return flower_in_cavity(config, flower_foot(data, ids, ids.target_site))


def in_target(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: FlowerInVaseConfig
) -> bool:
    """Placement has begun: the stem's lower end is no longer out of the target vase."""
    return not flower_out_of_vase(config, flower_foot(data, ids, ids.target_site))


CHECKS = TaskChecks(out_of_source, target_contact_allowed, placed, in_target)
"""The geometric tests the trial's monitor and ``envs.sim.success.judge`` use."""


def success(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    history: ContactHistory,
    config: FlowerInVaseConfig,
) -> Verdict:
    """Flower-in-vase success predicate (this module's docstring, ``envs.sim.success.judge``)."""
    return judge(CHECKS, model, data, ids, history, config)


GRASP_YAW_STEP = math.pi / 8
"""Grasp approach azimuths in multiples of 22.5 deg (the round stem needs none; the step the
benchmark's results were made with)."""

PLACE_HOLDS_ORIENTATION = True
"""The place is an insertion (the stem slides down the vase's axis): the shared plan rules keep
the hand's orientation from the stem's entry into the vase (``envs.registry.TaskSpec``)."""

REFERENCE_F2 = ((0.2, 0.00), (0.4, 0.19), (0.6, 0.62), (0.8, 0.95), (1.0, 0.97))
"""(d, f2) of the authors' released code fitted on their real flower data (docs/design.md,
the numbers compared against): drawn beside ours in the relevance-weight figure."""

SITUATION_SEED = 1
"""The task's word in its situation sets' seeds (``envs.registry.TaskSpec.situation_seed``): its
place in the registry when the stored sets were drawn, kept so that they stay as they are."""


# The scripted expert's settings -------------------------------------------------------------

EXPERT = ExpertConfig(grasp_offset=-0.06, withdraw_distance=0.04)
"""Lower on the stem, nearer the flower's centre of mass: less twist in the grasp."""

SYMMETRY = TaskSymmetry(
    container=AxialSymmetry(16, "the vase's ring of 16 wall boxes"),
    object=AxialSymmetry(4, "the square stem weight (stem and head are round)"),
)
"""The vase and the flower about their axes (``envs.tasks.symmetry``): the source vase with the
flower in it looks the same every 90 degrees."""
