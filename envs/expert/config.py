"""The scripted expert's settings: its nominal plan geometry and timing, and its variability.

Each task's own settings (:data:`EXPERT` in ``envs/tasks/<task>.py``) are an
:class:`ExpertConfig`; ``envs.expert.planner`` plans with them, ``envs.expert.check`` checks the plans
and ``envs.expert.run`` records the demos.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fwmg.frames import Frame


@dataclass(frozen=True)
class ExpertNoise:
    """Ranges of the expert's variability (uniform unless said otherwise).

    Attributes:
        grasp_shift: Shift of the grasp along the object axis (source z), metres, +- this.
        via_point_std: Standard deviation of the Gaussian offset of each free via-point, m.
        lift_extra: Extra lift along the source axis, metres, in [0, this].
        preplace_extra: Extra pre-placement distance along the target axis, in [0, this].
        path_height: Extra height of the carry curve's control points, metres, in [0, this].
        speed_scale: Range (lo, hi) multiplying the nominal speed and rotation rate.
        dwell_scale: Range (lo, hi) multiplying the dwell times.
    """

    grasp_shift: float = 0.004
    via_point_std: float = 0.004
    lift_extra: float = 0.03
    preplace_extra: float = 0.03
    path_height: float = 0.08
    speed_scale: tuple[float, float] = (0.8, 1.2)
    dwell_scale: tuple[float, float] = (0.85, 1.25)


@dataclass(frozen=True)
class ExpertConfig:
    """Nominal geometry and timing of the expert's plan (see the module docstring).

    Attributes:
        approach_distance: Back-off of the pre-grasp pose along the tool's -z axis, m.
        grasp_offset: Shift of the grasp from ``env.grasp_pose()`` along the source axis, m
            (negative: lower, nearer the object's centre of mass, so that gravity twists the
            object less in the grasp when it is tilted).
        clearance: Distance of the object's lowest point beyond the container opening at the
            end of the lift and at the pre-placement pose, m.
        place_height: Height above the resting placement at which the object is released, m.
        carry_handle: Length of the carry curve's tangents along the two axes, m.
        carry_min_radius: Least horizontal distance of the carry's midpoint from the right
            arm's base (plus up to 5 cm at random), m, or None (no such rule): the
            ``base-avoiding`` style's world-fixed detour.
        speed: Nominal peak TCP speed, m/s.
        rotation_rate: Nominal peak rotation rate, rad/s.
        grasp_dwell_s: Hold after closing the gripper, s.
        release_dwell_s: Hold after opening the gripper, s.
        withdraw_distance: After the release, the open hand slides out along the target axis
            by this much (times 1 to 1.3 at random), m, before the trial's own retreat.
        dt: Spacing of the plan's knots, s.
        grasp_rotations: Grasp sides to try, in order: rad about the object axis from the
            preferred side, ``env.grasp_pose()``'s
            (``envs.sim.poses.grasp_approach_yaw``); multiples of 22.5 degrees suit
            both objects (the roller is a ring of 16 faces).
        ik_tolerance: Largest IK error (``envs.expert.check.check_plan``, m) of an acceptable plan.
        noise: Ranges of the variability.
        over_height: In a task with an obstacle: height of the carry's over-point above the
            obstacle frame's origin, along its z axis, m (plus up to ``noise.path_height``).
    """

    approach_distance: float = 0.08
    grasp_offset: float = 0.0
    clearance: float = 0.03
    place_height: float = 0.005
    carry_handle: float = 0.12
    carry_min_radius: float | None = None
    speed: float = 0.3
    rotation_rate: float = 1.0
    grasp_dwell_s: float = 0.6
    release_dwell_s: float = 0.6
    withdraw_distance: float = 0.0
    dt: float = 0.01
    grasp_rotations: tuple[float, ...] = tuple(
        np.radians([0.0, *(sign * 22.5 * k for k in range(1, 8) for sign in (1, -1)), 180.0])
    )
    ik_tolerance: float = 0.008
    noise: ExpertNoise = field(default_factory=ExpertNoise)
    over_height: float = 0.3


@dataclass(frozen=True)
class PourPoses:
    """A pouring task's poses of the TCP (world), for ``envs.expert_pour.plan_pour``: each
    task module with a ``pour_poses(source, target, grasp, rng) -> PourPoses`` is demonstrated
    by pouring.

    Attributes:
        carry: (3, 3) TCP orientation while carrying (the object upright).
        pre_pour: TCP pose before and after the tilt.
        pour: TCP pose at the pour.
    """

    carry: NDArray[np.float64]
    pre_pour: Frame
    pour: Frame
