"""What pouring tasks share: the cup's orientations on the way to a bowl and at the pour, both
set in the bowl's frame, and the test of which points lie in a cylinder (a ball in a cup or a
bowl). Frames as ``envs.tasks.common``'s; a cup frame has its origin at the centre of the cup's
bottom face and z up its axis, a bowl frame its origin at the centre of the rim and z up its
axis (its x axis horizontal, ``envs.tasks.common.target_frame``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.expert.config import PourPoses
from envs.sim.geoms import GeomDef, add_geoms
from envs.sim.poses import rot_z
from envs.sim.success import site_frame
from envs.tasks.common import ring_of_boxes
from fwmg.frames import Frame

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds


class PouringGeometry(Protocol):
    """What the ball tests read from a pouring task's config (m)."""

    @property
    def cup_height(self) -> float: ...
    @property
    def cup_inner_radius(self) -> float: ...
    @property
    def ball_radius(self) -> float: ...
    @property
    def bowl_inner_radius(self) -> float: ...
    @property
    def bowl_depth(self) -> float: ...


def axis_rotation(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """(3, 3) rotation by ``angle`` (rad) about ``axis`` (3,) (Rodrigues)."""
    k = axis / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K)


def upright_cup(
    bowl: Frame, cup: Frame, tcp_in_cup: Frame, flip: bool = False
) -> NDArray[np.float64]:
    """(3, 3) the cup's orientation carried to the bowl: ``cup`` (upright) turned about the
    vertical so that the tool's approach axis (z) lies along the bowl's x axis (either sign:
    the nearer turn, or with ``flip`` the farther): the pour is then a turn about the approach
    axis, the wrist's last joint, one way or, flipped, the other (room before its limit)."""
    z_tool = (cup.A @ tcp_in_cup.A)[:, 2]
    x_bowl = bowl.A[:, 0]
    turns = sorted(
        (
            math.atan2(np.cross(z_tool, target)[2], float(z_tool[:2] @ target[:2]))
            for target in (x_bowl, -x_bowl)
        ),
        key=abs,
    )
    return np.asarray(rot_z(turns[int(flip)]) @ cup.A)


def pour_cup_pose(
    bowl: Frame,
    upright: NDArray[np.float64],
    angle: float,
    mouth_in_bowl: NDArray[np.float64],
    cup_height: float,
) -> Frame:
    """The cup's pose (world) at the pour: ``upright`` (3, 3) turned about the bowl's x axis
    until the cup's axis makes ``angle`` (rad) with the bowl's, mouth towards the bowl's -y,
    the centre of the mouth (``cup_height`` up the cup's axis) at ``mouth_in_bowl`` (3,)."""
    local = bowl.A.T @ upright[:, 2]
    now = math.atan2(-local[1], local[2])  # the axis's angle from the bowl's z towards -y
    A = axis_rotation(bowl.A[:, 0], angle - now) @ upright
    mouth = bowl.to_world(np.asarray(mouth_in_bowl)[None])[0]
    return Frame(A, mouth - cup_height * A[:, 2])


def pouring_poses(
    bowl: Frame,
    cup: Frame,
    grasp: Frame,
    angle: float,
    mouth_in_bowl: NDArray[np.float64],
    prepour_in_bowl: NDArray[np.float64],
    cup_height: float,
    flip: bool = False,
) -> PourPoses:
    """The TCP's pouring poses (world) for a cup at ``cup`` grasped at ``grasp``: carried
    upright (:func:`upright_cup`, ``flip`` as there), poured (:func:`pour_cup_pose` at
    ``angle``), and before and after the tilt ``prepour_in_bowl`` (bowl frame) off the pour,
    upright."""
    tcp_in_cup = grasp.relative_to(cup)
    upright = upright_cup(bowl, cup, tcp_in_cup, flip)
    pour = pour_cup_pose(bowl, upright, angle, mouth_in_bowl, cup_height).compose(tcp_in_cup)
    carry = upright @ tcp_in_cup.A
    return PourPoses(
        carry=carry, pre_pour=Frame(carry, pour.b + bowl.A @ prepour_in_bowl), pour=pour
    )


