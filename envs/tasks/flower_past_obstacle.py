"""Flower past an obstacle: the flower-in-vase task with a horizontal bar in the way.

Everything of ``flower_in_vase`` (vases, flower, grasp, success terms), plus an obstacle: a
horizontal bar (a capsule) fixed in the world between the source and the target, whose pose
varies per situation (``Situation.obstacle``: x, y, z of its centre, yaw). The flower, carried
straight, would hit it: the motion has to go over it. Frame 3, the obstacle frame: origin at the
bar's centre, z up, x along the bar (``envs.validation.obstacle_frame``).

The bar's pose is drawn relative to the source and target (``sample_obstacle``): its centre
17-25 cm from the source axis along the way to the target origin (horizontally), shifted
sideways, at a height of its own (18-24 cm), its axis across the way, turned by up to 20 degrees. Its
height does not follow the containers, so the two task frames cannot tell how high the carry
must go: a third frame (``fwmg-direct`` with every frame, or the obstacle as a frame of the
transport segment) can.

Success: as for the flower (``envs.sim.success``), and no contact of the robot, the flower, the
target or the left arm with the bar at any time (``collision_obstacle``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from envs.expert.config import ExpertConfig
from envs.sim.geoms import GeomDef
from envs.sim.success import ContactHistory, Verdict, judge
from envs.sim.task_config import Range, SituationRanges
from envs.tasks import flower_in_vase as flower
from envs.tasks.common import situation_ranges
from envs.tasks.flower_in_vase import (
    CHECKS,
    GRASP_YAW_STEP,
    container_geoms,
    grasp_in_object,
    left_tcp_in_container,
    object_geoms,
    object_in_container,
)
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds

NAME = "flower_past_obstacle"

SITUATION_SEED = 3324614338
"""Second word of the stored sets' seeds: the first 4 bytes (big-endian) of
``sha256(NAME)`` (``envs.situation_files.set_seed``)."""

BAR_RGBA = (0.55, 0.55, 0.6, 1.0)

MIN_TO_TARGET = 0.2
"""Least distance (m) of the bar from the target origin along the way (room to come down)."""

MIN_OPENING_ABOVE_BAR = 0.03
"""Least height (m) of the target's opening (its frame's origin) above the bar's axis: the right
forearm, reaching down into the vase, passes at about the opening's height, so with the bar at
that height or above it the expert finds no plan that clears the bar (a development set,
``--situations 100 --seed 7``, and the stored ``random20``: every touch of the bar at the place
had the opening between 8 cm below and 2 cm above the bar)."""

__all__ = [
    "CHECKS",
    "EXPERT",
    "GRASP_YAW_STEP",
    "MIN_OPENING_ABOVE_BAR",
    "NAME",
    "PLACE_HOLDS_ORIENTATION",
    "PLAN_SELF_CLEARANCE",
    "SITUATION_SEED",
    "SYMMETRY",
    "FlowerPastObstacleConfig",
    "container_geoms",
    "default_config",
    "grasp_in_object",
    "left_tcp_in_container",
    "object_geoms",
    "object_in_container",
    "obstacle_geoms",
    "obstacle_out_of_range",
    "sample_obstacle",
    "success",
]


@dataclass(frozen=True)
class ObstacleRanges:
    """Where the bar is drawn, relative to the source and target (uniform in each box).

    Attributes:
        distance: Its centre's distance along the horizontal way from the source axis towards
            the target origin, m (the right hand grasping the flower needs 17 cm).
        lateral: Sideways shift of the centre from that way, m.
        height: Height of its axis above the table, m. Up to 24 cm: above that, the right
            forearm reaching down into the vase passes through the bar's height and the expert
            finds no plan that clears it (a development set, ``--situations 100 --seed 7``:
            its three touches of the bar at the place all had the bar 24-26 cm high); the
            target's opening is also kept above the bar (:data:`MIN_OPENING_ABOVE_BAR`).
        turn: Yaw of its axis from square across the way, rad.
    """

    distance: Range = field(default_factory=lambda: Range(0.17, 0.25))
    lateral: Range = field(default_factory=lambda: Range(-0.04, 0.04))
    height: Range = field(default_factory=lambda: Range(0.18, 0.24))
    turn: Range = field(default_factory=lambda: Range(-math.radians(20.0), math.radians(20.0)))

    def named(self) -> dict[str, Range]:
        return {
            "obstacle_distance": self.distance,
            "obstacle_lateral": self.lateral,
            "obstacle_height": self.height,
            "obstacle_turn": self.turn,
        }


def _default_ranges() -> SituationRanges:
    # The flower's, with the target no lower than 15 cm: with a lower vase the right forearm,
    # reaching down to it, would come back over the bar.
    return situation_ranges(target_z=Range(0.15, 0.39))


@dataclass(frozen=True)
class FlowerPastObstacleConfig(flower.FlowerInVaseConfig):
    """The flower task's config with the bar: 2.4 cm thick, 20 cm long.

    The carry over the bar takes longer than the flower's direct one: the horizon is 35 s.
    """

    bar_radius: float = 0.012
    bar_half_length: float = 0.10
    obstacle: ObstacleRanges = field(default_factory=ObstacleRanges)
    ranges: SituationRanges = field(default_factory=_default_ranges)
    horizon_s: float = 35.0


def default_config() -> FlowerPastObstacleConfig:
    return FlowerPastObstacleConfig()


def obstacle_geoms(config: FlowerPastObstacleConfig) -> list[GeomDef]:
    """The bar in the obstacle frame: a capsule along x through the origin."""
    half = math.sqrt(0.5)
    return [
        GeomDef(
            name="bar",
            type="capsule",
            size=(config.bar_radius, config.bar_half_length),
            quat=(half, 0.0, half, 0.0),  # the capsule's z axis onto the frame's x axis
            rgba=BAR_RGBA,
        )
    ]


def _way(source: Frame, target: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(start (2,), unit direction (2,), unit left normal (2,)) of the horizontal way."""
    start = source.b[:2]
    direction = target.b[:2] - start
    direction = direction / np.linalg.norm(direction)
    return start, direction, np.array([-direction[1], direction[0]])


