"""Baselines tuned on training data: the choice, its fit time and the validation J_DTW.

For each task, on the protocol's transport segments (2 training demos, 4 validation demos):
TP-GMM and augmented TP-GMM (a) with the paper's fixed 6 components / reg 1e-6 and (b) with
``n_components="auto"``, ``reg="auto"`` (chosen on the training set only, see
``docs/baseline_tuning.md``). Validation demos are used only to report the error, after the fit.

Run::

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_baseline_tuning.py [--demos results/demos]

``--demos``: a folder with ``<task>/{train,validation}`` (``fwmg record`` or ``make run``
writes them); default ``results/demos`` where it holds the task, else the protocol's demos are
recorded into a temporary folder (``make bench`` on a fresh clone).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from experiments.demos import dataset_files, load_demonstrations, record_protocol_demos
from experiments.motion import fit_transport
from experiments.segments import transport_segment
from fwmg import dtw_distance, method_settings

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = {"fixed 6 / 1e-6": {"n_components": 6, "reg": 1e-6}, "tuned": {}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--demos", default=None, help="directory with <task>/{train,validation} (see above)"
    )
    parser.add_argument("--tasks", nargs="+", default=["flower_in_vase", "roller_on_holder"])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| task | method | setting | K | reg | CV folds | fit [s] | validation J_DTW |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as scratch:
        for task in args.tasks:
            root = demo_folder(args.demos, task, Path(scratch), args.seed)
            bench_task(task, root, args.seed)


def demo_folder(given: str | None, task: str, scratch: Path, seed: int) -> Path:
    """``<given>/<task>``; without ``--demos``, ``results/demos/<task>`` if it has both sets,
    else the protocol's train and validation demos recorded under ``scratch``."""
    if given is not None:
        return Path(given) / task
    cached = ROOT / "results" / "demos" / task
    if all((cached / s / "index.json").is_file() for s in ("train", "validation")):
        return cached
    record_protocol_demos(task, scratch, seed, sets=("train", "validation"))
    return scratch / task


def bench_task(task: str, root: Path, seed: int) -> None:
    """The rows of ``task`` from the demos under ``root``."""
    train = load_demonstrations(dataset_files(root / "train"))
    validation = [
        transport_segment(d) for d in load_demonstrations(dataset_files(root / "validation"))
    ]
    for method in ("tpgmm", "tpgmm-augmented"):
        for label, params in SETTINGS.items():
            t0 = time.perf_counter()
            model = fit_transport(method, task, train, seed, **params)
            fit_s = time.perf_counter() - t0
            errors = [
                dtw_distance(d.positions, model.generate(d.frames).positions) for d in validation
            ]
            settings = method_settings(model)
            selection = getattr(model, "selection", None)
            folds = "-" if selection is None else selection.n_folds
            print(
                f"| {task} | {method} | {label} | {settings['n_components']} | "
                f"{settings['reg']:g} | {folds} | {fit_s:.2f} | {np.mean(errors):.4f} |"
            )


if __name__ == "__main__":
    main()
