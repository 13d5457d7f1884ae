"""The frame-weighted method's errors and fit time over the basis size ``Q`` and spread ``h``.

For each task, ``Q`` in {5, 10, 15, 20, 30} and ``h`` in {2, 5, 10, 20, 50}, the frame-weighted
method is fitted on the transport segments of the protocol's two training demos (as Table 1
does, ``experiments.motion.fit_transport``) and measured:

* training J_DTW: the paper's leave-one-out error, each training demo generated from the
  other one in its own situation (Table 1's training column; with two demos it equals the
  fit's objective);
* validation J_DTW: the mean over the 4 validation demos of the DTW between the demo and the
  motion generated for its situation from the nearest training demo
  (``FrameWeightedGenerator.select_reference``);
* the numerical rank of the basis the fit keeps (``FitDiagnostics.basis_rank``), the SLSQP
  iterations and the fit's wall time (the machine is shared: times are indicative).

The demos are the protocol's (``results/demos/<task>/{train,validation}``), recorded by the
scripted expert with seed 0 when absent, exactly as ``fwmg paper`` records them.

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/bench_basis_sweep.py [--demos DIR] [--json]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

import envs
from experiments.demos import load_demonstrations, record_protocol_demos
from experiments.motion import fit_transport, jdtw
from experiments.segments import transport_segment

N_BASIS = (5, 10, 15, 20, 30)
SPREADS = (2.0, 5.0, 10.0, 20.0, 50.0)
DEMO_SEED = 0
"""Seed of the recorded demos (``fwmg paper``'s default ``--seed``)."""


def sweep_task(task: str, demo_root: Path) -> list[dict[str, Any]]:
    """One row per (Q, h) for ``task``: errors (m), rank, iterations and fit time (s)."""
    files = record_protocol_demos(task, demo_root, seed=DEMO_SEED, sets=("train", "validation"))
    train = load_demonstrations(files.train)
    train_seg = [transport_segment(d) for d in train]
    val_seg = [transport_segment(d) for d in load_demonstrations(files.validation)]
    rows = []
    for n_basis in N_BASIS:
        for spread in SPREADS:
            model = fit_transport("fwmg", task, train, DEMO_SEED, n_basis=n_basis, spread=spread)
            diag = model.diagnostics
            training = [
                jdtw(model.generate(d.frames, reference=1 - i).positions, d.positions)
                for i, d in enumerate(train_seg)
            ]
            validation = [
                jdtw(
                    model.generate(d.frames, reference=model.select_reference(d.frames)).positions,
                    d.positions,
                )
                for d in val_seg
            ]
            rows.append(
                {
                    "task": task,
                    "n_basis": n_basis,
                    "spread": spread,
                    "basis_rank": diag.basis_rank,
                    "iterations": diag.iterations,
                    "training": float(np.mean(training)),
                    "validation": float(np.mean(validation)),
                    "fit_s": diag.time_s,
                }
            )
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """A table with one line per (Q, h) and, per task, training / validation J_DTW and fit time."""
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    by_key = {(r["task"], r["n_basis"], r["spread"]): r for r in rows}
    header = ["Q", "h", "rank"]
    for task in tasks:
        header += [f"{task} train [m]", f"{task} val [m]", f"{task} fit [s]"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for n_basis in N_BASIS:
        for spread in SPREADS:
            first = by_key[(tasks[0], n_basis, spread)]
            cells = [str(n_basis), f"{spread:g}", str(first["basis_rank"])]
            for task in tasks:
                r = by_key[(task, n_basis, spread)]
                cells += [f"{r['training']:.4f}", f"{r['validation']:.4f}", f"{r['fit_s']:.2f}"]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--demos",
        type=Path,
        default=Path("results/demos"),
        help="protocol demo folder <DIR>/<task>/{train,validation} (recorded if absent; "
        "default results/demos)",
    )
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    rows = [row for task in envs.TASKS for row in sweep_task(task, args.demos)]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print("Frame-weighted J_DTW and fit time over the basis size Q and spread h")
        print(f"(2 training demos, 4 validation demos per task, from {args.demos})")
        print()
        print(markdown(rows))


if __name__ == "__main__":
    main()