def in_cylinder(
    frame: tuple[NDArray[np.float64], NDArray[np.float64]],
    points: NDArray[np.float64],
    radius: float,
    z_low: float,
    z_high: float,
) -> NDArray[np.bool_]:
    """(n,) whether each point (world, (n, 3)) lies in the cylinder about the z axis of
    ``frame`` (origin (3,), rotation (3, 3)) of ``radius`` between heights ``z_low`` and
    ``z_high`` (m)."""
    b, A = frame
    local = (points - b) @ A
    r = np.hypot(local[:, 0], local[:, 1])
    return np.asarray((r < radius) & (local[:, 2] > z_low) & (local[:, 2] < z_high))


def vessel_geoms(
    inner_radius: float,
    wall: float,
    z_base: float,
    z_rim: float,
    bottom: float,
    segments: int,
    rgba: tuple[float, float, float, float],
    mass: float,
    wall_share: float = 0.8,
) -> list[GeomDef]:
    """An open vessel about the z axis (m, kg): a wall of ``segments`` boxes from ``z_base`` up
    to the rim at ``z_rim``, and a bottom disc ``bottom`` thick inside it at its base (its
    floor at ``z_base + bottom``); ``wall_share`` of ``mass`` in the wall."""
    geoms = ring_of_boxes(
        "wall",
        inner_radius,
        inner_radius + wall,
        z_base,
        z_rim,
        segments,
        rgba,
        mass * wall_share,
    )
    geoms.append(
        GeomDef(
            name="bottom",
            type="cylinder",
            size=(inner_radius + 0.001, bottom / 2),
            pos=(0.0, 0.0, z_base + bottom / 2),
            rgba=rgba,
            mass=mass * (1.0 - wall_share),
        )
    )
    return geoms


def flared_lining(
    rim_radius: float,
    floor_radius: float,
    z_floor: float,
    z_rim: float,
    thickness: float,
    segments: int,
    rgba: tuple[float, float, float, float],
    mass: float,
) -> list[GeomDef]:
    """The conical inside of a vessel about the z axis (m, kg): ``segments`` boxes
    ``thickness`` thick, each leaning outwards, whose inner faces run from ``floor_radius`` at
    ``z_floor`` to ``rim_radius`` at ``z_rim`` (the inside's half-angle ``atan((rim_radius -
    floor_radius) / (z_rim - z_floor))``). Each box is as wide as the rim's chord and then some:
    towards the floor the boxes overlap behind each other's inner faces (same body, no
    self-contact), so the inner surface is closed."""
    if not 0 < floor_radius < rim_radius or z_rim <= z_floor or segments < 6:
        raise ValueError(
            "flared_lining needs 0 < floor_radius < rim_radius, z_floor < z_rim, segments >= 6."
        )
    flare = math.atan2(rim_radius - floor_radius, z_rim - z_floor)
    half_length = math.hypot(rim_radius - floor_radius, z_rim - z_floor) / 2
    half_width = 1.1 * rim_radius * math.sin(math.pi / segments)
    c, s = math.cos(flare), math.sin(flare)
    lean = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # its z up the slope
    middle = np.array([(rim_radius + floor_radius) / 2, 0.0, (z_rim + z_floor) / 2])
    middle += lean[:, 0] * thickness / 2  # the inner face on the cone, the box behind it
    geoms = []
    for k in range(segments):
        turn = rot_z(2 * math.pi * k / segments)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, (turn @ lean).flatten())
        x, y, z = (float(v) for v in turn @ middle)
        w, qx, qy, qz = (float(v) for v in quat)
        geoms.append(
            GeomDef(
                name=f"lining{k}",
                type="box",
                size=(thickness / 2, half_width, half_length),
                pos=(x, y, z),
                quat=(w, qx, qy, qz),
                rgba=rgba,
                mass=mass / segments,
            )
        )
    return geoms


