"""A situation: where the source container stands and where the left hand holds the target.

All in the right arm's base frame (= world), metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from envs.errors import SituationError
from envs.target_motion import TargetMotion


def _floats(value: Any, n: int, name: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise SituationError(f"Situation.{name} must be {n} numbers, got {value!r}.") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise SituationError(f"Situation.{name} must be {n} finite numbers, got {value!r}.")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Situation:
    """One situation of a task.

    Attributes:
        task: Registered task name.
        source_xy_yaw: (3,) source container position on the table (x, y) in m and its yaw in rad.
        target_position: (3,) target frame origin (opening of the container in the left hand), m.
        target_tilt: Angle of the target container axis from the vertical, rad.
        target_yaw: Azimuth of the tilt (0: the opening leans towards +y), rad.
        left_q: (7,) left arm joint configuration that holds the target there (mink IK), rad.
        motion: How the left arm moves the target during the transport (the ``moving``
            scenario, ``envs.target_motion``), or None: the target stays where it is.
        obstacle: (4,) pose of the task's obstacle (x, y, z of its frame origin in m, yaw about
            the vertical in rad), for tasks with an obstacle (``obstacle_geoms`` in the task
            module); None for the others.
    """

    task: str
    source_xy_yaw: tuple[float, float, float]
    target_position: tuple[float, float, float]
    target_tilt: float
    target_yaw: float
    left_q: tuple[float, ...]
    motion: TargetMotion | None = None
    obstacle: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.task, str) or not self.task:
            raise SituationError(f"Situation.task must be a task name, got {self.task!r}.")
        object.__setattr__(self, "source_xy_yaw", _floats(self.source_xy_yaw, 3, "source_xy_yaw"))
        object.__setattr__(
            self, "target_position", _floats(self.target_position, 3, "target_position")
        )
        object.__setattr__(self, "left_q", _floats(self.left_q, 7, "left_q"))
        for name in ("target_tilt", "target_yaw"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SituationError(f"Situation.{name} must be a finite number, got {value!r}.")
            object.__setattr__(self, name, float(value))
        if self.obstacle is not None:
            object.__setattr__(self, "obstacle", _floats(self.obstacle, 4, "obstacle"))
        if self.motion is not None and not isinstance(self.motion, TargetMotion):
            raise SituationError(
                f"Situation.motion must be a TargetMotion or None, got {type(self.motion).__name__}."
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (lists of floats); ``motion`` only when there is one."""
        out: dict[str, Any] = {
            "task": self.task,
            "source_xy_yaw": list(self.source_xy_yaw),
            "target_position": list(self.target_position),
            "target_tilt": self.target_tilt,
            "target_yaw": self.target_yaw,
            "left_q": list(self.left_q),
        }
        if self.motion is not None:  # static situations keep their dicts (and identities)
            out["motion"] = self.motion.to_dict()
        if self.obstacle is not None:  # so do the tasks without an obstacle
            out["obstacle"] = list(self.obstacle)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Situation:
        keys = ("task", "source_xy_yaw", "target_position", "target_tilt", "target_yaw", "left_q")
        if not isinstance(data, dict):
            raise SituationError(f"A situation dict is needed, got {type(data).__name__}.")
        missing = [k for k in keys if k not in data]
        extra = sorted(set(data) - set(keys) - {"motion", "obstacle"})
        if missing or extra:
            raise SituationError(
                f"Situation dict needs exactly the keys {list(keys)} (and optionally "
                f"'motion', 'obstacle'); missing {missing}, unexpected {extra}."
            )
        motion = data.get("motion")
        return cls(
            **{k: data[k] for k in keys},
            motion=None if motion is None else TargetMotion.from_dict(motion),
            obstacle=data.get("obstacle"),
        )
