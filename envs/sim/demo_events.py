"""When a recorded demonstration's object entered the target: the trial's own place event, read
from the recording (to within one control tick).

``recorded_place_time(record)`` replays the recorded object poses in the scene of the demo's
situation (kinematics only, no physics) and applies the rule of the trial's monitor
(``envs.sim.episode``): after the first close command, lift-off is the first sample at which
the task's ``out_of_source`` holds, and the place event the first sample after it, before the
release (the first open command after the close), at which its ``in_target`` holds. The
target stands where the situation puts it (the left arm at its ``left_q``), as it does in the
recorded trial of a static situation. The plan rules key an insertion's orientation on the hand's orientation at
that moment (``experiments.orientations.held_after``): what the demo records after it is the
arm giving way to the contact with the target.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from fwmg.demo_file import DemoRecord


def recorded_place_time(record: DemoRecord) -> float | None:
    """The time (s, the record's clock) the object entered the target, or None: a record
    without its situation (``metadata["situation"]``, as the scripted expert writes it), a
    situation whose target moves (its recorded poses are not replayed), a task without an
    ``in_target`` test, or an object that did not enter between lift-off and release.

    Raises:
        envs.errors.SituationError: the record's situation is not one of its task's.
    """
    from envs.registry import get_task
    from envs.sim.task_env import make
    from envs.situation import Situation

    params = record.metadata.get("situation")
    if not isinstance(params, dict):
        return None
    situation = Situation.from_dict(params)
    if situation.motion is not None:
        return None
    task = get_task(situation.task)
    checks = task.checks
    if checks.in_target is None:
        return None
    env = make(task.name, situation)
    model, data, ids, config = env.model, env.data, env.ids, env.config
    poses = np.asarray(record.object_poses, dtype=np.float64)
    command = np.asarray(record.gripper_command) > 0.5
    closed = np.flatnonzero(command)
    if not closed.size:
        return None
    start = int(closed[0])
    opened = np.flatnonzero(~command[start:])
    stop = start + int(opened[0]) if opened.size else len(poses)
    qpos = slice(ids.object_qpos, ids.object_qpos + 7)
    lifted = False
    for k in range(start, stop):
        data.qpos[qpos] = poses[k]
        mujoco.mj_kinematics(model, data)
        if not lifted:
            lifted = bool(checks.out_of_source(model, data, ids, config))
        elif checks.in_target(model, data, ids, config):
            return float(record.time[k])
    return None
