"""One video per task (the expert on a random20 situation) and a contact sheet with it and the
same situation's fwmg trial (``fwmg render``): ``MUJOCO_GL=egl python
results/beyond_tasks/render_examples.py TASK INDEX CAMERA``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import envs
from envs.expert.run import run_expert
from envs.render import render_trial
from experiments.plots import plot_contact_sheet
from experiments.runner import spawn_key

task, index, camera = sys.argv[1], int(sys.argv[2]), sys.argv[3]
out = Path("results/beyond_tasks") / task / "videos"
situation = envs.situation_set(task, "random20")[index]
run = run_expert(task, situation, np.random.default_rng(spawn_key(0, task, "expert", index)))
name = f"{task}_expert_random20{index:03d}"
expert = render_trial(
    task, situation, run.plan.plan, out, name, cameras=(camera,), width=320, height=240, fps=10.0
)
fwmg_name = f"{task}_fwmg_random20{index:03d}"
subprocess.run(
    ["fwmg", "render", "--task", task, "--method", "fwmg", "--situations", "random20",
     "--index", str(index), "--demos", "results/beyond_tasks/demos", "--out", str(out / f"{fwmg_name}.mp4"),
     "--size", "320x240", "--fps", "10", "--camera", camera, "--jobs", "1", "--no-progress"],
    check=True,
)  # fmt: skip


def in_time(frames: list[Path]) -> list[Path]:
    """Key frames in time order (``..._t<time>_...`` first, ``..._end_...`` last)."""
    return sorted(frames, key=lambda p: ("_end_" in p.name, p.name))


fwmg_frames = in_time(list(out.glob(f"{fwmg_name}*.png")))
rows = [json.loads(line) for line in (out.parent / "trials.jsonl").read_text().splitlines()]
fwmg_row = next(
    r for r in rows if r["method"] == "fwmg" and not r["variant"] and r["situation"] == index
)
examples = [
    (f"expert {expert.outcome.reason or 'success'}", in_time(list(expert.key_frames))),
    (f"fwmg {fwmg_row['reason'] or 'success'}", fwmg_frames),
]
print(
    plot_contact_sheet(examples, Path("results/beyond_tasks") / f"contact_sheet_{task}.png", task)
)
print(expert.video, expert.outcome.reason)
