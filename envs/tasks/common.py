"""What the tasks share: their situation ranges, rings of boxes, the side grasp and the left
hand's mount; and, for a task module's convenience, the generic pieces it builds on
(``envs.sim.task_config``, ``envs.sim.geoms``, ``envs.sim.poses``).

Container frame ``C`` (frame 1 for the source, frame 2 for the target): origin at the centre of
the container's opening (vase mouth) or tip (holder rod), z axis along the container's axis
pointing out of the opening / up the rod. Source and target containers of a task are identical,
so the carried object rests in the target exactly as it rests in the source, in ``C``.
Nothing outside ``envs/tasks/`` imports this module.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from envs.sim.geoms import GeomDef, add_geoms
from envs.sim.poses import (
    frame_from,
    grasp_approach_yaw,
    minimal_rotation,
    quat_z,
    rot_x,
    rot_z,
    source_frame,
    target_frame,
)
from envs.sim.task_config import AnyTaskConfig, Range, SituationRanges, TaskConfig
from fwmg.frames import Frame


def situation_ranges(target_z: Range) -> SituationRanges:
    """The ranges both tasks share, with the task's own ``target_z``.

    Source: a 20 x 35 cm region of the table in front of the right arm, yaw +-0.5 rad. Target:
    the real set-up's vase range (docs/design.md section 3) x -0.15..0.46, y -0.70..-0.55 m, tilt
    30..45 deg, and a tilt azimuth of +-20 deg around "leaning towards the right arm".
    """
    return SituationRanges(
        source_x=Range(0.40, 0.60),
        source_y=Range(-0.20, 0.15),
        source_yaw=Range(-0.5, 0.5),
        target_x=Range(-0.15, 0.46),
        target_y=Range(-0.70, -0.55),
        target_z=target_z,
        target_tilt=Range(math.radians(30.0), math.radians(45.0)),
        target_yaw=Range(-0.35, 0.35),
    )


def ring_of_boxes(
    name: str,
    inner_radius: float,
    outer_radius: float,
    z_low: float,
    z_high: float,
    n: int,
    rgba: tuple[float, float, float, float],
    mass: float,
) -> list[GeomDef]:
    """A tube of ``n`` boxes around the z axis; box ``k`` is centred at angle ``2 pi k / n``.

    The boxes' tangential width ``2 r_out tan(pi / n)`` closes the outer surface; they overlap
    towards the inside (same body, no self-contact). ``mass`` is the tube's total mass.
    """
    if not 0 < inner_radius < outer_radius or n < 6:
        raise ValueError("ring_of_boxes needs 0 < inner_radius < outer_radius and n >= 6.")
    half_t = (outer_radius - inner_radius) / 2
    half_w = outer_radius * math.tan(math.pi / n)
    half_h = (z_high - z_low) / 2
    r_mid = (outer_radius + inner_radius) / 2
    geoms = []
    for k in range(n):
        a = 2 * math.pi * k / n
        geoms.append(
            GeomDef(
                name=f"{name}{k}",
                type="box",
                size=(half_t, half_w, half_h),
                pos=(r_mid * math.cos(a), r_mid * math.sin(a), (z_low + z_high) / 2),
                quat=quat_z(a),
                rgba=rgba,
                mass=mass / n,
            )
        )
    return geoms


def side_grasp(approach_yaw: float, axis_sign: float) -> NDArray[np.float64]:
    """TCP rotation (3, 3) in the object frame for a grasp from the side.

    The TCP z axis (approach) is horizontal at azimuth ``approach_yaw`` in the object frame, the
    TCP x axis is ``axis_sign`` times the object's z axis, so the fingers (TCP y) close across
    the object.
    """
    z_tcp = np.array([math.cos(approach_yaw), math.sin(approach_yaw), 0.0])
    x_tcp = np.array([0.0, 0.0, axis_sign])
    y_tcp = np.cross(z_tcp, x_tcp)
    return np.column_stack([x_tcp, y_tcp, z_tcp])


def left_hand_mount(grip_depth: float) -> Frame:
    """The left TCP in the target container frame: on the axis ``grip_depth`` below the opening,
    approaching along the container's +y (from the left arm's side at yaw 0), fingers closing
    along the container's x axis, TCP x along the container axis."""
    R = np.column_stack([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return frame_from(R, [0.0, 0.0, -grip_depth])


__all__ = [
    "AnyTaskConfig",
    "GeomDef",
    "Range",
    "SituationRanges",
    "TaskConfig",
    "add_geoms",
    "frame_from",
    "grasp_approach_yaw",
    "left_hand_mount",
    "minimal_rotation",
    "quat_z",
    "ring_of_boxes",
    "rot_x",
    "rot_z",
    "side_grasp",
    "situation_ranges",
    "source_frame",
    "target_frame",
]
