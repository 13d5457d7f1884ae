"""``fwmg dataset``: generate demos with a method and write them as a policy-learning dataset."""

from __future__ import annotations

import argparse
import sys
from typing import cast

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
    p.add_argument(
        "--situations",
        default=None,
        metavar="N",
        help="number of situations to generate, drawn in the task's ranges from --seed "
        "(required; as `evaluate --situations N`)",
    )
    p.add_argument("--n", type=int, default=None, help=argparse.SUPPRESS)  # the older name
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
    cliargs.add_out_file(p, ".hdf5")
    cliargs.add_jobs(p)
    p.set_defaults(func=run)


def situation_count(args: argparse.Namespace) -> int:
    """``--situations N`` (or the older ``--n N``, with a note): a positive count."""
    if args.n is not None:
        if args.situations is not None:
            raise UsageError("give --situations N only (--n is its older name).")
        print("fwmg dataset: note: --n is now --situations N; --n still works.", file=sys.stderr)
        value = str(args.n)
    elif args.situations is None:
        raise UsageError("give the number of situations to generate: --situations N.")
    else:
        value = args.situations
    try:
        n = int(value)
    except ValueError:
        raise UsageError(
            f"--situations is a count of situations drawn in the task's ranges here, got "
            f"{value!r} (stored sets such as random20 are for evaluate)."
        ) from None
    return cast(int, cliargs.positive(n, "--situations", allow_none=False))


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from experiments.dataset_formats import check_format
    from experiments.datasets import generate_dataset, training_demos
    from experiments.runner import make_process_pool

    task = cliargs.resolve_task(args.task)
    method = cliargs.resolve_method(args.method)
    params = cliargs.method_params(args)
    cliargs.check_method_params([method], params, task)
    check_format(args.format)
    n = situation_count(args)
    executor, jobs = cliargs.executor_from_args(args)
    if args.demos is not None:
        cliargs.resolve_demo_folder(args.demos, task)  # a bad folder fails before any output
    out = cliargs.writable_file(args.out)
    cameras = tuple(c for c in args.cameras.split(",") if c)
    demos = training_demos(task, args.demos, args.seed)
    bar = tqdm(
        total=n,
        desc=f"{task} {method}",
        unit="demo",
        disable=not cliargs.progress_enabled(args),
        dynamic_ncols=True,
    )

    def progress(done: int, total: int, ok: int) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(success=f"{ok}/{done}")

    own = executor is None and jobs > 1 and n > 1
    if own:
        executor = make_process_pool(min(jobs, n))
    try:
        report = generate_dataset(
            task,
            method,
            demos,
            n,
            out,
            seed=args.seed,
            cameras=cameras,
            image_size=(args.image_size, args.image_size),
            progress=progress,
            params=params,
            executor=executor,
        )
    finally:
        bar.close()
        if own and executor is not None:
            executor.shutdown(cancel_futures=True)
    print(
        f"{report.succeeded}/{report.attempted} successful ({100 * report.success_rate:.0f}%), "
        f"{report.seconds_per_100:.0f} s per 100 demos (fit {report.fit_time_s:.1f} s); "
        f"reasons {report.reasons} -> {out}"
    )
    return 0