def balls_in_a_cone(
    n: int, radius: float, z_floor: float, floor_radius: float, flare: float, gap: float = 0.0005
) -> NDArray[np.float64]:
    """(n, 3) centres of ``n`` balls of ``radius`` in a conical inside (floor of
    ``floor_radius`` at ``z_floor``, walls at ``flare`` rad from the axis), ``gap`` (m) apart
    and off the walls: layers ``2 radius + gap`` apart from the floor up, each filled with rings
    from the wall inwards (a ball at the centre where no ring fits), the lowest first."""
    if flare <= 0 and floor_radius < radius + gap:
        raise ValueError(f"no ball of radius {radius} m fits a floor of radius {floor_radius} m.")
    pitch = 2 * radius + gap
    centres: list[tuple[float, float, float]] = []
    z = z_floor + radius + gap
    while len(centres) < n:
        ring = floor_radius + (z - z_floor) * math.tan(flare) - (radius + gap) / math.cos(flare)
        while ring >= pitch / 2:
            count = int(math.pi / math.asin(pitch / 2 / ring))
            centres += [
                (ring * math.cos(a), ring * math.sin(a), z)
                for a in 2 * math.pi * np.arange(count) / count
            ]
            ring -= pitch
        if ring >= 0:  # room at the centre for one ball
            centres.append((0.0, 0.0, z))
        z += pitch
    return np.array(centres[:n])


def flared_cup_geoms(
    mouth_radius: float,
    wall: float,
    height: float,
    floor: float,
    floor_radius: float,
    lining: float,
    rgba: tuple[float, float, float, float],
    mass: float,
) -> list[GeomDef]:
    """A cup about the z axis, its bottom face at z = 0 (m, kg): a round wall ``wall`` thick up
    to the rim at ``height`` around a mouth of ``mouth_radius``, on a solid base up to the
    inside's floor at ``floor``; within the wall a :func:`flared_lining` ``lining`` thick from
    the floor (``floor_radius``) to the rim. 90 % of ``mass`` in the wall and base."""
    outside = vessel_geoms(mouth_radius, wall, 0.0, height, floor, 16, rgba, 0.9 * mass)
    inside = flared_lining(mouth_radius, floor_radius, floor, height, lining, 16, rgba, 0.1 * mass)
    return outside + inside


def add_balls(
    world: mujoco.MjsBody,
    centres: NDArray[np.float64],
    radius: float,
    mass: float,
    rgba: tuple[float, float, float, float],
) -> None:
    """Free bodies ``ball<i>`` (joint ``ball<i>/joint``, geom ``ball<i>/ball``) of ``radius``
    and ``mass`` at the world points ``centres`` (n, 3)."""
    ball = GeomDef(
        name="ball",
        type="sphere",
        size=(radius,),
        rgba=rgba,
        mass=mass,
        extra={"condim": 3},  # rolling balls: no torsional friction (and a cheaper contact)
    )
    for i, p in enumerate(centres):
        body = world.add_body(name=f"ball{i}", pos=p.tolist())
        body.add_freejoint(name=f"ball{i}/joint")
        add_geoms(body, f"ball{i}/", [ball])


def ball_bodies(model: mujoco.MjModel, n: int) -> NDArray[np.int64]:
    """(n,) the body ids of ``ball0`` ... (:func:`add_balls`)."""
    return np.array([model.body(f"ball{i}").id for i in range(n)], dtype=np.int64)


def balls_in_cup(
    config: PouringGeometry, data: mujoco.MjData, ids: SceneIds, centres: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(n,) whether each ball centre (world, (n, 3)) is inside the cup (its cylinder, up to a
    ball's radius above the rim)."""
    cup = data.xpos[ids.object_body], data.xmat[ids.object_body].reshape(3, 3)
    top = config.cup_height + config.ball_radius
    return in_cylinder(cup, centres, config.cup_inner_radius + 0.002, -0.002, top)


def balls_in_bowl(
    config: PouringGeometry, data: mujoco.MjData, ids: SceneIds, centres: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(n,) whether each ball centre (world, (n, 3)) is inside the bowl (below its rim, within
    its inner radius)."""
    bowl = site_frame(data, ids.target_site)
    floor = -config.bowl_depth - 0.002
    return in_cylinder(bowl, centres, config.bowl_inner_radius + 0.002, floor, 0.005)