def _wrap(angle: float) -> float:
    """``angle`` in [-pi/2, pi/2) (a bar's yaw is defined modulo pi)."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def sample_obstacle(
    config: FlowerPastObstacleConfig, rng: np.random.Generator, source: Frame, target: Frame
) -> tuple[float, float, float, float]:
    """The bar's pose (x, y, z, yaw) for a situation with frames ``source`` and ``target``."""
    r = config.obstacle
    distance, lateral = r.distance.sample(rng), r.lateral.sample(rng)
    height, turn = r.height.sample(rng), r.turn.sample(rng)
    start, direction, normal = _way(source, target)
    centre = start + distance * direction + lateral * normal
    yaw = _wrap(math.atan2(normal[1], normal[0]) + turn)
    return (float(centre[0]), float(centre[1]), float(height), float(yaw))


def obstacle_parameters(
    source: Frame, target: Frame, obstacle: tuple[float, ...]
) -> dict[str, float]:
    """The relative numbers of :class:`ObstacleRanges` of a bar pose (x, y, z, yaw)."""
    start, direction, normal = _way(source, target)
    offset = np.asarray(obstacle[:2]) - start
    across = math.atan2(normal[1], normal[0])
    return {
        "obstacle_distance": float(offset @ direction),
        "obstacle_to_target": float(np.linalg.norm(target.b[:2] - start) - offset @ direction),
        "obstacle_lateral": float(offset @ normal),
        "obstacle_height": float(obstacle[2]),
        "obstacle_turn": _wrap(float(obstacle[3]) - across),
    }


def obstacle_out_of_range(
    config: FlowerPastObstacleConfig, source: Frame, target: Frame, obstacle: tuple[float, ...]
) -> list[str]:
    """The bar's numbers outside :class:`ObstacleRanges` (empty: in range)."""
    values = obstacle_parameters(source, target, obstacle)
    bad = [
        f"{name} = {values[name]:.4g} not in {r}"
        for name, r in config.obstacle.named().items()
        if not r.contains(values[name], tol=1e-6)
    ]
    if target.b[2] - values["obstacle_height"] < MIN_OPENING_ABOVE_BAR:
        bad.append(
            f"target opening {target.b[2] - values['obstacle_height']:.3f} m above the bar, "
            f"less than {MIN_OPENING_ABOVE_BAR} m"
        )
    if values["obstacle_to_target"] < MIN_TO_TARGET:
        bad.append(
            f"obstacle {values['obstacle_to_target']:.3f} m from the target along the way, "
            f"less than {MIN_TO_TARGET} m"
        )
    return bad


def success(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    history: ContactHistory,
    config: FlowerPastObstacleConfig,
) -> Verdict:
    """Flower-past-obstacle success predicate: the flower's, and no obstacle contact (module
    docstring; an obstacle contact is the history's first offending contact)."""
    return judge(CHECKS, model, data, ids, history, config)


EXPERT = ExpertConfig(grasp_offset=-0.06, withdraw_distance=0.04, over_height=0.26)
"""The flower's settings; over the bar the hand is 26-34 cm above its axis: the stem's foot,
about 19 cm below the hand (less as the flower starts to turn), clears it by 5 cm or more."""

PLACE_HOLDS_ORIENTATION = flower.PLACE_HOLDS_ORIENTATION
"""The flower's insertion: the hand keeps its orientation from the stem's entry into the vase."""

PLAN_SELF_CLEARANCE = True
"""The plan check keeps the right arm's links apart by its margin (``envs.registry.TaskSpec``):
near the source, the approach folds the elbow to its limit, the forearm brushing the shoulder."""

SYMMETRY = flower.SYMMETRY
"""The flower-in-vase task's (``envs.tasks.flower_in_vase.SYMMETRY``): the source vase with the
flower in it looks the same every 90 degrees. The bar is not rotationally symmetric about the
source axis, but it is fixed in the world, not a part of the source body: turning the source
frame does not move it, and its own frame (frame 3) is never varied."""
