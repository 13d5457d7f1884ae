"""Key scripts that follow a plan: what a careful person would type to trace the expert's path.

:func:`keys_for_plan` turns a timed plan (``envs.sim.plan.Plan``, e.g. the scripted expert's,
``envs.expert.run.run_expert``) into a teleop key script (``envs.teleop.script.KeyPress``): at
each sample of the plan (every ``sample_s``), the translation keys that bring the target to the
plan's position on the key grid (one step per press, at the finest speed level) and the
rotation keys that bring its orientation within half a step, spread over the time the plan
takes to get there; the gripper key where the plan's gripper command changes. The target pose
that the keys produce is simulated exactly as
:meth:`envs.teleop.session.TeleopController.act` moves it, so the script's error stays below
half a step per axis and angle.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from envs.teleop.keymap import (
    DEFAULT_SPEED_LEVEL,
    KEYS_BY_LABEL,
    ROTATION_STEPS_DEG,
    TRANSLATION_STEPS,
)
from envs.teleop.script import KeyPress
from fwmg.quaternion import rotations_from_wxyz
from fwmg.trajectory import GRIPPER_CLOSED_THRESHOLD

Vec = NDArray[np.float64]

_MOVE_KEYS = (("Up", "Down"), ("Left", "Right"), ("PageUp", "PageDown"))
_ROTATE_KEYS = ((0, "Home", "End"), (1, "Insert", "Delete"), (2, ",", "."))


def _press(label: str, hold_s: float = 0.0) -> KeyPress:
    return KeyPress(KEYS_BY_LABEL[label.lower()], hold_s)


def keys_for_plan(
    time: Vec,
    positions: Vec,
    orientations: Vec,
    gripper: Vec,
    start_pose: tuple[Vec, Vec],
    sample_s: float = 0.1,
    level: int = 0,
    time_scale: float = 1.0,
) -> list[KeyPress]:
    """A key script that moves the teleop target along a timed plan.

    Starts by setting the speed level (from the controller's default), then, for each plan
    sample, the keys to reach it; nothing else (no record / save / quit keys).

    Args:
        time: (N,) plan times, s, non-decreasing.
        positions: (N, 3) TCP positions, world frame, m.
        orientations: (N, 4) TCP orientations, ``wxyz``.
        gripper: (N,) gripper command, 0 open, 1 closed.
        start_pose: the target's pose when the script starts (position (3,), ``wxyz`` (4,)).
        sample_s: plan time between two targets, s.
        level: speed level (0-based) used throughout.
        time_scale: the script takes ``time_scale`` times the plan's duration.

    Returns:
        The key presses, in order.
    """
    step = TRANSLATION_STEPS[level]
    angle = np.radians(ROTATION_STEPS_DEG[level])
    shift = level - DEFAULT_SPEED_LEVEL
    events: list[tuple[float, str]] = [(0.0, "=" if shift > 0 else "-")] * abs(shift)
    p = np.asarray(start_pose[0], dtype=np.float64).copy()
    r = rotations_from_wxyz(start_pose[1])
    closed = False
    t = np.asarray(time, dtype=np.float64)
    samples = np.unique(np.concatenate([np.arange(0.0, t[-1], sample_s), [t[-1]]]))
    index = np.minimum(np.searchsorted(t, samples), len(t) - 1)
    previous = 0.0
    for k, i in enumerate(index):
        labels: list[str] = []
        if (gripper[i] >= GRIPPER_CLOSED_THRESHOLD) != closed:
            closed = not closed
            labels.append("Enter")
        r = _rotate_towards(r, rotations_from_wxyz(orientations[i]), angle, labels)
        for axis, (plus, minus) in enumerate(_MOVE_KEYS):
            n = round((positions[i, axis] - p[axis]) / step)
            labels += [plus if n > 0 else minus] * abs(n)
            p[axis] += n * step
        # This sample's keys are spread over the plan's time from the previous sample.
        t0, t1 = previous * time_scale, samples[k] * time_scale
        events += [(t0 + (t1 - t0) * j / len(labels), lab) for j, lab in enumerate(labels)]
        previous = samples[k]
    end = previous * time_scale
    times = [e[0] for e in events] + [end]
    return [_press(lab, times[j + 1] - times[j]) for j, (_, lab) in enumerate(events)]


def _rotate_towards(r: Rotation, goal: Rotation, angle: float, labels: list[str]) -> Rotation:
    """Append the rotation keys (greedy, one ``angle`` step about a target axis each) that
    bring ``r`` closest to ``goal``; return the rotation they reach."""
    while True:
        current = (r.inv() * goal).magnitude()
        best: tuple[float, str, Rotation] | None = None
        for axis, plus, minus in _ROTATE_KEYS:
            for label, sign in ((plus, 1.0), (minus, -1.0)):
                rotvec = np.zeros(3)
                rotvec[axis] = sign * angle
                candidate = r * Rotation.from_rotvec(rotvec)
                err = float((candidate.inv() * goal).magnitude())
                if best is None or err < best[0]:
                    best = (err, label, candidate)
        assert best is not None
        if best[0] >= current - 1e-12:
            return r
        labels.append(best[1])
        r = best[2]
