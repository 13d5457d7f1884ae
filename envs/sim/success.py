"""Success machinery of every task: the contact history and the judge, plain functions of the
model, the data, the scene ids (``envs.sim.task_env.SceneIds``) and the trial's contact history.
Each task's own geometric tests (its :class:`TaskChecks`, ``CHECKS``), their definitions and
its predicate (``success``) live in its module, ``envs/tasks/<task>.py``; the generic terms
below use them.
The contact classification they rest on (geom categories, touching, held) is ``envs.sim.contacts``.

Terms (container frame ``C``: origin at the vase mouth / rod tip, z along the container axis out
of the opening / up the rod; the target's ``C`` is read from the ``target_frame`` site in the
current data, since the target moves with the left hand):

* **Robot**: every collision geom of the right arm (links, hand, both fingers).
* **Target side**: the target container's geoms and every other geom of the left arm.
* **Touching**: a MuJoCo contact between two geoms with penetration ``dist < 0`` or a normal
  force of at least 0.01 N (``CONTACT_FORCE_MIN``, from ``mj_contactForce``); contacts only
  within the contact margin and carrying no force are ignored. Collisions are looked for at
  every physics step; grasp, lift-off, release and loss are evaluated at every control tick.
* **Held**: the object touches a geom of the right hand's left finger and one of its right
  finger (pads or finger bodies).
* **Grasp**: the object is held at some control tick within 0.5 s (``GRASP_TIMEOUT_S``) of a
  close command.
* **Lost**: after a grasp and before release, the object is not held for more than 0.1 s
  (``TrialConfig.lost_grace_s``) in a row while the gripper is commanded closed.
* **Lift-off**: the first control tick after a grasp at which the object is out of the source
  (the task's ``out_of_source``: its lowest point more than ``LIFT_CLEARANCE``, 5 mm, beyond
  the source's opening).
* **Release**: the first open command after a grasp.
* **Placement begins** (``place_time``): the first control tick after lift-off at which the
  object is no longer out of the target: the lift-off test read in the target's frame.

Collisions (the first one ends the trial; its geoms, bodies, time, normal force and position
are kept):

* ``collision_source``: the robot touches the source container at any time; or the object
  touches the source container after lift-off (before lift-off that is its resting contact).
* ``collision_target``: the robot touches the target side at any time; the object touches the
  left arm at any time; or the object touches the target container before release, except when
  it is inside the target, which is its resting contact during placement (the task's
  ``target_contact_allowed``). After release every object-target contact is resting contact.
* ``collision_obstacle``: in a task with an obstacle, the robot, the object, the target or the
  left arm touches it at any time.
* ``self_collision``: two links of one arm touch (right or left arm; links joined directly by a
  joint never collide, see ``assets/panda/panda.xml``), as on the real robot, whose links would
  hit each other.

Outcome at the end of the trial (``judge``; each task module's ``success``):

* success: a grasp, then lift-off, then release happened, with no collision and no loss, and at
  the final check (after the retreat and 1 s of settling, so at least 1 s after release) the
  object is placed (the task's ``placed``), touches the target container (it rests on it), is
  not held, and its speed is below 0.05 m/s (``REST_SPEED``).
* otherwise, in this order: the collision's reason; ``grasp_failed`` (no grasp, or no lift-off);
  ``dropped`` (lost after lift-off); ``not_placed`` (no release, or not placed at the check).
  The trial itself reports ``ik_failed``, ``unstable_sim`` and ``timeout`` (``envs.sim.trial``), and
  stops early with ``grasp_failed`` / ``dropped`` at the tick the grasp fails or the object is
  lost.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.sim.contacts import (
    KIND_REASONS,
    OBJECT_TARGET,
    ContactEvent,
    contact_event,
    geom_categories,
    is_held,
    is_touching,
    object_touches_target,
)

if TYPE_CHECKING:
    from envs.sim.task_config import AnyTaskConfig
    from envs.sim.task_env import SceneIds

FAILURE_REASONS = (
    "ik_failed",
    "grasp_failed",
    "collision_source",
    "collision_target",
    "self_collision",
    "not_placed",
    "dropped",
    "unstable_sim",
    "timeout",
    "collision_obstacle",
    "spilled",
    "not_poured",
)
"""The closed set of failure reasons of a trial."""

LIFT_CLEARANCE = 0.005
"""Height above the source rim / rod tip that counts as lifted out, m."""

REST_SPEED = 0.05
"""Largest object speed (m/s) at the final check."""

GRASP_TIMEOUT_S = 0.5
"""Time after a close command within which the object must be held, s."""


@dataclass
class ContactHistory:
    """Events of a trial, filled at the control rate (times in s, None when not happened).

    Attributes:
        grasp_time: First time the object was held after a close command.
        lift_off_time: First time after the grasp the object was out of the source.
        release_time: First open command after the grasp.
        place_time: First time after lift-off the object was in the target's opening (not out
            of the target: the lift-off test read in the target's frame).
        lost_time: Time the object was lost from the grasp before release.
        first_offending: The first offending contact.
    """

    grasp_time: float | None = None
    lift_off_time: float | None = None
    release_time: float | None = None
    lost_time: float | None = None
    first_offending: ContactEvent | None = None
    place_time: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "grasp_time": self.grasp_time,
            "lift_off_time": self.lift_off_time,
            "release_time": self.release_time,
            "place_time": self.place_time,
            "lost_time": self.lost_time,
            "first_offending": None
            if self.first_offending is None
            else self.first_offending.to_dict(),
        }


@dataclass(frozen=True)
class Verdict:
    """Outcome of a success predicate: ``success`` and, on failure, a ``FAILURE_REASONS`` entry."""

    success: bool
    reason: str | None


def site_frame(data: mujoco.MjData, site: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(origin (3,), rotation (3, 3)) of a site in the world."""
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()


