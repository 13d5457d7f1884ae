"""The bimanual scene: floor, tables, lights, cameras and two Pandas, composed with ``MjSpec``.

World frame = the right arm's base frame. The right Panda stands at the origin, the left one at
:data:`LEFT_BASE_POS` (the offset of the real set-up), both facing +x. Names are prefixed
``right/`` and ``left/``. The right arm stands on a table whose top is at z = 0; the left arm on
a second table 5 cm higher, so that the space in between (y -1.0 .. -0.31 m), where the left
hand holds the target container, is free down to the floor.

Collision bits: world and object geoms 1 / 1; right arm ``contype`` 2, ``conaffinity`` 7; left
arm ``contype`` 4, ``conaffinity`` 7. Each arm collides with the world, the objects, the other
arm and itself, except links joined directly by a joint (``assets/panda/panda.xml``).
"""

from __future__ import annotations

import functools
import os
import threading
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.package_data import PANDA_XML
from envs.sim.textures import add_builtin_texture

ARM_PREFIXES = ("right/", "left/")
RIGHT_BASE_POS = np.array([0.0, 0.0, 0.0])
LEFT_BASE_POS = np.array([0.06, -1.34, 0.05])
"""Left arm base in the right base frame, m (docs/design.md section 3); same orientation."""

HOME_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
"""Franka's ready pose, rad; the right arm's configuration at reset."""

ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
ARM_ACTUATORS = tuple(f"actuator{i}" for i in range(1, 8))
FINGER_JOINTS = ("finger_joint1", "finger_joint2")
GRIPPER_ACTUATOR = "gripper"
GRIPPER_OPEN = 0.08
"""Gripper actuator command (opening between the pads, m) for fully open."""
GRIPPER_CLOSED = 0.0
"""Gripper actuator command for closed: the pads press with up to the 70 N force limit."""

TABLE_TOP_Z = 0.0
LEFT_TABLE_TOP_Z = 0.05
FLOOR_Z = -0.75

WORLD_RGBA = {
    "table": (0.55, 0.42, 0.3, 1.0),
    "leg": (0.3, 0.3, 0.3, 1.0),
}

RIGHT_ARM_BITS = (2, 7)
LEFT_ARM_BITS = (4, 7)


@dataclass(frozen=True)
class TableBox:
    """A table top: centre (x, y) and half sizes (x, y), top height z, thickness."""

    center_xy: tuple[float, float]
    half_xy: tuple[float, float]
    top_z: float
    thickness: float = 0.04


RIGHT_TABLE = TableBox(center_xy=(0.25, 0.07), half_xy=(0.6, 0.38), top_z=TABLE_TOP_Z)
LEFT_TABLE = TableBox(center_xy=(0.06, -1.38), half_xy=(0.35, 0.38), top_z=LEFT_TABLE_TOP_Z)


def load_panda_spec() -> mujoco.MjSpec:
    """The Panda as an ``MjSpec``, without its keyframe (the scene writes one combined key)."""
    spec = mujoco.MjSpec.from_file(str(PANDA_XML))
    for key in list(spec.keys):
        spec.delete(key)
    return spec


def _configure_options(spec: mujoco.MjSpec, physics_dt: float) -> None:
    # Same options as panda.xml, set before attaching so that attach has no conflicts.
    spec.option.timestep = physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    # Multi-point convex contacts for the thin walls, pads and stem (on by default in MuJoCo 4;
    # stated so that a changed default cannot silently turn it off).
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_MULTICCD)
    spec.compiler.autolimits = True
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960


def _add_table(spec: mujoco.MjSpec, name: str, table: TableBox) -> None:
    cx, cy = table.center_xy
    hx, hy = table.half_xy
    body = spec.worldbody.add_body(name=name)
    body.add_geom(
        name=f"{name}_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, table.thickness / 2],
        pos=[cx, cy, table.top_z - table.thickness / 2],
        rgba=WORLD_RGBA["table"],
        friction=[0.8, 0.005, 0.0001],
    )
    leg_h = (table.top_z - table.thickness - FLOOR_Z) / 2
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        body.add_geom(
            name=f"{name}_leg{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.025, 0.025, leg_h],
            pos=[cx + sx * (hx - 0.04), cy + sy * (hy - 0.04), FLOOR_Z + leg_h],
            rgba=WORLD_RGBA["leg"],
            contype=0,
            conaffinity=0,
        )


