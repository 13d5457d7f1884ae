"""Re-generation latency of online replanning (``--replan online``) at the rate it runs at.

Per task and method (fwmg, TP-GMM, augmented TP-GMM), fitted on the protocol's two training
demos (``results/demos`` if there, else recorded into a temporary folder), over the moving
situations of the task's stored ``random20`` set: frame 2 is swept along each situation's target
motion in the steps a 50 Hz tracker sees (``envs.target_motion``; the left arm's joint path, its
container frame by forward kinematics), and each step is re-generated as a trial does. Measured,
one run, one process:

* **transport segment**: the method's transport-and-place segment in the frames (source,
  frame 2) (``Segmented.methods[1].generate``): the target of issue 17, p99 at most 2 ms;
* **whole plan**: what a replanning trial calls (``experiments.trial_pipeline.online_replanner``:
  both segments, the orientation rule, the release dwell).

Prints median and p99 (ms) and the budget of one period at the rate used.

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/bench_replan.py [--task T] [--steps N]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from bench_plan_choice import train_demos  # benchmarks/ is on the path of a script

import envs
from envs.moving_sets import moving_situation_set
from experiments.motion import fit_segmented
from experiments.plan_choice import plan_candidates
from experiments.plan_options import REPLAN_RATE_HZ, PlanOptions
from experiments.runner import FitSpec
from experiments.situations import situation_frames
from experiments.trial_pipeline import online_replanner
from fwmg import Frame

METHODS = ("fwmg", "tpgmm", "tpgmm-augmented")


def observed_frames(task: str, situation: envs.Situation, rate_hz: float) -> list[Frame]:
    """Frame 2 along the situation's target motion, at the tracker's rate."""
    motion = situation.motion
    assert motion is not None
    env = envs.make(task, situation)
    m, d, ids = env.model, env.data, env.ids
    q0 = np.asarray(situation.left_q)
    out = []
    for t in np.arange(0.0, motion.duration_s, 1.0 / rate_hz):
        d.qpos[ids.left.qpos] = motion.left_command(q0, motion.delay_s + t)[0]
        mujoco.mj_kinematics(m, d)
        site = ids.target_site
        out.append(Frame(d.site_xmat[site].reshape(3, 3), d.site_xpos[site].copy()))
    return out


def percentiles(samples: list[float]) -> tuple[float, float]:
    ms = np.asarray(samples) * 1e3
    return float(np.median(ms)), float(np.percentile(ms, 99))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="all")
    parser.add_argument("--situations", type=int, default=5, help="moving random20 situations")
    args = parser.parse_args()
    tasks = envs.task_names() if args.task == "all" else [args.task]
    rate = REPLAN_RATE_HZ
    print(f"re-generation at {rate:g} Hz: one period is {1e3 / rate:.0f} ms")
    print(f"{'task':18} {'method':16} {'calls':>6} {'segment med':>12} {'segment p99':>12} "
          f"{'plan med':>9} {'plan p99':>9}")  # fmt: skip
    with tempfile.TemporaryDirectory() as scratch:
        for task in tasks:
            files = train_demos(task, Path(scratch))
            situations = moving_situation_set(task, "random20")[: args.situations]
            for method in METHODS:
                motion = fit_segmented(
                    FitSpec(task=task, method=method, demos=tuple(files), seed=0)
                )
                segment = motion.model.methods[1]
                seg_times: list[float] = []
                plan_times: list[float] = []
                for situation in situations:
                    frames = situation_frames(task, situation)
                    candidate = plan_candidates(motion, frames)[0]
                    replan = online_replanner(
                        motion, frames, candidate, PlanOptions(replan="online"),
                        lambda: np.random.default_rng(0),
                    ).generate  # fmt: skip
                    ref = None if candidate.segments is None else candidate.segments[1]
                    kwargs = {} if ref is None else {"reference": ref}
                    for frame2 in observed_frames(task, situation, rate):
                        t0 = time.perf_counter()
                        segment.generate([frames[1], frame2, *frames[3:]], **kwargs)
                        seg_times.append(time.perf_counter() - t0)
                        t0 = time.perf_counter()
                        replan(frame2)
                        plan_times.append(time.perf_counter() - t0)
                s_med, s_p99 = percentiles(seg_times)
                p_med, p_p99 = percentiles(plan_times)
                print(f"{task:18} {method:16} {len(seg_times):6d} {s_med:10.3f}ms {s_p99:10.3f}ms "
                      f"{p_med:7.3f}ms {p_p99:7.3f}ms")  # fmt: skip


if __name__ == "__main__":
    main()
