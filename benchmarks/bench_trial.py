"""Closed-loop trial throughput against raw ``mj_step`` throughput of the same scene.

Measures, in one run and on the same flower-in-vase scene (the first ``train`` situation):

* raw: ``mj_step`` from the initial state with the arms' torques held at their initial gravity
  compensation (no Python between steps), simulated seconds per wall second;
* closed loop: a scripted pick-and-place trial (``envs.run_trial``: IK at the control rate,
  impedance at every physics step, contact monitoring), simulated seconds per wall second;
* their ratio (target >= 0.5) and the wall time of the trial.

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/bench_trial.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

import envs
from envs.plan import Plan


def scripted_plan(env: envs.TaskEnv) -> Plan:
    """Approach, grasp, lift along the source axis, carry, insert along the target axis, release."""
    p0, q0 = env.tcp_pose()
    pg, qg = env.grasp_pose()
    pp, qp = env.place_pose()
    source, target = env.frames
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, qg)
    tool_z = R.reshape(3, 3)[:, 2]
    pre = pg - 0.12 * tool_z
    lift = pg + 0.2 * source.A[:, 2]
    place = pp + 0.005 * target.A[:, 2]
    preplace = place + 0.2 * target.A[:, 2]
    P = [p0, pre, pg, pg, lift, preplace, place, place]
    Q = [q0, qg, qg, qg, qg, qp, qp, qp]
    G = [0, 0, 0, 1, 1, 1, 1, 0]
    return Plan(np.array(P), np.array(Q), np.array(G, dtype=float))


def raw_step_rate(env: envs.TaskEnv, n_steps: int) -> float:
    """Simulated seconds per wall second of bare ``mj_step`` on the scene."""
    env.reset()
    m, d, ids = env.model, env.data, env.ids
    for arm in (ids.right, ids.left):
        d.ctrl[arm.actuators] = d.qfrc_bias[arm.dof]
    t0 = time.perf_counter()
    for _ in range(n_steps):
        mujoco.mj_step(m, d)
    wall = time.perf_counter() - t0
    return n_steps * m.opt.timestep / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--repeat", type=int, default=3, help="trials / raw runs to take the best of"
    )
    args = parser.parse_args()
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    env = envs.make(task, situation)
    plan = scripted_plan(env)
    raw, closed, walls, outcome = [], [], [], None
    for _ in range(args.repeat):
        raw.append(raw_step_rate(env, 5000))
        env.reset()
        outcome = envs.run_trial(task, situation, plan, env=env)
        closed.append(outcome.sim_time_s / outcome.wall_time_s)
        walls.append(outcome.wall_time_s)
    assert outcome is not None
    result = {
        "task": task,
        "trial_success": outcome.success,
        "trial_reason": outcome.reason,
        "sim_time_s": round(outcome.sim_time_s, 3),
        "trial_wall_time_s": round(min(walls), 3),
        "raw_sim_s_per_wall_s": round(max(raw), 1),
        "closed_loop_sim_s_per_wall_s": round(max(closed), 1),
        "ratio": round(max(closed) / max(raw), 3),
        "target_ratio": 0.5,
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
