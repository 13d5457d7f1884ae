"""``fwmg record``: record the scripted expert's demos of a situation set into a directory."""

from __future__ import annotations

import argparse
import sys

from experiments.cli import args as cliargs
from experiments.errors import UsageError

SETS = ("train", "validation", "pool")


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "record",
        help="record scripted expert demos (one .npz per demo plus index.json)",
        description="Record the scripted expert's demonstrations of a task in simulation. "
        "train and validation use the fixed situation sets (2 and 4 demos); pool records 14 "
        "demos in situations sampled from --seed. Demo i uses the generator seeded "
        "[seed, i]; they go to OUT/<task>/<set>/ (index.json + one .npz per demo). A rerun "
        "keeps finished valid demos and records only the missing ones. "
        "--style direct (default) places every via-point in the task frames; base-avoiding "
        "adds a world-fixed detour around the robot's base (a third, hidden frame). Recording "
        "into a folder that holds other demos adds to it (they stay); the "
        "same task and set with another --seed or --style is refused unless --overwrite.",
    )
    p.add_argument("--task", required=True, help="task name (roller_on_holder, flower_in_vase)")
    p.add_argument("--set", dest="set_name", required=True, choices=SETS, help="which demo set")
    cliargs.add_out_folder(
        p,
        None,
        ", a demos folder: the demos go to FOLDER/<task>/<set>/, which every --demos reads",
        required=True,
    )
    p.add_argument("--seed", type=int, default=0, help="dataset seed (default 0)")
    p.add_argument(
        "--style",
        default="direct",
        help="expert style: direct (default) or base-avoiding (see the description)",
    )
    p.add_argument(
        "--limit", type=int, default=None, help="record at most this many new demos, then stop"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace this task and set's demos if the folder holds them with another seed or "
        "style (the folder's other demos stay)",
    )
    cliargs.add_jobs(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import envs
    from envs.expert.recording import RecordingError, record_dataset
    from experiments.demos import demo_set_folder

    if args.task not in envs.task_names():
        raise UsageError(f"unknown task {args.task!r}; valid tasks are {envs.task_names()}.")
    if args.limit is not None and args.limit < 0:
        raise UsageError(f"--limit must be >= 0, got {args.limit}.")
    cliargs.writable_dir(args.out)
    folder = cliargs.writable_dir(demo_set_folder(args.out, args.task, args.set_name))
    executor, jobs = cliargs.executor_from_args(args)
    show = cliargs.progress_enabled(args)

    def progress(done: int, total: int) -> None:
        if show:
            print(f"\r{args.task} {args.set_name}: {done}/{total} demos", end="", file=sys.stderr)

    try:
        entries = record_dataset(
            args.task,
            args.set_name,
            folder,
            args.seed,
            jobs=jobs,
            executor=executor,
            limit=args.limit,
            progress=progress,
            style=args.style,
            overwrite=args.overwrite,
        )
    except RecordingError as exc:
        raise UsageError(str(exc)) from None
    except PermissionError as exc:
        raise UsageError(f"--out {args.out!r} is not writable: {exc.strerror}.") from None
    if show:
        print(file=sys.stderr)
    print(f"{len(entries)} demos in {folder} (pass --demos {args.out} to the other commands)")
    return 0