def _add_environment(spec: mujoco.MjSpec) -> None:
    add_builtin_texture(  # the pixels made once per process (envs.sim.textures)
        spec,
        name="skybox",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.3, 0.5, 0.7],
        rgb2=[0.0, 0.0, 0.0],
        width=512,
        height=3072,
    )
    add_builtin_texture(
        spec,
        name="floor",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        mark=mujoco.mjtMark.mjMARK_EDGE,
        rgb1=[0.2, 0.3, 0.4],
        rgb2=[0.1, 0.2, 0.3],
        markrgb=[0.8, 0.8, 0.8],
        width=300,
        height=300,
    )
    floor_mat = spec.add_material(name="floor", texuniform=True, texrepeat=[5, 5], reflectance=0.1)
    floor_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor"
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.05],
        pos=[0.0, 0.0, FLOOR_Z],
        material="floor",
    )
    _add_table(spec, "right_table", RIGHT_TABLE)
    _add_table(spec, "left_table", LEFT_TABLE)
    spec.worldbody.add_light(
        name="key", pos=[0.6, -0.4, 2.0], dir=[-0.2, 0.1, -1.0], castshadow=True
    )
    spec.worldbody.add_light(
        name="fill", pos=[-0.5, -0.7, 1.5], dir=[0.5, 0.0, -1.0], castshadow=False
    )
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.worldbody.add_camera(
        name="front", pos=[1.9, -0.6, 0.85], xyaxes=[0.0, 1.0, 0.0, -0.35, 0.0, 0.94]
    )
    spec.worldbody.add_camera(
        name="top", pos=[0.25, -0.6, 2.4], xyaxes=[0.0, 1.0, 0.0, -1.0, 0.0, 0.0]
    )


def _rebit_arm(spec: mujoco.MjSpec, prefix: str, bits: tuple[int, int]) -> None:
    contype, conaffinity = bits
    for geom in spec.geoms:
        if geom.name.startswith(prefix) or _geom_body_name(geom).startswith(prefix):
            if geom.contype or geom.conaffinity:
                geom.contype, geom.conaffinity = contype, conaffinity


def _geom_body_name(geom: mujoco.MjsGeom) -> str:
    parent = geom.parent
    return str(parent.name) if parent is not None else ""


def build_scene_spec(physics_dt: float) -> mujoco.MjSpec:
    """The scene without task objects: environment plus the two prefixed Pandas.

    Args:
        physics_dt: Simulation timestep, s.

    Returns:
        A spec to which a task adds its containers and carried object, then compiles: a copy
        of the one composed once per process and timestep (:func:`_scene_spec`).
    """
    composed = _scene_spec(float(physics_dt))
    with _COPY_LOCK:  # situations are sampled from concurrent threads: one copy at a time
        return composed.copy()


_COPY_LOCK = threading.Lock()


def _new_copy_lock_in_child() -> None:
    """A process forked while another thread held :data:`_COPY_LOCK` gets a free one."""
    global _COPY_LOCK
    _COPY_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_new_copy_lock_in_child)


@functools.lru_cache(maxsize=8)
def _scene_spec(physics_dt: float) -> mujoco.MjSpec:
    """:func:`build_scene_spec`'s spec, composed (the Panda read twice from its XML, attached,
    the textures' pixels set) once per process and timestep; never handed out itself."""
    spec = mujoco.MjSpec()
    spec.modelname = "fwmg_bimanual"
    _configure_options(spec, physics_dt)
    _add_environment(spec)
    for prefix, base in zip(ARM_PREFIXES, (RIGHT_BASE_POS, LEFT_BASE_POS)):
        frame = spec.worldbody.add_frame(pos=base.tolist())
        spec.attach(load_panda_spec(), prefix=prefix, frame=frame)
    _rebit_arm(spec, "right/", RIGHT_ARM_BITS)
    _rebit_arm(spec, "left/", LEFT_ARM_BITS)
    return spec


def arm_names(prefix: str) -> dict[str, tuple[str, ...]]:
    """Prefixed names of one arm's joints, fingers and actuators."""
    return {
        "joints": tuple(prefix + j for j in ARM_JOINTS),
        "fingers": tuple(prefix + j for j in FINGER_JOINTS),
        "actuators": tuple(prefix + a for a in ARM_ACTUATORS),
        "gripper": (prefix + GRIPPER_ACTUATOR,),
    }


def arm_qpos_addresses(model: mujoco.MjModel, prefix: str) -> NDArray[np.int64]:
    """(7,) qpos addresses of one arm's joints 1..7."""
    return np.array([model.joint(j).qposadr[0] for j in arm_names(prefix)["joints"]])
