"""Roller on holder: take a paper roller off the holder on the table, slide it onto the holder in
the left hand.

Holder (source on the table, target in the left hand, identical): a square base block with a
vertical rod. Roller: a tube (ring of 16 boxes). Frame origin ``C`` at the rod tip, z up the rod.
The right hand grasps the roller from the side across its outer diameter at mid-height, the
fingers closing on two opposite flat faces of the ring; the left hand grips the base block.

Success (the generic terms are ``envs.sim.success``'s; frame ``C`` of the source or target):

* **Lift-off** (``out_of_source``): the centre of the roller's lower end face (the end face
  with the smaller ``z_C``) is more than 5 mm (``LIFT_CLEARANCE``) above the rod tip.
* **Threaded** (:func:`roller_threaded`): the centre of the roller's lower end face is more than
  5 mm below the rod tip (``THREAD_DEPTH``) and less than the hole radius (1.5 cm) from the rod
  axis, so the rod axis passes through the hole.
* **Resting contact in the target** before release (``target_contact_allowed``): the roller is
  threaded on the target rod.
* **Placed** (``placed``): threaded with its lower end face at least 2 cm (``MIN_DEPTH``) below
  the rod tip.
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
    object_pose,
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

NAME = "roller_on_holder"

ROLLER_RGBA = (0.93, 0.91, 0.84, 1.0)
HOLDER_RGBA = (0.45, 0.3, 0.2, 1.0)
ROD_RGBA = (0.7, 0.7, 0.72, 1.0)

# The roller stands on the holder base on four small invisible feet instead of its 16 ring boxes
# (4 contacts instead of 64: the resting scene steps ~3x faster). Bit 16 pairs feet and base
# only; the base still collides with both arms (bits 2 and 4), the ring with everything else.
BASE_BITS = {"contype": 16, "conaffinity": 2 | 4 | 16}
FOOT_BITS = {"contype": 16, "conaffinity": 16}
FOOT_RADIUS = 0.003


def _default_ranges() -> SituationRanges:
    # Target: the real vase range (docs/design.md section 3) for x, y and tilt; z is for the rod tip,
    # which stands 17.5 cm above the left hand's grip on the base (the vase mouth: 7 cm), so the
    # range is shifted up by 10 cm and capped at 0.42 m: below 0.17 m the held holder meets the
    # table or the left arm cannot hold it (measured: 7 % of draws valid at z < 0.15 m). About
    # 41 % of the uniform draws pass the checks (the rest: the left arm cannot hold the holder,
    # or the right arm cannot place with 3 cm to spare, about equally often).
    return situation_ranges(target_z=Range(0.17, 0.42))


@dataclass(frozen=True)
class RollerOnHolderConfig(TaskConfig):
    """Timesteps, geometry (m, kg) and situation ranges of the roller-on-holder task.

    The roller: outer diameter 6 cm (the Franka Hand opens 8 cm), hole 3 cm, 10 cm long,
    0.12 kg (a small roll of paper). The rod is 2 cm thick, so the roller has 5 mm of radial
    clearance; it is 16 cm long, 6 cm longer than the roller.
    """

    roller_outer_radius: float = 0.03
    roller_inner_radius: float = 0.015
    roller_length: float = 0.10
    roller_mass: float = 0.12
    roller_segments: int = 16
    rod_radius: float = 0.01
    rod_length: float = 0.16
    base_half_size: float = 0.035
    base_height: float = 0.03
    holder_mass: float = 0.35
    grasp_axis_sign: float = -1.0
    """TCP x axis = sign * object axis (the fingers close across the object either way)."""
    ranges: SituationRanges = field(default_factory=_default_ranges)

    @property
    def opening_height(self) -> float:
        """Height of frame ``C`` (rod tip) above the holder's bottom face, m."""
        return self.base_height + self.rod_length

    @property
    def exit_depth(self) -> float:
        """How far below the rod tip the roller's lower end rests, m (it must rise this much to
        come off the rod)."""
        return self.rod_length

    @property
    def left_grip_depth(self) -> float:
        """Distance from the rod tip down to the left TCP at the base block's centre, m."""
        return self.rod_length + self.base_height / 2

    @property
    def left_gripper_width(self) -> float:
        return 2 * self.base_half_size

    @property
    def object_width(self) -> float:
        """Width across the grasped faces of the roller, m."""
        return 2 * self.roller_outer_radius


