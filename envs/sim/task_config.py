"""What the simulation reads from a task's config: the situation ranges, the timesteps and the
geometry numbers (:class:`AnyTaskConfig`), and the base every task's config extends
(:class:`TaskConfig`). Each task's own config dataclass lives in its module, ``envs/tasks/``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Range:
    """A closed interval ``[low, high]``."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"Range needs finite low <= high, got [{self.low}, {self.high}].")

    def contains(self, value: float, tol: float = 1e-9) -> bool:
        return self.low - tol <= value <= self.high + tol

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def __str__(self) -> str:
        return f"[{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class SituationRanges:
    """The box situations are sampled from (right base frame, metres and radians).

    Attributes:
        source_x, source_y: Source container position on the table (its axis), m.
        source_yaw: Source container rotation about the vertical, rad.
        target_x, target_y, target_z: Target frame origin (opening of the container in the
            left hand), m.
        target_tilt: Angle between the target container axis and the vertical, rad.
        target_yaw: Azimuth of the tilt: at 0 the opening leans towards +y (towards the right
            arm), rad.
    """

    source_x: Range
    source_y: Range
    source_yaw: Range
    target_x: Range
    target_y: Range
    target_z: Range
    target_tilt: Range
    target_yaw: Range

    def named(self) -> dict[str, Range]:
        return {
            "source_x": self.source_x,
            "source_y": self.source_y,
            "source_yaw": self.source_yaw,
            "target_x": self.target_x,
            "target_y": self.target_y,
            "target_z": self.target_z,
            "target_tilt": self.target_tilt,
            "target_yaw": self.target_yaw,
        }


@dataclass(frozen=True)
class TaskConfig:
    """Timesteps and horizon (s) every task shares; each task's config dataclass extends it with
    its geometry and situation ranges."""

    physics_dt: float = 0.002
    control_dt: float = 0.01
    horizon_s: float = 30.0


class AnyTaskConfig(Protocol):
    """What task-generic code reads from a task's config (every task's config dataclass has it):
    the :class:`TaskConfig` timesteps, the situation ranges, and (m) the opening's height above
    the container's base (``envs.validation``), the left gripper's opening on the target
    (``envs.sim.task_env``) and the width across the grasped object (``envs.sampling``,
    ``envs.target_motion``). Read-only, as the configs are frozen; whatever else a config holds
    is the task module's own."""

    @property
    def physics_dt(self) -> float: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def horizon_s(self) -> float: ...
    @property
    def ranges(self) -> SituationRanges: ...
    @property
    def opening_height(self) -> float: ...
    @property
    def left_gripper_width(self) -> float: ...
    @property
    def object_width(self) -> float: ...
