"""Videos of one situation of the 200 and a contact sheet of them: `MUJOCO_GL=egl python
results/beyond_tasks/render_examples.py TASK INDEX CAMERA ROWS_DIR [ITEM ...]`, an ITEM being
`expert` or `METHOD[@ORIENTATION][/two-frames]` (default: expert, fwmg, fwmg@learned;
`/two-frames`: the demos without the obstacle's frame, ROWS_DIR/demos_two_frames).

A method's video is its trial of the run: the same trial spec (`experiments.pipeline`), so the
same plan, filmed by `envs.render.render_trial`; the situations are the run's: the 200 sampled
from seed 0 (`experiments.situations.situations_of`, or `ROWS_DIR/.situations_<task>_200_0_static.json`
where an older `run_groups.py` wrote them). The expert's video is its trial of the run too (`experiments.expert_method.run_expert_spec`). Writes `results/beyond_tasks/videos/` (not committed) and
`results/beyond_tasks/contact_sheet_<task>.png`."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import envs
import experiments.pipeline as pipeline
from envs.render import render_trial
from envs.sim.plan import Plan
from experiments.expert_method import run_expert_spec
from experiments.motion import fit_segmented
from experiments.plan_options import PlanOptions
from experiments.plots import plot_contact_sheet
from experiments.situations import situations_of
from experiments.trial_pipeline import choose_spec_plan, spec_trial_config

HERE = Path("results/beyond_tasks")
task, index, camera, rows = sys.argv[1], int(sys.argv[2]), sys.argv[3], Path(sys.argv[4])
wanted = sys.argv[5:] or ["expert", "fwmg", "fwmg@learned"]
out = HERE / "videos"
cache = rows / f".situations_{task}_200_0_static.json"
if cache.exists():
    situations = [envs.Situation.from_dict(d) for d in json.loads(cache.read_text())]
else:
    situations = situations_of(task, 200, 0)
pipeline.situations_of = lambda *_: situations


def in_time(frames: list[Path]) -> list[Path]:
    """Key frames in time order (``..._t<time>_...`` first, ``..._end_...`` last)."""
    return sorted(frames, key=lambda p: ("_end_" in p.name, p.name))


def film(name: str, plan: Plan, config: object = None) -> tuple[str, list[Path]]:
    shot = render_trial(
        task, situations[index], plan, out, name, cameras=(camera,), width=320, height=240,
        fps=10.0, config=config,  # type: ignore[arg-type]
    )  # fmt: skip
    verdict = shot.outcome.reason or "success"
    print(shot.video, verdict)
    return verdict, in_time(list(shot.key_frames))


examples = []
for item in wanted:
    if item == "expert":  # its trial of the run: the same spec, so the same plan
        given = pipeline.prepare_demos(task, rows, 0, sets=("train",))
        spec = pipeline.evaluation_specs(task, ["expert"], 200, given, 0, PlanOptions())[index]
        run = run_expert_spec(spec)
        verdict, frames = film(f"{task}_expert_{index:03d}", run.plan.plan, spec_trial_config(spec))
        examples.append((f"expert\n{verdict}", frames))
        continue
    spec_text, _, demos = item.partition("/")
    method, _, orientation = spec_text.partition("@")
    folder = rows / ("demos_two_frames" if demos == "two-frames" else "demos")
    given = pipeline.prepare_demos(task, rows, 0, demos_dir=str(folder), sets=("train",))
    options = PlanOptions(orientation=orientation) if orientation else PlanOptions()
    spec = pipeline.evaluation_specs(task, [method], 200, given, 0, options)[index]
    chosen = choose_spec_plan(fit_segmented(spec.fit), spec)
    name = "_".join(filter(None, [task, method, orientation, demos, f"{index:03d}"]))
    plan = Plan.from_trajectory(chosen.trajectory)
    verdict, frames = film(name, plan, spec_trial_config(spec))
    examples.append((f"{item.replace('@', ', ').replace('/', ', ')}\n{verdict}", frames))
print(plot_contact_sheet(examples, HERE / f"contact_sheet_{task}.png", task.replace("_", " ")))
