"""Scripted pick-and-place plans built from a situation's frames and ``env.grasp_pose()``.

Used by the execution tests and ``benchmarks/bench_trial.py``. The plan: from the start pose to
a point 22 cm back along the tool axis from the grasp, to the pre-grasp pose 12 cm back,
straight in to the grasp, close, lift 22 cm along the source axis ``z_s``, carry to a pre-place
pose 20 cm out along the target axis ``z_t`` with the orientation ``R_align R_grasp``
(``R_align`` the smallest rotation taking ``z_s`` onto ``z_t``), optionally through two
via-points out along the two axes, insert along ``-z_t`` to ``PLACE_HEIGHT`` above the resting
placement, open. The grasp may be rotated about the source axis (both objects are symmetric
about it). ``find_scripted_plan`` searches the rotations and via-points: candidates the trial's
IK can follow (``envs.sim.trial.check_ik``) are run until one succeeds (else, and for a pour or a
task with an obstacle, the scripted expert's plan is used).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

import envs
from envs.sim.poses import minimal_rotation, rot_z
from envs.sim.trial import check_ik
from fwmg.frames import Frame

GRASP_ROTATIONS = tuple(k * math.pi / 8 for k in (0, 1, -1, 2, -2, 3, -3, 4, -4))
"""Rotations (rad) of the grasp about the source axis, in the order they are tried: multiples
of 22.5 deg, so the pads stay on two opposite faces of the roller's 16-sided ring."""


PLACE_HEIGHT = {"flower_in_vase": 0.005, "roller_on_holder": 0.04}
"""Release height above the resting placement, m (the roller slides down the rod)."""


CARRY_HANDLES = (0.0, 0.12)
"""Lengths (m) of the carry's two via-points: out along ``z_s`` from the lift pose and out
along ``z_t`` from the pre-place pose (0: a straight carry)."""


def scripted_plan(
    env: Any, grasp_rotation: float = 0.0, carry_handle: float = 0.0, flip: bool = False
) -> envs.Plan:
    """The scripted plan of the module docstring in ``env``'s situation.

    Args:
        env: A freshly made (or reset) ``envs.make(task, situation)``.
        grasp_rotation: Rotation of the nominal grasp about the source axis, rad.
        carry_handle: Via-points of the carry, this far out along ``z_s`` from the lift pose and
            along ``z_t`` from the pre-place pose (0: none), m.
        flip: Turn the hand 180 deg about the tool axis (the fingers swap sides: the same grasp
            for the parallel gripper, another arm configuration).
    """
    p0, q0 = env.tcp_pose()
    source, target = env.frames
    grasp = env.grasp_frame()
    R_about = source.A @ rot_z(grasp_rotation) @ source.A.T
    p_grasp = source.b + R_about @ (grasp.b - source.b)
    R_grasp = R_about @ grasp.A
    if flip:
        R_grasp = R_grasp @ np.diag([-1.0, -1.0, 1.0])
    R_align = minimal_rotation(source.A[:, 2], target.A[:, 2])
    height = PLACE_HEIGHT.get(env.task.name, 0.005)
    p_place = target.b + R_align @ (p_grasp - source.b) + height * target.A[:, 2]
    q_grasp = Frame(R_grasp, p_grasp).quat_wxyz
    q_place = Frame(R_align @ R_grasp, p_place).quat_wxyz
    pre = p_grasp - 0.12 * R_grasp[:, 2]
    lift = p_grasp + 0.22 * source.A[:, 2]
    preplace = p_place + 0.2 * target.A[:, 2]
    P = [p0, pre - 0.1 * R_grasp[:, 2], pre, p_grasp, p_grasp, lift]
    Q = [q0, q_grasp, q_grasp, q_grasp, q_grasp, q_grasp]
    if carry_handle > 0:
        P += [lift + carry_handle * source.A[:, 2], preplace + carry_handle * target.A[:, 2]]
        Q += [q_grasp, q_place]
    P += [preplace, p_place, p_place]
    Q += [q_place, q_place, q_place]
    G = [0.0] * 4 + [1.0] * (len(P) - 5) + [0.0]
    return envs.Plan(np.array(P), np.array(Q), np.array(G))


def expert_plan_in(env: Any, grasp_rotation: float, config: Any = None, seed: int = 0) -> Any:
    """The scripted expert's plan (``envs.expert.planner.ExpertPlan``) in ``env``'s situation at
    ``grasp_rotation`` (one of ``config.grasp_rotations``; default config the task's)."""
    from envs.expert.planner import exit_depth, expert_config, plan_expert

    config = expert_config(env.task.name) if config is None else config
    frames = list(env.frames)
    return plan_expert(
        env.tcp_pose(),
        env.grasp_pose(),
        frames[0],
        frames[1],
        exit_depth(env),
        config,
        np.random.default_rng(seed),
        grasp_rotation,
    )


def find_scripted_plan(task: str, situation: Any, max_trials: int = 4) -> envs.Plan:
    """A scripted plan for ``situation`` that succeeds, searched over ``CARRY_HANDLES`` x
    ``GRASP_ROTATIONS``: candidates that the trial's IK can follow (``check_ik``) are run, at
    most ``max_trials`` of them, and the first success is returned. If none succeeds, the plan
    of the scripted expert (``envs.expert.planner``: curved approach and carry, also built from the
    frames and the nominal grasp) is returned instead."""
    env = envs.make(task, situation)
    runs = 0
    # A pour (the object kept) or a carry past an obstacle (a third frame) is not a straight
    # pick-and-place: the expert's plan.
    scriptable = len(env.frames) == 2 and env.task.checks.final is None
    for carry_handle, rotation in itertools.product(CARRY_HANDLES, GRASP_ROTATIONS):
        if not scriptable:
            break
        env.reset()
        plan = scripted_plan(env, rotation, carry_handle)
        failed_at, _ = check_ik(task, situation, plan, env=env)
        if failed_at is not None:
            continue
        runs += 1
        if envs.run_trial(task, situation, plan, env=env).success:
            return plan
        if runs >= max_trials:
            break
    from envs.expert.run import run_expert

    return run_expert(task, situation, np.random.default_rng(0)).plan.plan
