"""One video per task and method and a contact sheet of them, on one of the 200 situations
(`fwmg render`, the run's demos): `MUJOCO_GL=egl python results/beyond_tasks/render_examples.py
TASK INDEX CAMERA ROWS_DIR [METHOD[@ORIENTATION] ...]` (default: expert, fwmg,
fwmg@learned). Writes `results/beyond_tasks/videos/` (not committed) and
`results/beyond_tasks/contact_sheet_<task>.png`."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from experiments.plots import plot_contact_sheet

HERE = Path("results/beyond_tasks")
task, index, camera, rows = sys.argv[1], int(sys.argv[2]), sys.argv[3], Path(sys.argv[4])
wanted = sys.argv[5:] or ["expert", "fwmg", "fwmg@learned"]
out = HERE / "videos"


def in_time(frames: list[Path]) -> list[Path]:
    """Key frames in time order (``..._t<time>_...`` first, ``..._end_...`` last)."""
    return sorted(frames, key=lambda p: ("_end_" in p.name, p.name))


examples = []
for item in wanted:
    method, _, orientation = item.partition("@")
    name = f"{task}_{method}{'_' + orientation if orientation else ''}_{index:03d}"
    command = [
        "fwmg", "render", "--task", task, "--method", method, "--situations", "200",
        "--seed", "0", "--index", str(index), "--demos", str(rows / "demos"),
        "--out", str(out / f"{name}.mp4"), "--size", "320x240", "--fps", "10",
        "--camera", camera, "--jobs", "1", "--no-progress",
    ]  # fmt: skip
    if orientation:
        command += ["--orientation", orientation]
    done = subprocess.run(command, check=True, capture_output=True, text=True)
    print(done.stdout.strip())
    outcome = done.stdout.strip().splitlines()[0].split("]: ", 1)[-1]
    label = f"{item.replace('@', ', ')}\n{outcome[:30]}"
    examples.append((label, in_time(list(out.glob(f"{name}*.png")))))
print(plot_contact_sheet(examples, HERE / f"contact_sheet_{task}.png", task.replace("_", " ")))
