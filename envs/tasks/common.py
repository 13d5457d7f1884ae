"""What both tasks share: situation ranges as named boxes, primitive geometry, frame helpers.

Container frame ``C`` (frame 1 for the source, frame 2 for the target): origin at the centre of
the container's opening (vase mouth) or tip (holder rod), z axis along the container's axis
pointing out of the opening / up the rod. Source and target containers of a task are identical,
so the carried object rests in the target exactly as it rests in the source, in ``C``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.frames import Frame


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


def situation_ranges(target_z: Range) -> SituationRanges:
    """The ranges both tasks share, with the task's own ``target_z``.

    Source: a 20 x 35 cm region of the table in front of the right arm, yaw +-0.5 rad. Target:
    the real set-up's vase range (DESIGN.md section 3) x -0.15..0.46, y -0.70..-0.55 m, tilt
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


@dataclass(frozen=True)
class TaskConfig:
    """Timesteps and horizon (s) every task shares; each task's config dataclass extends it with
    its geometry and situation ranges."""

    physics_dt: float = 0.002
    control_dt: float = 0.01
    horizon_s: float = 30.0


class AnyTaskConfig(Protocol):
    """What task-generic code reads from a task's config (every task's config dataclass has it):
    the :class:`TaskConfig` timesteps, the situation ranges and the geometry the scene, the
    sampler and the expert use (m). Read-only, as the configs are frozen."""

    @property
    def physics_dt(self) -> float: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def horizon_s(self) -> float: ...
    @property
    def ranges(self) -> SituationRanges: ...
    @property
    def grasp_axis_sign(self) -> float: ...
    @property
    def opening_height(self) -> float: ...
    @property
    def exit_depth(self) -> float: ...
    @property
    def left_grip_depth(self) -> float: ...
    @property
    def left_gripper_width(self) -> float: ...
    @property
    def object_width(self) -> float: ...


@dataclass(frozen=True)
class GeomDef:
    """One primitive geom of an object, in the object's (or container's) frame."""

    name: str
    type: str  # "box" | "cylinder" | "capsule" | "sphere" | "ellipsoid"
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    mass: float = 0.0
    collide: bool = True
    friction: tuple[float, float, float] = (0.8, 0.005, 0.0001)
    extra: dict[str, float] = field(default_factory=dict)


_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
}

OBJECT_SOLREF = (0.004, 1.0)
OBJECT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
"""Stiff contacts (time constant 2 physics steps, narrow impedance width): resting objects sink
by well under a millimetre. No contact margin: with a margin MuJoCo holds resting objects at
``dist = margin`` (they would float); thin walls are handled by multi-point convex collision
(``multiccd``, on by default) at the 2 ms step."""


def add_geoms(body: mujoco.MjsBody, prefix: str, geoms: list[GeomDef]) -> None:
    """Add ``geoms`` to ``body``; collision geoms get ``mass``, visual ones none."""
    for g in geoms:
        geom = body.add_geom(
            name=f"{prefix}{g.name}",
            type=_GEOM_TYPES[g.type],
            size=list(g.size) + [0.0] * (3 - len(g.size)),
            pos=list(g.pos),
            quat=list(g.quat),
            rgba=list(g.rgba),
            friction=list(g.friction),
        )
        if g.collide:
            geom.mass = g.mass
            geom.solref = list(OBJECT_SOLREF)
            geom.solimp = list(OBJECT_SOLIMP)
            geom.condim = 4
            geom.group = 3 if g.rgba[3] == 0.0 else 0
        else:
            geom.contype = 0
            geom.conaffinity = 0
            geom.mass = 0.0
            geom.group = 2
        for key, value in g.extra.items():
            setattr(geom, key, value)


def rot_z(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def quat_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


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


def frame_from(rotation: ArrayLike, position: ArrayLike) -> Frame:
    return Frame(np.asarray(rotation, dtype=np.float64), np.asarray(position, dtype=np.float64))


def source_frame(x: float, y: float, yaw: float, opening_height: float) -> Frame:
    """Frame 1 in the world: the container stands on the table at (x, y), rotated by yaw."""
    return frame_from(rot_z(yaw), [x, y, opening_height])


def target_frame(position: ArrayLike, tilt: float, yaw: float) -> Frame:
    """Frame 2 in the world: ``A = Rz(yaw) Rx(-tilt)``, so at yaw 0 the axis leans to +y."""
    return frame_from(rot_z(yaw) @ rot_x(-tilt), position)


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


GRASP_YAW_STEP = math.pi / 8
"""Grasp approach azimuths are multiples of 22.5 deg: the roller's 16 ring faces."""


def grasp_approach_yaw(source: Frame, target: Frame, grasp_point: ArrayLike) -> float:
    """Approach azimuth (rad, in the source frame, a multiple of :data:`GRASP_YAW_STEP`) of the
    side grasp for carrying the object from ``source`` to ``target``.

    The approach (TCP z) lies along the axis the object is tilted about on the way,
    ``z_s x z_t``, on the side facing away from the right arm's base. The object then turns in
    the plane of the fingers, where the pads hold it by their normal force; about any other axis
    gravity twists a long object against the pads' friction. It also keeps the right hand on
    the far side of the container from the left hand, which grips the target from the side the
    container leans away from.
    """
    z_s, z_t = source.A[:, 2], target.A[:, 2]
    tilt_axis = np.cross(z_s, z_t)
    p = np.asarray(grasp_point, dtype=np.float64)
    outward = np.array([p[0], p[1], 0.0])
    if np.linalg.norm(tilt_axis) < 1e-9:
        wanted = outward
    else:
        wanted = tilt_axis if tilt_axis @ outward >= 0 else -tilt_axis
    local = source.A.T @ wanted
    yaw = math.atan2(local[1], local[0])
    return float(round(yaw / GRASP_YAW_STEP) * GRASP_YAW_STEP)


def left_hand_mount(grip_depth: float) -> Frame:
    """The left TCP in the target container frame: on the axis ``grip_depth`` below the opening,
    approaching along the container's +y (from the left arm's side at yaw 0), fingers closing
    along the container's x axis, TCP x along the container axis."""
    R = np.column_stack([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return frame_from(R, [0.0, 0.0, -grip_depth])


def minimal_rotation(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The smallest rotation (3, 3) taking unit vector ``a`` onto unit vector ``b`` (Rodrigues)."""
    a_u = np.asarray(a, dtype=np.float64) / np.linalg.norm(a)
    b_u = np.asarray(b, dtype=np.float64) / np.linalg.norm(b)
    v = np.cross(a_u, b_u)
    c = float(a_u @ b_u)
    if c < -1.0 + 1e-12:
        raise ValueError("minimal_rotation is undefined for opposite vectors.")
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)
