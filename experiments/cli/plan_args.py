"""Command-line arguments of the plans' rules and the scenario: ``--plan-rules``,
``--orientation``, ``--reference``, ``--replan`` (``experiments.plan_options``) and ``--scenario``
(``experiments.plan_options``)."""

from __future__ import annotations

import argparse

from experiments.errors import UsageError
from experiments.plan_options import (
    DEFAULT_ORIENTATION,
    DEFAULT_PLAN_RULES,
    DEFAULT_REFERENCE,
    DEFAULT_REPLAN,
    ORIENTATION_RULES,
    PLAN_RULES,
    REFERENCE_RULES,
    REPLAN_RULES,
    SCENARIOS,
    PlanOptions,
)


def add_plan_options(
    p: argparse.ArgumentParser, several: bool = False, replan: bool = False
) -> None:
    """``--orientation`` and ``--reference`` (and ``--replan`` with ``replan``): the rules of
    ``experiments.plan_options``; ``several``: each takes a comma list (every combination
    runs)."""
    p.add_argument(
        "--orientation",
        default=DEFAULT_ORIENTATION,
        choices=None if several else ORIENTATION_RULES,
        help="orientation rule of the plans: paced-slerp (default; the paper's slerp paced by "
        "the reference demo's rotation), slerp (the paper's, linear in progress), authors (the "
        "authors' code: hold, slerp over 40-60%% of the samples, hold), method (the method's "
        "own where it has one) or learned (fitted on the demos' orientations: the frames' rigid "
        "predictions blended on SO(3))",
    )
    p.add_argument(
        "--plan-rules",
        default=DEFAULT_PLAN_RULES,
        choices=None if several else PLAN_RULES,
        help="rule set of every method's plans (and the expert's): shared (default; one "
        "reference demo per candidate for positions and orientations, the source frame turned "
        "to the object's grasp sides, an insertion's orientation held from the demos' entry "
        "into the target, the generated withdrawal, the one plan check of IK and clearance), "
        "release-orientation (the shared rules without that hold: the orientations keyed on the "
        "demos' release) or paper (the rules before: per-segment references with the "
        "transport's orientations, "
        "the source's yaw as given, a fixed 8 cm retreat, an IK-only check)",
    )
    p.add_argument(
        "--reference",
        default=DEFAULT_REFERENCE,
        choices=None if several else REFERENCE_RULES,
        help="reference demos of every method's plans (per segment for the frame-weighted "
        "family, of the orientations for the others): feasible (default; the nearest whose "
        "plan the robot's IK can follow, checked before the trial), nearest (unchecked) or "
        "first (demo 0, unchecked: the authors' rule)",
    )
    if not replan:
        p.set_defaults(replan=None)
        return
    p.add_argument(
        "--replan",
        default=None,
        choices=None if several else REPLAN_RULES,
        help="re-generation of the plans: none (open loop; the default in the static scenario) "
        "or online (re-generated during the transport from the target frame observed in the "
        "simulation, 50 Hz; the default with --scenario moving)",
    )


def add_scenario(p: argparse.ArgumentParser) -> None:
    """``--scenario``: ``static`` or ``moving`` (``experiments.plan_options.SCENARIOS``)."""
    p.add_argument(
        "--scenario",
        default="static",
        choices=SCENARIOS,
        help="static (default): the target stays where the left hand holds it; moving: after "
        "the grasp the left arm moves the target up to 15 cm and 20 deg over 1-3 s (drawn with "
        "each situation, stored in the situation sets)",
    )


def scenario(args: argparse.Namespace) -> str:
    """``--scenario``, ``static`` for commands (and namespaces) without it."""
    return str(getattr(args, "scenario", "static"))


def check_scenario(which: str | int, scenario: str) -> None:
    """A moving scenario needs a stored moving set or a count of sampled situations."""
    from envs.moving_sets import MOVING_SETS

    if scenario == "moving" and isinstance(which, str) and which not in MOVING_SETS:
        raise UsageError(
            f"--scenario moving has no {which!r} situations; use --situations "
            f"{' or '.join(MOVING_SETS)} (stored with their motions) or a count N."
        )


def default_replan(args: argparse.Namespace) -> str:
    """``--replan`` as given, else ``online`` in the moving scenario and ``none`` otherwise."""
    replan = getattr(args, "replan", None)  # commands without --replan: the default
    if replan is not None:
        return str(replan)
    return "online" if scenario(args) == "moving" else DEFAULT_REPLAN


def plan_options(args: argparse.Namespace) -> PlanOptions:
    """The :class:`PlanOptions` of ``--orientation``, ``--reference`` and ``--replan``."""
    return PlanOptions(
        orientation=args.orientation,
        reference=args.reference,
        replan=default_replan(args),
        rules=plan_rules(args),
    )


def plan_rules(args: argparse.Namespace) -> str:
    """``--plan-rules``, the default for commands (and namespaces) without it."""
    return str(getattr(args, "plan_rules", DEFAULT_PLAN_RULES))


def plan_options_list(args: argparse.Namespace) -> list[PlanOptions]:
    """Every combination of the comma lists ``--plan-rules``, ``--orientation``,
    ``--reference`` and ``--replan``."""
    out = []
    replans = default_replan(args)
    for flag, values, valid in (
        ("--orientation", args.orientation, ORIENTATION_RULES),
        ("--reference", args.reference, REFERENCE_RULES),
        ("--replan", replans, REPLAN_RULES),
        ("--plan-rules", plan_rules(args), PLAN_RULES),
    ):
        unknown = [v for v in values.split(",") if v not in valid]
        if unknown or not values:
            raise UsageError(
                f"{flag} {values!r}: unknown rule {unknown[0] if unknown else ''!r}; valid: "
                f"{', '.join(valid)} (or a comma list of them)."
            )
    for rules in dict.fromkeys(plan_rules(args).split(",")):
        for o in dict.fromkeys(args.orientation.split(",")):
            for r in dict.fromkeys(args.reference.split(",")):
                for p in dict.fromkeys(replans.split(",")):
                    out.append(PlanOptions(orientation=o, reference=r, replan=p, rules=rules))
    return out
