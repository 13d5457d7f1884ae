"""Closed-loop trial throughput against raw ``mj_step`` throughput of the same scene.

Measures, in one run, on the flower-in-vase scene of the first ``train`` situation:

* closed loop: the scripted pick-and-place trial of ``tests/scripted_plans.py``
  (``envs.run_trial``: IK at the control rate, joint impedance at every physics step, contacts
  checked at every physics step), simulated seconds per wall second, and its wall time;
* raw, replayed: bare ``mj_step`` from the same initial state with the very control sequence
  the closed loop applied (recorded in a separate run), one ``ctrl`` copy between steps: the
  physics of the same motion with the same contacts, without any controller;
* raw, at rest: bare ``mj_step`` from the initial state with the arms' torques fixed to their
  initial gravity compensation (few contacts: an optimistic physics rate);
* the ratios closed loop / raw (target >= 0.5). Best of ``--repeat`` runs of each.

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/bench_trial.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

import envs
from envs.sim.control import JointImpedance

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from scripted_plans import find_scripted_plan


def raw_rate_at_rest(env: envs.TaskEnv, n_steps: int) -> float:
    """Simulated seconds per wall second of bare ``mj_step`` with constant torques."""
    env.reset()
    m, d, ids = env.model, env.data, env.ids
    for arm in (ids.right, ids.left):
        d.ctrl[arm.actuators] = d.qfrc_bias[arm.dof]
    t0 = time.perf_counter()
    for _ in range(n_steps):
        mujoco.mj_step(m, d)
    return n_steps * m.opt.timestep / (time.perf_counter() - t0)


def recorded_controls(task: str, situation: envs.Situation, plan: envs.Plan) -> np.ndarray:
    """(n_steps, nu) the ``ctrl`` of every physics step of the closed-loop trial."""
    rows: list[np.ndarray] = []
    apply = JointImpedance.apply

    def recording_apply(self: JointImpedance, data: mujoco.MjData) -> None:
        apply(self, data)
        rows.append(data.ctrl.copy())

    JointImpedance.apply = recording_apply  # type: ignore[method-assign]
    try:
        envs.run_trial(task, situation, plan)
    finally:
        JointImpedance.apply = apply  # type: ignore[method-assign]
    return np.array(rows)


def raw_rate_replay(env: envs.TaskEnv, controls: np.ndarray) -> float:
    """Simulated seconds per wall second of bare ``mj_step`` replaying ``controls``."""
    env.reset()
    m, d = env.model, env.data
    t0 = time.perf_counter()
    for ctrl in controls:
        d.ctrl[:] = ctrl
        mujoco.mj_step(m, d)
    return len(controls) * m.opt.timestep / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs to take the best of")
    args = parser.parse_args()
    task = "flower_in_vase"
    situation = envs.situation_set(task, "train")[0]
    plan = find_scripted_plan(task, situation)
    env = envs.make(task, situation)
    controls = recorded_controls(task, situation, plan)
    closed, walls, replay, rest = [], [], [], []
    outcome = None
    for _ in range(args.repeat):
        env.reset()
        outcome = envs.run_trial(task, situation, plan, env=env)
        closed.append(outcome.sim_time_s / outcome.wall_time_s)
        walls.append(outcome.wall_time_s + outcome.build_time_s)
        replay.append(raw_rate_replay(env, controls))
        rest.append(raw_rate_at_rest(env, 5000))
    assert outcome is not None
    best = max(closed)
    result = {
        "task": task,
        "trial_success": outcome.success,
        "trial_reason": outcome.reason,
        "sim_time_s": round(outcome.sim_time_s, 3),
        "trial_wall_time_s": round(min(walls), 3),
        "closed_loop_sim_s_per_wall_s": round(best, 1),
        "raw_replay_sim_s_per_wall_s": round(max(replay), 1),
        "raw_at_rest_sim_s_per_wall_s": round(max(rest), 1),
        "ratio_vs_replay": round(best / max(replay), 3),
        "ratio_vs_rest": round(best / max(rest), 3),
        "target_ratio": 0.5,
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