def default_config() -> RollerOnHolderConfig:
    return RollerOnHolderConfig()


def container_geoms(config: RollerOnHolderConfig) -> list[GeomDef]:
    """Holder geoms in frame ``C`` (rod tip at the origin)."""
    top = -config.rod_length
    return [
        GeomDef(
            name="base",
            type="box",
            size=(config.base_half_size, config.base_half_size, config.base_height / 2),
            pos=(0.0, 0.0, top - config.base_height / 2),
            rgba=HOLDER_RGBA,
            mass=0.8 * config.holder_mass,
            extra=dict(BASE_BITS),
        ),
        GeomDef(
            name="rod",
            type="cylinder",
            size=(config.rod_radius, config.rod_length / 2),
            pos=(0.0, 0.0, top + config.rod_length / 2),
            rgba=ROD_RGBA,
            mass=0.2 * config.holder_mass,
        ),
    ]


def object_geoms(config: RollerOnHolderConfig) -> list[GeomDef]:
    """Roller geoms in the object frame (origin at the roller's centre, z along its axis)."""
    half = config.roller_length / 2
    ring = ring_of_boxes(
        "ring",
        config.roller_inner_radius,
        config.roller_outer_radius,
        -half,
        half,
        config.roller_segments,
        ROLLER_RGBA,
        config.roller_mass,
    )
    r_mid = (config.roller_inner_radius + config.roller_outer_radius) / 2
    feet = [
        GeomDef(
            name=f"foot{k}",
            type="sphere",
            size=(FOOT_RADIUS,),
            pos=(
                r_mid * math.cos(math.pi / 4 + k * math.pi / 2),
                r_mid * math.sin(math.pi / 4 + k * math.pi / 2),
                -half + FOOT_RADIUS,
            ),
            rgba=(0.0, 0.0, 0.0, 0.0),
            extra=dict(FOOT_BITS),
        )
        for k in range(4)
    ]
    return ring + feet


def object_in_container(config: RollerOnHolderConfig) -> Frame:
    """The roller at rest on the holder base, in frame ``C``."""
    z = -config.rod_length + config.roller_length / 2
    return frame_from(np.eye(3), [0.0, 0.0, z])


def grasp_in_object(config: RollerOnHolderConfig, approach_yaw: float) -> Frame:
    """Nominal TCP pose in the roller frame: side grasp at mid-height across the diameter.

    ``approach_yaw``: azimuth of the approach in the object frame (see
    ``envs.sim.poses.grasp_approach_yaw``).
    """
    R = side_grasp(approach_yaw, config.grasp_axis_sign)
    return frame_from(R, [0.0, 0.0, 0.0])


def left_tcp_in_container(config: RollerOnHolderConfig) -> Frame:
    return left_hand_mount(config.left_grip_depth)


# Success predicates (the terms of ``envs.sim.success``'s docstring) ------------------------------

THREAD_DEPTH = 0.005
"""How far below the rod tip the roller's lower end must be for the rod to be threaded, m."""

MIN_DEPTH = 0.02
"""Depth below the rod tip of the roller's lower end for a final placement, m."""


