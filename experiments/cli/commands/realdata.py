"""``fwmg realdata``: the authors' protocol on their real flower demos (``experiments.realdata``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from experiments.errors import UsageError


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "realdata",
        help="the authors' protocol on their real flower demos (FraMoGen clone)",
        description="Run the authors' protocol on their real flower-in-vase demonstrations "
        "(a local clone of github.com/Reichenbar/FraMoGen; the data is not shipped): fit on "
        "static_5 and static_8, evaluate on static_11 to static_14, and print J_DTW (normalised "
        "DTW, metres, right TCP path) on training (leave-one-out, and under each reference "
        "rule) and validation for the frame-weighted method, TP-GMM, augmented TP-GMM and the "
        "ablations, next to the authors' figures. No simulation.",
    )
    p.add_argument(
        "--framogen",
        required=True,
        type=Path,
        metavar="DIR",
        help="local clone of github.com/Reichenbar/FraMoGen (uses DIR/3D_flower/)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the augmented TP-GMM (default 0)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import fwmg
    from experiments.realdata import evaluate, format_table

    try:
        demos = fwmg.load_framogen_flower(args.framogen)
    except fwmg.DemoFileError as exc:
        raise UsageError(str(exc)) from None
    result = evaluate(demos.training, demos.validation, args.seed)
    print(json.dumps(result, indent=2) if args.json else format_table(result))
    return 0
