"""Subcommands of ``fwmg``. Each module has ``add_parser(subparsers)`` that sets ``func``."""

from __future__ import annotations

from types import ModuleType

from experiments.cli.commands import (
    dataset,
    evaluate,
    export,
    fit,
    generate,
    paper,
    realdata,
    record,
    render,
    synthetic,
    teleop,
    view,
)
from experiments.cli.commands import list as list_command

COMMANDS: list[ModuleType] = [
    list_command,
    synthetic,
    record,
    teleop,
    fit,
    generate,
    evaluate,
    dataset,
    export,
    paper,
    realdata,
    view,
    render,
]
