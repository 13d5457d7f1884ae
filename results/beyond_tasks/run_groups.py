"""The runs of results/beyond_tasks in priority order: the same trials as `run.sh` (the same
specs, the same rows), with each task's 200 situations sampled once (the pipeline caches them,
`experiments.situation_cache`) and one process pool, so that the rows the issue asks for
finish first. Run from the frozen tree:
`PYTHONPATH=<tree> MUJOCO_GL=egl python results/beyond_tasks/run_groups.py OUT`.

`run_groups.py OUT --current-rules`: the headline rows again (:data:`CURRENT_GROUPS`) from a
tree at today's shared plan rules (the source frame turned to the object's grasp sides, 8 turns
per demo), on the same 200 situations and demos, for `sides_paired.md`: on
`flower_past_obstacle` the expert, fwmg, fwmg with the paper's two frames, fwmg-direct and
augmented TP-GMM; on `cup_pour` the expert and fwmg with the learned orientation (the only
fwmg that pours).

`run_groups.py OUT --cup`: every `cup_pour` row (:data:`CUP_GROUPS`, all 200 situations) from a
tree with the flared cup (commit fa6a34d on): the expert and fwmg, fwmg with the learned
orientation, the other learners with it, the other learners under paced-slerp (which never
tilts the cup) last."""

import sys
import time
from pathlib import Path

import experiments.pipeline as pipeline
from experiments.drop_frames import drop_frames
from experiments.executors import make_process_pool
from experiments.plan_options import PlanOptions

OBSTACLE, CUP = "flower_past_obstacle", "cup_pour"
DEFAULT, LEARNED = PlanOptions(), PlanOptions(orientation="learned")
OTHERS = ["fwmg-direct", "tpgmm", "tpgmm-augmented", "dmp"]
FIRST, SECOND, ALL = range(0, 100), range(100, 200), range(0, 200)
GROUPS = [  # (task, methods, plan options, two frames, situations), most important first
    (OBSTACLE, ["expert", "fwmg", *OTHERS], DEFAULT, False, ALL),
    (OBSTACLE, ["fwmg"], LEARNED, False, ALL),
    (OBSTACLE, ["fwmg"], DEFAULT, True, ALL),
    (CUP, ["expert", "fwmg"], DEFAULT, False, ALL),
    (CUP, ["fwmg"], LEARNED, False, ALL),
    (CUP, ["fwmg-direct", "dmp"], DEFAULT, False, FIRST),
    (CUP, ["tpgmm-augmented"], LEARNED, False, FIRST),
    (CUP, ["tpgmm-augmented"], DEFAULT, False, FIRST),
    (CUP, ["fwmg-direct"], LEARNED, False, FIRST),
    (CUP, ["tpgmm"], DEFAULT, False, FIRST),
    (CUP, ["tpgmm", "dmp"], LEARNED, False, FIRST),
    (CUP, OTHERS, DEFAULT, False, SECOND),
    (CUP, OTHERS, LEARNED, False, SECOND),
    (OBSTACLE, OTHERS, LEARNED, False, ALL),
]
CURRENT_GROUPS = [
    (OBSTACLE, ["expert", "fwmg"], DEFAULT, False, ALL),
    (OBSTACLE, ["fwmg"], DEFAULT, True, ALL),
    (CUP, ["expert"], DEFAULT, False, ALL),
    (CUP, ["fwmg"], LEARNED, False, ALL),
    (OBSTACLE, ["fwmg-direct", "tpgmm-augmented"], DEFAULT, False, ALL),
]

CUP_GROUPS = [
    (CUP, ["expert", "fwmg"], DEFAULT, False, ALL),
    (CUP, ["fwmg"], LEARNED, False, ALL),
    (CUP, OTHERS, LEARNED, False, ALL),
    (CUP, OTHERS, DEFAULT, False, ALL),
]
MODES = {"--current-rules": CURRENT_GROUPS, "--cup": CUP_GROUPS}


def main() -> None:
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    if sys.argv[2:] and sys.argv[2] not in MODES:
        sys.exit(f"run_groups.py: unknown mode {sys.argv[2]}; modes: {', '.join(MODES)}")
    groups = MODES[sys.argv[2]] if sys.argv[2:] else GROUPS
    demos = {
        t: pipeline.prepare_demos(t, out, 0, sets=("train",), progress=False)
        for t in dict.fromkeys(group[0] for group in groups)
    }
    two_demos = None
    if any(group[3] for group in groups):
        two = out / "demos_two_frames" / OBSTACLE / "train"
        if not (two / "index.json").exists():
            drop_frames(out / "demos" / OBSTACLE / "train", two, keep=3)
        two_demos = pipeline.prepare_demos(
            OBSTACLE, out, 0, demos_dir=str(out / "demos_two_frames"), sets=("train",),
            progress=False,
        )  # fmt: skip
    pool = make_process_pool(2)
    try:
        for task, methods, options, two_frames, chunk in groups:
            t0 = time.time()
            given = two_demos if two_frames and two_demos is not None else demos[task]
            every = pipeline.evaluation_specs(task, methods, 200, given, 0, options)
            specs = [s for s in every if s.situation in chunk]
            where = out / "two_frames" if two_frames else out
            label = (
                f"{task} {methods} {options.variant or 'defaults'}{' two frames' * two_frames}"
                f" situations {chunk.start}-{chunk.stop - 1}"
            )
            print(f"=== {time.strftime('%T')} {label}: {len(specs)} trials", flush=True)
            report = pipeline.run_evaluation(specs, where, executor=pool, jobs=2, progress=False)
            print(
                f"=== {time.strftime('%T')} done: {report.new} new, {report.skipped} skipped,"
                f" {time.time() - t0:.0f} s",
                flush=True,
            )
    finally:
        pool.shutdown(cancel_futures=True)


if __name__ == "__main__":
    main()
