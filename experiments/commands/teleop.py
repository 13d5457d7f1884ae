"""``fwmg teleop``: demonstrate a task yourself with the keyboard and mouse in the viewer."""

from __future__ import annotations

import argparse

from experiments.errors import UsageError


def _key_map() -> str:
    from envs.teleop import key_map_text

    return key_map_text()


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "teleop",
        help="teleoperate the right arm in the viewer and record demos",
        description="Open the MuJoCo viewer on a random situation of the task; move the right "
        "hand's target with the keys below (or drag it with the mouse), record, and save demos "
        "in the same file format as `fwmg record` (one .npz per demo plus index.json). "
        "Needs a display.",
        epilog="keys:\n" + _key_map(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--task", default="flower_in_vase", help="task name (default flower_in_vase)")
    p.add_argument("--out", default="demos/teleop", help="output directory (default demos/teleop)")
    p.add_argument("--seed", type=int, default=0, help="seed of the situation sampler")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import envs
    from envs.teleop import NoDisplayError, TeleopController, run_viewer

    if args.task not in envs.task_names():
        raise UsageError(f"unknown task {args.task!r}; valid tasks are {envs.task_names()}.")
    try:
        run_viewer(lambda: TeleopController(args.task, args.out, seed=args.seed))
    except NoDisplayError as exc:
        raise UsageError(str(exc)) from None
    return 0
