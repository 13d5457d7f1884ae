"""Subcommands of ``fwmg``. Each module has ``add_parser(subparsers)`` that sets ``func``."""

from __future__ import annotations

from types import ModuleType

from experiments.commands import synthetic

COMMANDS: list[ModuleType] = [synthetic]
