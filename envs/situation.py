"""A situation: where the source container stands and where the left hand holds the target, and
how the left arm moves the target during the transport in the moving scenario
(:class:`TargetMotion`; its validity and sampling: ``envs.target_motion``).

All in the right arm's base frame (= world), metres and radians. Value types only: this module
imports nothing of the simulation, so every other module can import it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.errors import SituationError


def _floats(value: Any, n: int, name: str) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats; ``name`` (``Class.field``) names it in the error."""
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise SituationError(f"{name} must be {n} numbers, got {value!r}.") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise SituationError(f"{name} must be {n} finite numbers, got {value!r}.")
    return tuple(float(v) for v in arr)


def _min_jerk(s: float) -> float:
    """``envs.sim.plan.min_jerk`` for one Python float (numpy's array power rounds differently in
    the last bit, and the stored moving-target trials depend on these bits)."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def min_jerk_rate(s: float) -> float:
    """``d/ds (10 s^3 - 15 s^4 + 6 s^5)`` on [0, 1] (0 outside)."""
    if s <= 0.0 or s >= 1.0:
        return 0.0
    return 30.0 * s * s * (1.0 - s) ** 2


@dataclass(frozen=True)
class TargetMotion:
    """The left arm's move of the target container (``envs.target_motion``: when it is valid,
    how it is drawn).

    Attributes:
        target_position: (3,) frame 2 origin at the second pose, m.
        target_tilt: Tilt of the container axis at the second pose, rad.
        target_yaw: Azimuth of that tilt, rad.
        left_q: (7,) left arm configuration holding the container at the second pose, rad.
        delay_s: Start of the motion after the grasp, s.
        duration_s: Duration of the motion, s.
    """

    target_position: tuple[float, float, float]
    target_tilt: float
    target_yaw: float
    left_q: tuple[float, ...]
    delay_s: float
    duration_s: float

    FIELDS = ("target_position", "target_tilt", "target_yaw", "left_q", "delay_s", "duration_s")

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "target_position",
            _floats(self.target_position, 3, "TargetMotion.target_position"),
        )
        object.__setattr__(self, "left_q", _floats(self.left_q, 7, "TargetMotion.left_q"))
        for name in ("target_tilt", "target_yaw", "delay_s", "duration_s"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SituationError(f"TargetMotion.{name} must be a finite number, got {value!r}.")
            object.__setattr__(self, name, float(value))
        if self.delay_s < 0.0 or self.duration_s <= 0.0:
            raise SituationError(
                f"TargetMotion needs delay_s >= 0 and duration_s > 0, got {self.delay_s} and "
                f"{self.duration_s}."
            )

    def to_dict(self) -> dict[str, Any]:
        return {
            "target_position": list(self.target_position),
            "target_tilt": self.target_tilt,
            "target_yaw": self.target_yaw,
            "left_q": list(self.left_q),
            "delay_s": self.delay_s,
            "duration_s": self.duration_s,
        }

    @classmethod
    def from_dict(cls, data: Any) -> TargetMotion:
        if not isinstance(data, dict):
            raise SituationError(f"A target motion dict is needed, got {type(data).__name__}.")
        missing = [k for k in cls.FIELDS if k not in data]
        extra = sorted(set(data) - set(cls.FIELDS))
        if missing or extra:
            raise SituationError(
                f"Target motion dict needs exactly the keys {list(cls.FIELDS)}; "
                f"missing {missing}, unexpected {extra}."
            )
        return cls(**{k: data[k] for k in cls.FIELDS})

    def fraction(self, since_grasp: float) -> float:
        """Fraction s in [0, 1] of the motion's time elapsed ``since_grasp`` seconds after the
        grasp."""
        return min(max((since_grasp - self.delay_s) / self.duration_s, 0.0), 1.0)

    def left_command(
        self, q_start: NDArray[np.float64], since_grasp: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The left arm's joint target and its rate (7,), (7,) ``since_grasp`` s after the grasp,
        starting from ``q_start`` (the situation's ``left_q``)."""
        s = self.fraction(since_grasp)
        dq = np.asarray(self.left_q) - q_start
        return q_start + _min_jerk(s) * dq, (min_jerk_rate(s) / self.duration_s) * dq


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
        object.__setattr__(
            self, "source_xy_yaw", _floats(self.source_xy_yaw, 3, "Situation.source_xy_yaw")
        )
        object.__setattr__(
            self, "target_position", _floats(self.target_position, 3, "Situation.target_position")
        )
        object.__setattr__(self, "left_q", _floats(self.left_q, 7, "Situation.left_q"))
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
