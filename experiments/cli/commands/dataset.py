"""``fwmg dataset``: generate demos with a method and write them as a policy-learning dataset."""

from __future__ import annotations

import argparse
import sys

from experiments.cli import args as cliargs
from experiments.errors import UsageError


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "dataset",
        help="generate N demos with a method and write a robomimic HDF5 dataset",
        description="Fit METHOD on the training demos, then for each of N situations drawn in "
        "the task's ranges choose the plan by the protocol's rule (the feasible rule, the same "
        "for every method), execute it in the Gymnasium env (10 Hz, the trial's IK and "
        "impedance controller) and write observations, actions, rewards, dones and MuJoCo "
        "states. Successful demos go to data/demo_<i>, failed ones to failed/demo_<i> (with "
        "their reason). Prints the success rate and the wall time per 100 demos.",
    )
    p.add_argument("--task", required=True, help="task name (see `fwmg list`)")
    cliargs.add_method(p, default="fwmg")
    p.add_argument("--n", type=int, required=True, help="number of situations to generate")
    p.add_argument(
        "--format",
        default="robomimic",
        help="dataset format: robomimic (HDF5; LeRobot is not written, see docs/datasets.md)",
    )
    p.add_argument(
        "--demos",
        default=None,
        help="folder of training demos (default: the protocol's, recorded into results/demos)",
    )
    p.add_argument(
        "--cameras",
        default="",
        help="comma list of scene cameras whose images join the observations (e.g. front)",
    )
    p.add_argument("--image-size", type=int, default=84, help="image height = width (default 84)")
    cliargs.add_seed(p)
    p.add_argument("--out", required=True, help="output .hdf5 file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from experiments.datasets import check_format, generate_dataset, training_demos

    task = cliargs.resolve_task(args.task)
    method = cliargs.resolve_method(args.method)
    params = cliargs.method_params(args)
    cliargs.check_method_params([method], params, task)
    check_format(args.format)
    if args.n < 1:
        raise UsageError(f"--n must be at least 1, got {args.n}.")
    out = cliargs.writable_file(args.out)
    cameras = tuple(c for c in args.cameras.split(",") if c)
    demos = training_demos(task, args.demos, args.seed)

    def progress(done: int, total: int, ok: int) -> None:
        print(f"\r{task} {method}: {done}/{total} demos, {ok} successful", end="", file=sys.stderr)

    report = generate_dataset(
        task,
        method,
        demos,
        args.n,
        out,
        seed=args.seed,
        cameras=cameras,
        image_size=(args.image_size, args.image_size),
        progress=progress,
        params=params,
    )
    print(file=sys.stderr)
    print(
        f"{report.succeeded}/{report.attempted} successful ({100 * report.success_rate:.0f}%), "
        f"{report.seconds_per_100:.0f} s per 100 demos (fit {report.fit_time_s:.1f} s); "
        f"reasons {report.reasons} -> {out}"
    )
    return 0
