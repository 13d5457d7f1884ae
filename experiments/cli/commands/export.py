"""``fwmg export``: write recorded expert or teleop demos as a policy-learning dataset."""

from __future__ import annotations

import argparse

from experiments.cli import args as cliargs


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "export",
        help="write recorded demos (fwmg record / teleop) as a robomimic HDF5 dataset",
        description="Read a folder of recorded demos (index.json + .npz) and write them in the "
        "layout of `fwmg dataset`, resampled at the Gymnasium env's 10 Hz: the env's observation "
        "keys, actions (next TCP pose, gripper command), rewards, dones. Demo files hold no "
        "full MuJoCo state: states are q (7), gripper width (1) and object pose (7).",
    )
    p.add_argument("--task", required=True, help="task name (see `fwmg list`)")
    p.add_argument("--demos", required=True, help="folder of recorded demos")
    p.add_argument("--format", default="robomimic", help="dataset format: robomimic")
    cliargs.add_out_file(p, ".hdf5")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from experiments.dataset_formats import check_format
    from experiments.datasets import export_demos, step_dt_of

    task = cliargs.resolve_task(args.task)
    check_format(args.format)
    out = cliargs.writable_file(args.out)
    files = cliargs.resolve_demo_folder(args.demos, task, minimum=1)
    path, n = export_demos(files, task, out, step_dt_of(task))
    print(f"{n} demos -> {path}")
    return 0
