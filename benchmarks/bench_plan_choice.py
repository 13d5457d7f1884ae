"""What the ``feasible`` reference rule costs: the robot's IK check of candidate plans against
the trial that follows.

Per situation of a task's ``random20`` set, with the frame-weighted method fitted on the
protocol's two training demos (``results/demos`` if there, else recorded into a temporary
folder), measures in one run:

* generating the nearest references' plan (``generate_motion``);
* one IK check of a plan (``envs.check_ik`` through ``plan_rules.ik_check``: the trial's IK over
  the plan, no physics), on the trial's own scene (built once, as in the pipeline);
* choosing the plan under ``feasible`` (every candidate generated and checked until one
  passes), and how many plans that took;
* the trial itself (``envs.run_trial`` of the chosen plan).

Prints the medians and the ratio of the choice to the trial.

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/bench_plan_choice.py [--task T] [--n N]``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import envs
from envs.sim.plan import Plan
from experiments.demos import dataset_files
from experiments.motion import fit_segmented
from experiments.plan_choice import choose_plan, generate_motion
from experiments.plan_options import PlanOptions
from experiments.plan_rules import ik_check
from experiments.situations import situation_frames
from experiments.trial_spec import FitSpec

ROOT = Path(__file__).resolve().parents[1]


def train_demos(task: str, scratch: Path) -> list[str]:
    cached = ROOT / "results" / "demos" / task / "train"
    if (cached / "index.json").is_file():
        return dataset_files(cached)
    from envs.expert.recording import record_dataset

    record_dataset(task, "train", scratch / task / "train", seed=0)
    return dataset_files(scratch / task / "train")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="flower_in_vase")
    parser.add_argument("--n", type=int, default=20, help="situations of random20 (default 20)")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as scratch:
        files = train_demos(args.task, Path(scratch))
        motion = fit_segmented(FitSpec(task=args.task, method="fwmg", demos=tuple(files), seed=0))
    times: dict[str, list[float]] = {"generate": [], "check": [], "choose": [], "trial": []}
    plans, passed = [], 0
    for situation in envs.situation_set(args.task, "random20")[: args.n]:
        frames = situation_frames(args.task, situation)
        rng = np.random.default_rng(0)
        t0 = time.perf_counter()
        nearest = generate_motion(motion, frames, rng)
        times["generate"].append(time.perf_counter() - t0)
        # One scene for the checks and the trial, as in the pipeline (SimPipeline.trial).
        env = envs.make(args.task, situation)
        feasible = ik_check(args.task, situation, env)
        t0 = time.perf_counter()
        feasible(nearest)
        times["check"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        chosen = choose_plan(motion, frames, rng, PlanOptions(), lambda f=feasible: f)
        times["choose"].append(time.perf_counter() - t0)
        plans.append(chosen.checked)
        passed += bool(chosen.feasible)
        env.reset()
        t0 = time.perf_counter()
        envs.run_trial(args.task, situation, Plan.from_trajectory(chosen.trajectory), env=env)
        times["trial"].append(time.perf_counter() - t0)

    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{args.task}, {len(plans)} situations of random20, fwmg on 2 training demos")
    print(f"{'step':<44} {'median':>10}")
    print(f"{'generate the nearest plan':<44} {med['generate'] * 1e3:>8.1f} ms")
    print(f"{'IK check of one plan (no physics)':<44} {med['check'] * 1e3:>8.1f} ms")
    print(f"{'choose under feasible (generate + checks)':<44} {med['choose'] * 1e3:>8.1f} ms")
    print(f"{'trial of the chosen plan (run_trial)':<44} {med['trial'] * 1e3:>8.1f} ms")
    print(f"{'choice / trial':<44} {med['choose'] / med['trial']:>10.2f}")
    print(
        f"plans checked per situation: mean {np.mean(plans):.2f}, max {max(plans)}; "
        f"a feasible plan found in {passed}/{len(plans)}"
    )


if __name__ == "__main__":
    main()
