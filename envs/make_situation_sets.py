"""Regenerate the stored situation sets: ``python -m envs.make_situation_sets [--task T ...]
[SET ...]`` (default: every task, every set), then the tasks' moving sets from their stored
static ones (``<task>_random20_moving.json``). Exit code 2 on an unknown task or set."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from envs.moving_sets import generate_moving_sets
from envs.sampling import SAMPLED_SETS, SITUATION_SETS, generate_situation_sets
from envs.task_list import task_names


def main(argv: Sequence[str] | None = None) -> int:
    """Write the sets and print their paths; the exit code."""
    parser = argparse.ArgumentParser(prog="python -m envs.make_situation_sets", description=__doc__)
    parser.add_argument(
        "--task",
        action="append",
        choices=task_names(),
        help="a task whose sets to write (repeatable; default: every registered task)",
    )
    parser.add_argument(
        "sets",
        nargs="*",
        metavar="SET",
        help=f"sets to write (default: {', '.join([*SITUATION_SETS, *SAMPLED_SETS])})",
    )
    args = parser.parse_args(argv)
    valid = [*SITUATION_SETS, *SAMPLED_SETS]
    unknown = [name for name in args.sets if name not in valid]
    if unknown:
        parser.error(f"unknown set {', '.join(unknown)}; sets: {', '.join(valid)}")
    for path in generate_situation_sets(tasks=args.task, names=args.sets or None):
        print(path)
    for path in generate_moving_sets(tasks=args.task):  # from the stored static sets
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
