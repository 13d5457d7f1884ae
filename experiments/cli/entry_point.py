"""The ``fwmg`` console script: one subcommand per module in ``experiments.cli.commands``.

Exit codes: 0 done, 2 a bad argument or input (:class:`experiments.errors.UsageError`, and the
project's own errors about inputs), 1 the system failed a write or read (disk full, ...), 130
interrupted (Ctrl-C). None of them prints a traceback; warnings print as one line each.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from experiments.cli.commands import COMMANDS
from experiments.errors import UsageError
from fwmg.errors import FwmgError

EXIT_USAGE = 2
EXIT_SYSTEM = 1
EXIT_INTERRUPTED = 130
"""128 + SIGINT, what a shell reports for a command ended by Ctrl-C."""

RESUMABLE = ("evaluate", "paper", "record")
"""Subcommands whose rerun continues where an interrupted run stopped."""


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("fwmg")
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fwmg",
        description="Frame-weighted motion generation: learn bimanual Panda skills from two "
        "demonstrations and evaluate them headless in MuJoCo.",
    )
    parser.add_argument("--version", action="version", version=f"fwmg {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def interrupted_message(command: str) -> str:
    """What ``fwmg COMMAND`` prints when Ctrl-C ends it."""
    if command in RESUMABLE:
        return (
            f"fwmg {command}: interrupted; everything finished so far is saved. Run the same "
            "command again to resume where it stopped."
        )
    return f"fwmg {command}: interrupted; run the same command again to start it over."


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prefix = f"fwmg {args.command}"

    def show_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
        print(f"{prefix}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.showwarning = show_warning
            return int(args.func(args) or 0)
    except (UsageError, FwmgError) as exc:
        print(f"{prefix}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"\n{interrupted_message(args.command)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"{prefix}: error: {exc.strerror or exc}{where}.", file=sys.stderr)
        return EXIT_SYSTEM


if __name__ == "__main__":
    sys.exit(main())
