"""Primitive geoms of the task objects and containers (:class:`GeomDef`) and how the scene adds
them to a body (:func:`add_geoms`, with the stiff contact parameters every object uses)."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco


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
