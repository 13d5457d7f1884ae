"""Subcommands of ``fwmg``. Each module has ``add_parser(subparsers)`` that sets ``func``."""

from __future__ import annotations

from types import ModuleType

from experiments.commands import (
    evaluate,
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

COMMANDS: list[ModuleType] = [
    synthetic,
    record,
    teleop,
    fit,
    generate,
    evaluate,
    paper,
    realdata,
    view,
    render,
]
