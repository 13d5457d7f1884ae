"""The ``fwmg`` console script: one subcommand per module in ``experiments.cli.commands``.

Exit codes: 0 done, 2 a bad argument or input (:class:`experiments.errors.UsageError`, and the
project's own errors about inputs), 1 the system failed a write or read (disk full, ...), 3 a
method raised while fitting (:class:`experiments.errors.MethodFailedError`: a bug in the method),
130 interrupted (Ctrl-C). None of them prints a traceback; warnings print as one line each.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments.cli.commands import COMMANDS
from experiments.errors import MethodFailedError, UsageError
from fwmg.errors import FwmgError

EXIT_USAGE = 2
EXIT_SYSTEM = 1
EXIT_METHOD_FAILED = 3
EXIT_INTERRUPTED = 130
"""128 + SIGINT, what a shell reports for a command ended by Ctrl-C."""
EXIT_PIPE_CLOSED = 141
"""128 + SIGPIPE, what a shell reports for a command whose reader stopped reading (``| head``)."""

RESUMABLE = ("evaluate", "paper", "record")
"""Subcommands whose rerun continues where an interrupted run stopped."""


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("fwmg")
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


class VersionAction(argparse.Action):
    """``--version``: prints ``fwmg <version>`` and exits, reading the installed metadata only
    then (argparse's own action wants the text when the parser is built, for every command)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS) -> None:
        super().__init__(
            option_strings,
            dest=dest,
            default=argparse.SUPPRESS,
            nargs=0,
            help="show program's version number and exit",
        )

    def __call__(self, parser: argparse.ArgumentParser, *_: Any) -> None:
        print(f"fwmg {_version()}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fwmg",
        description="Frame-weighted motion generation: learn bimanual Panda skills from two "
        "demonstrations and evaluate them headless in MuJoCo.",
    )
    parser.add_argument("--version", action=VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    for name, subparser in sub.choices.items():
        subparser.formatter_class = with_defaults(subparser.formatter_class)
        subparser.set_defaults(_parser=subparser, command=name)
    return parser


class DefaultsFormatter(argparse.HelpFormatter):
    """``--help`` shows each option's default (unless its text already says it)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        shown = "default" in text or action.default in (None, False, [], argparse.SUPPRESS)
        if shown or not action.option_strings or "%(default)" in text:
            return action.help
        return f"{text} (default %(default)s)"


def with_defaults(formatter: Any) -> Any:  # argparse types it as a private protocol
    """``formatter`` (a subcommand's own: raw line breaks, teleop's key map) that also shows the
    defaults, as :class:`DefaultsFormatter` does."""
    if issubclass(formatter, DefaultsFormatter):
        return formatter
    return type(f"Defaults{formatter.__name__}", (DefaultsFormatter, formatter), {})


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
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # the subcommand's usage, not the top-level one
        args._parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    prefix = f"fwmg {args.command}"

    def show_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
        print(f"{prefix}: warning: {message}", file=sys.stderr)

    created = _missing_folders(getattr(args, "out", None))
    try:
        with warnings.catch_warnings():
            warnings.showwarning = show_warning
            code = int(args.func(args) or 0)
        if code == 0:
            created = []
        return code
    except (UsageError, FwmgError) as exc:
        print(f"{prefix}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except MethodFailedError as exc:
        print(f"{prefix}: error: {exc}", file=sys.stderr)
        return EXIT_METHOD_FAILED
    except KeyboardInterrupt:
        print(f"\n{interrupted_message(args.command)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader stopped reading: say nothing; the interpreter's own flush of stdout at exit
        # would fail again, so stdout goes to the null device (the Python docs' recipe)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE_CLOSED
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"{prefix}: error: {exc.strerror or exc}{where}.", file=sys.stderr)
        return EXIT_SYSTEM
    finally:
        _remove_if_empty(created)


def _missing_folders(out: str | None) -> list[Path]:
    """The folders of ``--out`` (itself and its parents) that do not exist yet, deepest first:
    a command that fails removes those it created and left empty."""
    if out is None:
        return []
    missing = []
    for folder in (Path(out), *Path(out).parents):
        if folder.exists() or str(folder) in ("", "."):
            break
        missing.append(folder)
    return missing


def _remove_if_empty(folders: Sequence[Path]) -> None:
    for folder in folders:
        if not folder.is_dir():
            continue  # never made (a file --out) or already gone
        try:
            folder.rmdir()  # only an empty folder goes
        except OSError:
            return


if __name__ == "__main__":
    sys.exit(main())