def roller_lower_end(
    data: mujoco.MjData, ids: SceneIds, site: int, config: RollerOnHolderConfig
) -> NDArray[np.float64]:
    """(3,) centre of the roller's lower end face (smaller ``z_C``) in the frame of ``site``."""
    frame = site_frame(data, site)
    pos, R = object_pose(data, ids)
    half = config.roller_length / 2
    ends = to_frame(frame, np.stack([pos + half * R[:, 2], pos - half * R[:, 2]]))
    return np.asarray(ends[int(np.argmin(ends[:, 2]))])


def roller_threaded(
    config: RollerOnHolderConfig, end_C: NDArray[np.float64], depth: float = THREAD_DEPTH
) -> bool:
    """The lower end face is ``depth`` below the rod tip, around the rod: the rod axis passes
    through the hole."""
    r = math.hypot(end_C[0], end_C[1])
    return bool(end_C[2] < -depth and r < config.roller_inner_radius)


def roller_off_rod(config: RollerOnHolderConfig, end_C: NDArray[np.float64]) -> bool:
    """The roller's lower end face is more than ``LIFT_CLEARANCE`` above the rod tip."""
    return bool(end_C[2] > LIFT_CLEARANCE)


def out_of_source(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: RollerOnHolderConfig
) -> bool:
    """Lift-off: the roller is off the source rod."""
    return roller_off_rod(config, roller_lower_end(data, ids, ids.source_site, config))


def target_contact_allowed(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    config: RollerOnHolderConfig,
    point: NDArray[np.float64],
) -> bool:
    """Resting contact on the target: the roller is threaded on the target rod."""
    return roller_threaded(config, roller_lower_end(data, ids, ids.target_site, config))


def placed(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: RollerOnHolderConfig
) -> bool:
    """The roller is threaded on the target rod at least ``MIN_DEPTH`` deep."""
    end = roller_lower_end(data, ids, ids.target_site, config)
    return roller_threaded(config, end, depth=MIN_DEPTH)


def in_target(
    model: mujoco.MjModel, data: mujoco.MjData, ids: SceneIds, config: RollerOnHolderConfig
) -> bool:
    """Placement has begun: the roller is no longer off the target rod."""
    return not roller_off_rod(config, roller_lower_end(data, ids, ids.target_site, config))


CHECKS = TaskChecks(out_of_source, target_contact_allowed, placed, in_target)
"""The geometric tests the trial's monitor and ``envs.sim.success.judge`` use."""


def success(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    history: ContactHistory,
    config: RollerOnHolderConfig,
) -> Verdict:
    """Roller-on-holder success predicate (this module's docstring, ``envs.sim.success.judge``)."""
    return judge(CHECKS, model, data, ids, history, config)


GRASP_YAW_STEP = math.pi / 8
"""Grasp approach azimuths in multiples of 22.5 deg: the pads stay on two opposite faces of the
roller's 16-sided ring."""

PLACE_HOLDS_ORIENTATION = True
"""The place is an insertion (the roller slides down the rod): the shared plan rules keep the
hand's orientation from the roller's entry onto the rod (``envs.registry.TaskSpec``). The
protocol's demo 0 tilts the hand by 3.3 degrees after the entry, the arm giving way to the
ring's contact with the rod; a plan keyed on its release turns the ring by as much before
it threads (docs/benchmark.md)."""

SITUATION_SEED = 0
"""The task's word in its situation sets' seeds (``envs.registry.TaskSpec.situation_seed``): its
place in the registry when the stored sets were drawn, kept so that they stay as they are."""


# The scripted expert's settings -------------------------------------------------------------

EXPERT = ExpertConfig(grasp_offset=0.03, withdraw_distance=0.06)
"""Higher on the roller: the hand keeps clear of the left hand holding the target's base."""

SYMMETRY = TaskSymmetry(
    container=AxialSymmetry(4, "the holder's square base (the rod is round)"),
    object=AxialSymmetry(4, "the roller's four feet (its ring has 16 faces)"),
)
"""The holder and the roller about their axes (``envs.tasks.symmetry``): the source holder with the
roller on it looks the same every 90 degrees."""