def to_frame(
    frame: tuple[NDArray[np.float64], NDArray[np.float64]], p: NDArray[np.float64]
) -> NDArray[np.float64]:
    """World point(s) ``p`` (..., 3) in the frame (origin, rotation)."""
    b, A = frame
    return np.asarray((np.asarray(p) - b) @ A)


def object_pose(
    data: mujoco.MjData, ids: SceneIds
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Object origin (3,) and rotation (3, 3), world frame."""
    return data.xpos[ids.object_body].copy(), data.xmat[ids.object_body].reshape(3, 3).copy()


# Task checks ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class TaskChecks:
    """The geometric tests of one task, used by the trial's monitor and the predicates.

    Attributes:
        out_of_source: (model, data, ids, config) -> the object is lifted out of the source.
        target_contact_allowed: (model, data, ids, config, contact point (3,) world) -> an
            object-target contact before release is resting contact inside the target.
        placed: (model, data, ids, config) -> the object is placed in/on the target.
        in_target: (model, data, ids, config) -> the object has entered the target's opening
            (the placement stage has begun); None: the stage is not told apart.
        final: For a task whose object is not released (a pour): (model, data, ids, history,
            config, categories) -> the :class:`Verdict` at the final check, taken by
            :func:`judge` after the common terms (collision, grasp, lift-off, loss) instead of
            release and placement; None for a pick-and-place task.
        monitor: For a task with a condition to watch during the trial: (model, data, ids,
            config) -> a per-episode callable ``(t) -> failure reason or None``, called by the
            trial at every control tick (e.g. a spill); None for none.
    """

    out_of_source: Callable[..., bool]
    target_contact_allowed: Callable[..., bool]
    placed: Callable[..., bool]
    in_target: Callable[..., bool] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    final: Callable[..., Verdict] | None = None
    monitor: Callable[..., Callable[[float], str | None]] | None = None


def offending_contact(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    checks: TaskChecks,
    config: AnyTaskConfig,
    alarms: NDArray[np.int8],
) -> ContactEvent | None:
    """The first offending contact in the current data, given the phase's ``alarm_matrix`` and
    the task's ``checks`` (its ``CHECKS``)."""
    if data.ncon == 0:
        return None
    g = data.contact.geom
    kinds = alarms[g[:, 0], g[:, 1]]
    if not kinds.any():
        return None
    for index in np.flatnonzero(kinds):
        i = int(index)
        kind = int(kinds[i])
        if not is_touching(model, data, i):
            continue
        if kind == OBJECT_TARGET and checks.target_contact_allowed(
            model, data, ids, config, data.contact.pos[i]
        ):
            continue
        return contact_event(model, data, i, KIND_REASONS[kind])
    return None


def judge(
    checks: TaskChecks,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: SceneIds,
    history: ContactHistory,
    config: AnyTaskConfig,
    categories: NDArray[np.intp] | None = None,
) -> Verdict:
    """The outcome from the history and the final state of a task whose checks are ``checks``
    (its ``CHECKS``; see the module docstring)."""
    if history.first_offending is not None:
        return Verdict(False, history.first_offending.reason)
    if history.grasp_time is None:
        return Verdict(False, "grasp_failed")
    if history.lift_off_time is None:
        return Verdict(False, "grasp_failed")
    if history.lost_time is not None:
        return Verdict(False, "dropped")
    cats = geom_categories(model, ids) if categories is None else categories
    if checks.final is not None:
        return checks.final(model, data, ids, history, config, cats)
    if history.release_time is None:
        return Verdict(False, "not_placed")
    speed = float(np.linalg.norm(data.qvel[ids.object_dof : ids.object_dof + 3]))
    placed = (
        checks.placed(model, data, ids, config)
        and object_touches_target(model, data, cats)
        and not is_held(model, data, cats)
        and speed < REST_SPEED
    )
    return Verdict(True, None) if placed else Verdict(False, "not_placed")
