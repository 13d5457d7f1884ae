"""Contact classification: which geoms touch, and which touching pairs offend.

Every geom of a task scene has a category (``geom_categories``: robot, fingers, object, source,
target, left arm, other); a phase of the trial (before / after lift-off, before / after release)
gives each ordered category pair a contact kind (``pair_table``), and ``alarm_matrix`` spreads
that over geom pairs, so that one lookup per contact finds the offending ones. The terms
(touching, held, the collision kinds) are defined in ``envs.sim.success``'s docstring; the judge that
uses them is there too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from envs.sim.task_env import SceneIds

CONTACT_FORCE_MIN = 0.01
"""Normal force (N) from which a contact within the margin counts as touching."""

# Geom categories of the contact table.
OTHER, ROBOT, FINGER_L, FINGER_R, OBJECT, SOURCE, TARGET, LEFT_ARM, OBSTACLE = range(9)
N_CATEGORIES = 9
CATEGORY_NAMES = (
    "other",
    "robot",
    "left finger",
    "right finger",
    "object",
    "source",
    "target",
    "left arm",
    "obstacle",
)

# Contact kinds (values of the pair table).
IGNORE, GRIP, ROBOT_SOURCE, ROBOT_TARGET, OBJECT_SOURCE, OBJECT_TARGET, SELF, OBSTACLE_HIT = range(
    8
)

KIND_REASONS = {
    ROBOT_SOURCE: "collision_source",
    OBJECT_SOURCE: "collision_source",
    ROBOT_TARGET: "collision_target",
    OBJECT_TARGET: "collision_target",
    SELF: "self_collision",
    OBSTACLE_HIT: "collision_obstacle",
}
"""The failure reason of each offending contact kind."""


@dataclass(frozen=True)
class ContactEvent:
    """One contact (the first offending one of a trial).

    Attributes:
        geom1, geom2: Geom names.
        body1, body2: Body names.
        time: Simulation time, s.
        normal_force: Normal force from ``mj_contactForce``, N.
        position: (3,) contact point, world frame.
        reason: ``collision_source``, ``collision_target``, ``self_collision`` or
            ``collision_obstacle``.
    """

    geom1: str
    geom2: str
    body1: str
    body2: str
    time: float
    normal_force: float
    position: tuple[float, float, float]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "geom1": self.geom1,
            "geom2": self.geom2,
            "body1": self.body1,
            "body2": self.body2,
            "time": self.time,
            "normal_force": self.normal_force,
            "position": list(self.position),
            "reason": self.reason,
        }


def geom_categories(model: mujoco.MjModel, ids: SceneIds) -> NDArray[np.intp]:
    """(ngeom,) category of each geom (see the module constants)."""
    cat = np.full(model.ngeom, OTHER, dtype=np.intp)
    cat[ids.left.arm_geoms] = LEFT_ARM
    cat[ids.right.arm_geoms] = ROBOT
    left_finger = model.body("right/left_finger").id
    for g in ids.right.finger_geoms:
        cat[g] = FINGER_L if model.geom_bodyid[g] == left_finger else FINGER_R
    cat[ids.object_geoms] = OBJECT
    cat[ids.source_geoms] = SOURCE
    cat[ids.target_geoms] = TARGET
    cat[ids.obstacle_geoms] = OBSTACLE
    return cat


def pair_table(after_lift_off: bool, after_release: bool) -> NDArray[np.intp]:
    """(N_CATEGORIES**2,) contact kind of each ordered category pair ``a * N + b``.

    Object-source contacts only count after lift-off, object-target contacts only before
    release (the geometric "inside" exception is applied by the caller).
    """
    table = np.full((N_CATEGORIES, N_CATEGORIES), IGNORE, dtype=np.intp)

    def put(a: int, b: int, kind: int) -> None:
        table[a, b] = table[b, a] = kind

    for robot in (ROBOT, FINGER_L, FINGER_R):
        put(robot, SOURCE, ROBOT_SOURCE)
        put(robot, TARGET, ROBOT_TARGET)
        put(robot, LEFT_ARM, ROBOT_TARGET)
    put(OBJECT, FINGER_L, GRIP)
    put(OBJECT, FINGER_R, GRIP)
    put(OBJECT, LEFT_ARM, ROBOT_TARGET)
    for a, b in ((ROBOT, ROBOT), (ROBOT, FINGER_L), (ROBOT, FINGER_R), (LEFT_ARM, LEFT_ARM)):
        put(a, b, SELF)
    for moving in (ROBOT, FINGER_L, FINGER_R, OBJECT, TARGET, LEFT_ARM):
        put(moving, OBSTACLE, OBSTACLE_HIT)
    if after_lift_off:
        put(OBJECT, SOURCE, OBJECT_SOURCE)
    if not after_release:
        put(OBJECT, TARGET, OBJECT_TARGET)
    return table.ravel()


def contact_normal_force(model: mujoco.MjModel, data: mujoco.MjData, i: int) -> float:
    """Normal force (N) of contact ``i``."""
    f = np.zeros(6)
    mujoco.mj_contactForce(model, data, i, f)
    return float(f[0])


def touching_pairs(
    model: mujoco.MjModel, data: mujoco.MjData, categories: NDArray[np.intp], a: int, b: int
) -> list[int]:
    """Indices of the touching contacts between geoms of categories ``a`` and ``b``."""
    n = data.ncon
    if n == 0:
        return []
    g = data.contact.geom[:n]
    c = categories[g]
    hits = np.flatnonzero(((c[:, 0] == a) & (c[:, 1] == b)) | ((c[:, 0] == b) & (c[:, 1] == a)))
    return [int(i) for i in hits if is_touching(model, data, int(i))]


def is_touching(model: mujoco.MjModel, data: mujoco.MjData, i: int) -> bool:
    """Contact ``i`` penetrates or carries at least ``CONTACT_FORCE_MIN`` of normal force."""
    return (
        bool(data.contact.dist[i] < 0.0)
        or contact_normal_force(model, data, i) >= CONTACT_FORCE_MIN
    )


def is_held(model: mujoco.MjModel, data: mujoco.MjData, categories: NDArray[np.intp]) -> bool:
    """The object touches both right fingers."""
    return bool(touching_pairs(model, data, categories, OBJECT, FINGER_L)) and bool(
        touching_pairs(model, data, categories, OBJECT, FINGER_R)
    )


def grip_matrix(categories: NDArray[np.intp]) -> NDArray[np.int8]:
    """(ngeom, ngeom): 1 for object-left finger pairs, 2 for object-right finger pairs."""
    n = len(categories)
    out = np.zeros((n, n), dtype=np.int8)
    obj = categories == OBJECT
    for side, value in ((FINGER_L, 1), (FINGER_R, 2)):
        finger = categories == side
        out[np.ix_(obj, finger)] = value
        out[np.ix_(finger, obj)] = value
    return out


def is_held_fast(model: mujoco.MjModel, data: mujoco.MjData, grip: NDArray[np.int8]) -> bool:
    """``is_held`` with a precomputed ``grip_matrix`` (one lookup over the contacts)."""
    if data.ncon == 0:
        return False
    contacts = data.contact
    g = contacts.geom
    kinds = grip[g[:, 0], g[:, 1]]
    hits = np.flatnonzero(kinds)
    if len(hits) == 0:
        return False
    dist = contacts.dist
    sides = set()
    for i in hits.tolist():
        side = int(kinds[i])
        if side not in sides and (
            dist[i] < 0.0 or contact_normal_force(model, data, i) >= CONTACT_FORCE_MIN
        ):
            sides.add(side)
            if len(sides) == 2:
                return True
    return False


def object_touches_target(
    model: mujoco.MjModel, data: mujoco.MjData, categories: NDArray[np.intp]
) -> bool:
    return bool(touching_pairs(model, data, categories, OBJECT, TARGET))


def geom_label(model: mujoco.MjModel, g: int) -> str:
    """The geom's name, or ``<body>/geom<id>`` for an unnamed geom."""
    name = model.geom(g).name
    return name if name else f"{model.body(int(model.geom_bodyid[g])).name}/geom{g}"


