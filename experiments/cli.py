"""The ``fwmg`` console script: one subcommand per module in ``experiments.commands``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from experiments.commands import COMMANDS
from experiments.errors import UsageError

EXIT_USAGE = 2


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


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UsageError as exc:
        print(f"fwmg {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
