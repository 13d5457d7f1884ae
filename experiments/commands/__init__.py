"""Subcommands of ``fwmg``. Each module has ``add_parser(subparsers)`` that sets ``func``."""

from __future__ import annotations

from types import ModuleType

from experiments.commands import evaluate, fit, generate, paper, render, synthetic, view

COMMANDS: list[ModuleType] = [synthetic, fit, generate, evaluate, paper, view, render]
