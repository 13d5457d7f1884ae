"""Watch a scripted plan act in ``flower_in_vase`` through the dm_env interface.

Run from a checkout with a display and the ``dm`` extra (``pip install -e '.[dm]'``):
``PYTHONPATH=. MUJOCO_GL=glfw python examples/dm_viewer.py``. Headless (``--no-viewer``), the same
policy runs in a plain dm_env loop and the return is printed.

The env is ``envs.dm_env_for(task, rng, situation=...)``: the Gymnasium env's actions,
observations and success judgement behind a ``dm_env.Environment``, with ``env.physics`` for
dm_control's viewer. The policy replays the test suite's scripted plan (``tests/scripted_plans``)
at 10 Hz; any callable from a ``TimeStep`` to an (8,) pose action works the same way.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import envs

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from scripted_plans import find_scripted_plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="flower_in_vase", choices=envs.task_names())
    parser.add_argument("--no-viewer", action="store_true", help="run headless, print the return")
    args = parser.parse_args()
    situation = envs.situation_set(args.task, "train")[0]
    env = envs.dm_env_for(args.task, np.random.default_rng(0), situation=situation)
    policy = env.plan_policy(find_scripted_plan(args.task, situation))
    if not args.no_viewer:
        from dm_control import viewer

        viewer.launch(env, policy=policy)
        return
    time_step = env.reset()
    total = 0.0
    while not time_step.last():
        time_step = env.step(policy(time_step))
        total += time_step.reward
    print(f"return {total}, discount {time_step.discount}, reason {env.info['reason']}")


if __name__ == "__main__":
    main()
