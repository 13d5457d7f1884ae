"""The ``fwmg`` command line: its subcommands (``experiments.cli.commands``), their shared
arguments and checks (``args``, ``plan_args``, ``method_params``) and the entry point
(``entry_point``: parser, exit codes).

``main`` is the console script (``fwmg = experiments.cli:main``) and ``python -m
experiments.cli.entry_point`` runs it; it imports the subcommands only when called, so that the pipeline can
import ``experiments.cli.method_params`` without loading every subcommand.
"""

from __future__ import annotations

from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fwmg`` with ``argv`` (default ``sys.argv[1:]``); the exit code
    (:func:`experiments.cli.entry_point.main`)."""
    from experiments.cli.entry_point import main as run

    return run(argv)


__all__ = ["main"]
