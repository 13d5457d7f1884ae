"""The 200-situation runs of results/situations200 in priority order (the same trials as
`fwmg evaluate --task flower_in_vase,roller_on_holder --method M --situations 200 --seed 0
--plan-rules R --jobs 2`), situations sampled once per task (the pipeline caches them,
`experiments.situation_cache`), trials run in groups so that the most important ones finish
first. Run from the frozen tree: PYTHONPATH=<tree> python run_groups.py OUT [previous].

`entry-hold` (this revision's run): the learners under today's shared rules (an insertion's
orientation held from the demos' entry into the target), the roller first, and frame-weighted
under `release-orientation` on this machine (the rules of the grasp-side run, to pair the two
machines' rows). Without an argument: the shared rules' rows of every learner (commit 3818c40,
the grasp sides). With `previous`: every group of the previous run (commit fa9f7cd: the
expert, and every method under the shared rules with the quarter turns and under the paper
rules).
"""

import sys
import time
from pathlib import Path

import experiments.pipeline as pipeline
from experiments.executors import make_process_pool
from experiments.plan_options import PlanOptions


def main() -> None:
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    tasks = ["flower_in_vase", "roller_on_holder"]
    mode = sys.argv[2] if len(sys.argv) > 2 else ""
    shared, paper = PlanOptions(), PlanOptions(rules="paper")
    release = PlanOptions(rules="release-orientation")
    rest = ["fixed-f2-0", "fixed-f2-1", "linear-f2", "switch-f2", "dmp", "fwmg-direct"]
    lo, hi = range(0, 100), range(100, 200)
    everything = range(0, 200)
    others = ["tpgmm", *rest]
    groups = [
        (["fwmg", "tpgmm-augmented"], [shared], everything),
        (["expert"], [shared], lo),
        (["fwmg", "tpgmm-augmented"], [paper], everything),
        (others, [shared], lo),
        (["expert"], [shared], hi),
        (others, [paper], lo),
        (others, [shared], hi),
        (others, [paper], hi),
    ]
    if mode == "entry-hold":
        roller, flower = ["roller_on_holder"], ["flower_in_vase"]
        weak = ["tpgmm", "fixed-f2-1", "linear-f2", "dmp", "fixed-f2-0"]
        groups = [
            (["fwmg", "tpgmm-augmented"], [shared], everything, roller),
            (["fwmg", "tpgmm-augmented"], [shared], everything, flower),
            (["fwmg"], [release], everything, roller),
            (["switch-f2", "fwmg-direct"], [shared], everything, roller),
            (["switch-f2", "fwmg-direct"], [shared], everything, flower),
            *[([m], [shared], lo, tasks) for m in weak],
            (["expert"], [shared], everything, tasks),
            (["fwmg"], [release], everything, flower),
        ]
    elif not mode:  # the grasp-side run: the learners under the shared rules
        weak = ["tpgmm", "fixed-f2-1", "linear-f2", "dmp", "fixed-f2-0"]
        groups = [
            (["fwmg", "tpgmm-augmented"], [shared], everything),
            (["fwmg-direct"], [shared], everything),
            (["switch-f2"], [shared], everything),
            *[([m], [shared], lo) for m in weak],
            *[([m], [shared], hi) for m in weak],
        ]
    demos = {t: pipeline.prepare_demos(t, out, 0, sets=("train",), progress=False) for t in tasks}
    pool = make_process_pool(2)
    try:
        for group in groups:
            methods, options, chunk = group[:3]
            group_tasks = group[3] if len(group) > 3 else tasks
            t0 = time.time()
            specs = [
                s
                for t in group_tasks
                for o in options
                for s in pipeline.evaluation_specs(t, methods, 200, demos[t], 0, o)
                if s.situation in chunk
            ]
            label = f"{group_tasks} {methods} {[o.rules for o in options]} {chunk}"
            print(f"=== {time.strftime('%T')} {label}: {len(specs)} trials", flush=True)
            report = pipeline.run_evaluation(specs, out, executor=pool, jobs=2, progress=False)
            print(
                f"=== {time.strftime('%T')} done: {report.new} new, {report.skipped} skipped,"
                f" {time.time() - t0:.0f} s",
                flush=True,
            )
    finally:
        pool.shutdown(cancel_futures=True)


if __name__ == "__main__":
    main()
