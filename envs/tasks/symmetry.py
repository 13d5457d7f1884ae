"""Rotational symmetries of a task's bodies about their axes: task knowledge for the plan rules.

A container standing on the table and the object resting in it look the same after some
rotations about the container's axis (frame 1's z): the vase (a ring of 16 wall boxes), the
holder (a square base and a round rod), the stem (round, with a square stem weight) and the
roller (a ring of 16 faces on four feet). The frame a situation gives such a body is then one
of a set of equivalent frames, ``frame @ Rz(k * step)``, and its yaw carries no physical
meaning: ``experiments.plan_rules`` chooses among the equivalent frames for every method alike.

Each task module declares its :data:`SYMMETRY` (a :class:`TaskSymmetry`); ``tests`` check the
declaration against the geometry (every collision geom maps onto one of the same shape).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fwmg.frames import Frame


@dataclass(frozen=True)
class AxialSymmetry:
    """A body's rotational symmetry about its frame's z axis.

    Attributes:
        order: The body looks the same after a rotation by ``2 pi / order`` (and its
            multiples); None: after any rotation (a body of revolution).
        why: What in the geometry sets the order (for the reader).
    """

    order: int | None
    why: str = ""

    def __post_init__(self) -> None:
        if self.order is not None and (not isinstance(self.order, int) or self.order < 1):
            raise ValueError(
                f"AxialSymmetry.order must be a positive int or None, got {self.order!r}."
            )


def combined(*bodies: AxialSymmetry) -> AxialSymmetry:
    """The symmetry of bodies together (a rotation must map each one onto itself): the order
    is the gcd of the finite orders, None when every body is a body of revolution."""
    orders = [b.order for b in bodies if b.order is not None]
    if not orders:
        return AxialSymmetry(None, "bodies of revolution")
    return AxialSymmetry(math.gcd(*orders), " and ".join(b.why for b in bodies if b.why))


@dataclass(frozen=True)
class TaskSymmetry:
    """The symmetries a task module declares.

    Attributes:
        container: Each container (source and target are the same shape), about its axis.
        object: The carried object, about its axis (the container's axis when it rests in it).

    The target's frame is not varied: the left hand holds the target at a fixed pose in that
    frame (``left_tcp_in_container``), so the target with the hand holding it has no symmetry.
    """

    container: AxialSymmetry
    object: AxialSymmetry

    @property
    def source(self) -> AxialSymmetry:
        """The source container with the object resting in it (what the reach sees)."""
        return combined(self.container, self.object)


def source_yaw_step(symmetry: TaskSymmetry) -> float:
    """Smallest rotation (rad) about the source axis that maps the source body onto itself;
    0.0 for a body of revolution (every rotation does)."""
    order = symmetry.source.order
    return 0.0 if order is None else 2.0 * math.pi / order


def rotated_about_axis(frame: Frame, angle: float) -> Frame:
    """``frame`` turned by ``angle`` (rad) about its own z axis: ``A Rz(angle)``, same origin."""
    c, s = math.cos(angle), math.sin(angle)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return Frame(frame.A @ rz, frame.b.copy())
