"""``fwmg synthetic``: fit and generate on synthetic two-frame demos, print the errors."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("synthetic", help="fit and generate on synthetic two-frame demos")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    raise NotImplementedError("issue 2 fills this in")
