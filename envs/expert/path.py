"""The expert's path building blocks: cubic Bezier curves, straight lines, and the timed knots
of a plan accumulated segment by segment (min-jerk in arc length, slerped orientations), for
``envs.expert.planner`` and ``envs.expert.pour``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from envs.sim.plan import Plan, min_jerk, quaternion_angle, slerp

Vec = NDArray[np.float64]


def bezier(P: Vec, u: Vec) -> Vec:
    """Cubic Bezier curve with control points P (4, 3) at parameters u (M,) -> (M, 3)."""
    u = u[:, None]
    return np.asarray(
        (1 - u) ** 3 * P[0] + 3 * (1 - u) ** 2 * u * P[1] + 3 * (1 - u) * u**2 * P[2] + u**3 * P[3]
    )


@dataclass
class Builder:
    """Accumulates timed knots segment by segment."""

    dt: float
    time: list[float] = field(default_factory=list)
    pos: list[Vec] = field(default_factory=list)
    quat: list[Vec] = field(default_factory=list)
    grip: list[float] = field(default_factory=list)

    @property
    def t(self) -> float:
        return self.time[-1] if self.time else 0.0

    def start(self, p: Vec, q: Vec, g: float) -> None:
        self.time.append(0.0)
        self.pos.append(p)
        self.quat.append(q)
        self.grip.append(g)

    def move(
        self,
        curve: Callable[[Vec], Vec],
        q0: Vec,
        q1: Vec,
        speed: float,
        rotation_rate: float,
        rotation_end: float = 1.0,
    ) -> None:
        """Min-jerk in arc length along ``curve(u)``, u in [0, 1]; slerp q0 -> q1.

        The orientation completes its slerp at fraction ``rotation_end`` of the arc length.
        """
        u_dense = np.linspace(0.0, 1.0, 401)
        pts = curve(u_dense)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        length = float(arc[-1])
        angle = float(quaternion_angle(q0, q1))
        duration = max(1.875 * length / speed, 1.875 * angle / rotation_rate, 0.2)
        n = max(2, int(np.ceil(duration / self.dt)) + 1)
        s = min_jerk(np.linspace(0.0, 1.0, n))[1:]
        u = np.interp(s * length, arc, u_dense) if length > 0 else s
        s_rot = np.clip(s / rotation_end, 0.0, 1.0)
        quats = slerp(np.repeat(q0[None], len(s), 0), np.repeat(q1[None], len(s), 0), s_rot)
        t0 = self.t
        self.time.extend(t0 + np.linspace(0.0, duration, n)[1:])
        self.pos.extend(curve(u))
        self.quat.extend(quats)
        self.grip.extend([self.grip[-1]] * len(s))

    def dwell(self, duration: float, g: float) -> float:
        """Hold the current pose for ``duration`` with command ``g``; return the event time."""
        t_event = self.t + self.dt
        for t in (t_event, self.t + duration):
            self.time.append(t)
            self.pos.append(self.pos[-1])
            self.quat.append(self.quat[-1])
            self.grip.append(g)
        return t_event

    def plan(self, time_scale: float = 1.0) -> Plan:
        return Plan(
            positions=np.array(self.pos),
            orientations=np.array(self.quat),
            gripper=np.array(self.grip),
            time=np.array(self.time) * time_scale,
        )


def line(a: Vec, b: Vec) -> Callable[[Vec], Vec]:
    return lambda u: np.asarray(a + u[:, None] * (b - a))


def curve(P: Vec) -> Callable[[Vec], Vec]:
    return lambda u: bezier(P, u)
