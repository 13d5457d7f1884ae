"""Scripted pick-and-place plans built from a situation's frames and ``env.grasp_pose()``.

Used by the execution tests and ``benchmarks/bench_trial.py``. The plan: from the start pose to
a pre-grasp pose 12 cm back along the tool axis, straight in to the grasp, close, lift 30 cm
along the source axis ``z_s``, carry to a pre-place pose 20 cm out along the target axis ``z_t``
with the orientation ``R_align R_grasp`` (``R_align`` the smallest rotation taking ``z_s`` onto
``z_t``), insert along ``-z_t`` to 5 mm above the resting placement, open. The grasp may be
rotated about the source axis (both objects are symmetric about it); ``find_scripted_plan``
tries a few rotations and keeps the first that the trial's IK can follow (``envs.trial.check_ik``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

import envs
from envs.tasks.common import minimal_rotation, rot_z
from envs.trial import check_ik
from fwmg.frames import Frame

GRASP_ROTATIONS = (0.0, -0.5, 0.5, -0.25, 0.25, -0.75, 0.75, -1.0, 1.0)
"""Rotations (rad) of the grasp about the source axis, in the order they are tried."""


def scripted_plan(env: Any, grasp_rotation: float = 0.0) -> envs.Plan:
    """The scripted plan of the module docstring in ``env``'s situation."""
    p0, q0 = env.tcp_pose()
    source, target = env.frames
    grasp = env.grasp_frame()
    R_about = source.A @ rot_z(grasp_rotation) @ source.A.T
    p_grasp = source.b + R_about @ (grasp.b - source.b)
    R_grasp = R_about @ grasp.A
    R_align = minimal_rotation(source.A[:, 2], target.A[:, 2])
    p_place = target.b + R_align @ (p_grasp - source.b) + 0.005 * target.A[:, 2]
    q_grasp = Frame(R_grasp, p_grasp).quat_wxyz
    q_place = Frame(R_align @ R_grasp, p_place).quat_wxyz
    pre = p_grasp - 0.12 * R_grasp[:, 2]
    lift = p_grasp + 0.3 * source.A[:, 2]
    preplace = p_place + 0.2 * target.A[:, 2]
    P = [p0, pre, p_grasp, p_grasp, lift, preplace, p_place, p_place]
    Q = [q0, q_grasp, q_grasp, q_grasp, q_grasp, q_place, q_place, q_place]
    G = [0, 0, 0, 1, 1, 1, 1, 0]
    return envs.Plan(np.array(P), np.array(Q), np.array(G, dtype=float))


def find_scripted_plan(task: str, situation: Any) -> envs.Plan:
    """The first scripted plan (over ``GRASP_ROTATIONS``) that passes the IK check."""
    env = envs.make(task, situation)
    for rotation in GRASP_ROTATIONS:
        plan = scripted_plan(env, rotation)
        failed_at, _ = check_ik(task, situation, plan, env=env)
        if failed_at is None:
            return plan
    return scripted_plan(env, GRASP_ROTATIONS[0])
