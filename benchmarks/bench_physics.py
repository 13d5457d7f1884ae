"""Raw ``mj_step`` throughput of each task scene (no control, no Python work per step).

Run: ``.venv/bin/python benchmarks/bench_physics.py``. Prints steps/s and the real-time factor
per task, for the resting scene (arms at reset with their torques held at ``qfrc_bias`` of the
reset state, the object resting in the source).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

import envs

N_STEPS = 5000
REPEATS = 3


def bench(task: str) -> tuple[float, int]:
    env = envs.make(task, envs.situation_set(task, "train")[0])
    m, d = env.model, env.data
    best = np.inf
    for _ in range(REPEATS):
        env.reset()
        arms = np.concatenate([env.ids.right.actuators, env.ids.left.actuators])
        dofs = np.concatenate([env.ids.right.dof, env.ids.left.dof])
        d.ctrl[arms] = d.qfrc_bias[dofs]
        start = time.perf_counter()
        for _ in range(N_STEPS):
            mujoco.mj_step(m, d)
        best = min(best, time.perf_counter() - start)
    return N_STEPS / best, int(d.ncon)


def main() -> None:
    print(f"mujoco {mujoco.__version__}, {N_STEPS} steps, best of {REPEATS}")
    for task in envs.task_names():
        rate, ncon = bench(task)
        dt = envs.get_task(task).config.physics_dt
        print(
            f"{task:18s} {rate:10.0f} steps/s  {rate * dt:6.1f}x real time  "
            f"(dt {dt * 1e3:g} ms, {ncon} contacts at rest)"
        )


if __name__ == "__main__":
    main()