def contact_event(model: mujoco.MjModel, data: mujoco.MjData, i: int, reason: str) -> ContactEvent:
    """The ``ContactEvent`` of contact ``i`` in the current data."""
    g1, g2 = (int(x) for x in data.contact.geom[i])
    b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
    pos = data.contact.pos[i]
    return ContactEvent(
        geom1=geom_label(model, g1),
        geom2=geom_label(model, g2),
        body1=model.body(b1).name,
        body2=model.body(b2).name,
        time=float(data.time),
        normal_force=contact_normal_force(model, data, i),
        position=(float(pos[0]), float(pos[1]), float(pos[2])),
        reason=reason,
    )


def alarm_matrix(categories: NDArray[np.intp], table: NDArray[np.intp]) -> NDArray[np.int8]:
    """(ngeom, ngeom) contact kind of each geom pair for the phase's pair ``table``, with the
    kinds that never offend (``IGNORE``, ``GRIP``) set to 0: one lookup per contact."""
    kinds = table.reshape(N_CATEGORIES, N_CATEGORIES)[categories[:, None], categories[None, :]]
    kinds[kinds < ROBOT_SOURCE] = 0
    return np.asarray(kinds, dtype=np.int8)


class AlarmScreen:
    """Whether any contact in the data is between a geom pair of an ``alarm_matrix``: the
    per-physics-step test that decides whether ``offending_contact`` has to look closer.

    The answer depends on the contacts' geom pairs only, and these rarely change from one step
    to the next, so it is memoised on them (the memo is cleared with a new matrix and when it
    holds ``max_memo`` contact sets).

    Args:
        alarms: (ngeom, ngeom) the phase's ``alarm_matrix``.
        max_memo: Largest number of contact sets remembered.
    """

    def __init__(self, alarms: NDArray[np.int8], max_memo: int = 4096) -> None:
        self.max_memo = max_memo
        self.alarms = alarms
        self._memo: dict[bytes, bool] = {}

    def set_alarms(self, alarms: NDArray[np.int8]) -> None:
        """A new phase's ``alarm_matrix``."""
        self.alarms = alarms
        self._memo = {}

    def any_alarm(self, data: mujoco.MjData) -> bool:
        """Some contact of ``data`` is between an alarm pair (touching or not)."""
        if data.ncon == 0:
            return False
        g = data.contact.geom
        key = g.tobytes()
        hit = self._memo.get(key)
        if hit is None:
            if len(self._memo) >= self.max_memo:
                self._memo.clear()
            hit = self._memo[key] = bool(self.alarms[g[:, 0], g[:, 1]].any())
        return hit
