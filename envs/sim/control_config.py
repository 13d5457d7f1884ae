"""The right-arm controller's settings: rates, joint gains, IK weights and reach tolerances.

The values and why they were chosen are in ``envs.sim.control``'s docstring (the two loops, the
gains, the IK reachability rule); the Panda's joint speed and torque limits are Franka's
published ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PANDA_VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
"""Franka's published joint speed limits, rad/s."""

PANDA_TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
"""Franka's published joint torque limits, N m."""


@dataclass(frozen=True)
class ControlConfig:
    """Rates, gains and IK weights of the right-arm controller (see ``envs.sim.control``).

    Attributes:
        control_dt: Control tick (IK) period, s. Rounded to a whole number of physics steps.
        stiffness: (7,) joint stiffness K, N m/rad.
        damping: (7,) joint damping D, N m s/rad.
        torque_limits: (7,) torque clip, N m.
        position_cost: FrameTask position cost.
        orientation_cost: FrameTask orientation cost (per rad, against 1 per metre).
        posture_cost: PostureTask cost (small: it only resolves redundancy).
        ik_damping: Levenberg-Marquardt damping of the IK QP.
        velocity_scale: Fraction of the published joint speed limits used by the IK.
        ik_position_tolerance: IK error (m) above which the arm "cannot follow" the plan.
        ik_orientation_tolerance: IK error (rad) above which the arm "cannot follow" it.
        ik_grace_s: How long the IK may not reach before the trial counts ``ik_failed``, s.
    """

    control_dt: float = 0.01
    stiffness: tuple[float, ...] = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
    damping: tuple[float, ...] = (50.0, 50.0, 50.0, 50.0, 20.0, 15.0, 8.0)
    torque_limits: tuple[float, ...] = tuple(PANDA_TORQUE_LIMITS.tolist())
    position_cost: float = 1.0
    orientation_cost: float = 0.5
    posture_cost: float = 1e-3
    ik_damping: float = 1e-6
    velocity_scale: float = 1.0
    ik_position_tolerance: float = 0.05
    ik_orientation_tolerance: float = 0.5
    ik_grace_s: float = 0.5

    def __post_init__(self) -> None:
        if not (np.isfinite(self.control_dt) and self.control_dt > 0):
            raise ValueError(
                f"control_dt must be a positive number of seconds, got {self.control_dt}."
            )
        for name in ("stiffness", "damping", "torque_limits"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (7,) or np.any(arr < 0) or not np.all(np.isfinite(arr)):
                raise ValueError(
                    f"{name} must be 7 finite non-negative numbers, got {arr.tolist()}."
                )
