"""``python -m experiments.jit_warmup`` (run by ``make install``) compiles every numba kernel a
trial, a situation draw, the fits and J_DTW use: after it, that work compiles nothing more."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from experiments.jit_warmup import KERNEL_MODULES, compiled_signatures

REAL_WORK = """
import json, sys
import numpy as np
from experiments.jit_warmup import compiled_signatures, warm_up
warm_up()
before = compiled_signatures()
import envs
from envs.expert.run import run_expert
from experiments.demos import dataset_files, load_demonstrations
from experiments.motion import fit_transport, generate_transport, jdtw
from experiments.segments import transport_segment
task = "flower_in_vase"
run_expert(task, envs.situation_set(task, "train")[0], np.random.default_rng(0))
envs.sample_situations(task, 1, envs.sampled_rng(task, 3))
demos = load_demonstrations(dataset_files(sys.argv[1]))
for method in ("fwmg", "tpgmm"):
    model = fit_transport(method, task, demos, 0)
    segment = transport_segment(demos[0])
    jdtw(generate_transport(model, segment.frames, np.random.default_rng(0)).positions,
         segment.positions)
print(json.dumps([before, compiled_signatures()]))
"""


def test_every_kernel_module_is_listed() -> None:
    import experiments.jit_warmup as warmup

    counts = compiled_signatures()
    assert {name.rsplit(".", 1)[0] for name in counts} == set(KERNEL_MODULES)
    root = Path(warmup.__file__).resolve().parents[1]
    using = {
        ".".join(path.relative_to(root).with_suffix("").parts)
        for package in ("fwmg", "envs", "experiments")
        for path in (root / package).rglob("*.py")
        if "numba.njit" in path.read_text()
    }
    assert using == set(KERNEL_MODULES)


def test_a_trial_a_draw_and_the_fits_compile_nothing_after_the_warm_up(
    train_demos_copy,
) -> None:
    demos = train_demos_copy("flower_in_vase") / "flower_in_vase" / "train"
    run = subprocess.run(
        [sys.executable, "-c", REAL_WORK, str(demos)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    before, after = json.loads(run.stdout.strip().splitlines()[-1])
    assert after == before
