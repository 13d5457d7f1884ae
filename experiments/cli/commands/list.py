"""``fwmg list``: what there is to choose from: tasks, methods, situation sets, rules, envs."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "list",
        help="list tasks, methods (and the extra each needs), situation sets, rules, Gym ids",
        description="Print the registered tasks (with their Gymnasium ids), the methods with "
        "what each needs (built-in ones, then those of installed packages' 'fwmg.methods' entry "
        "points), the stored situation sets, the orientation, reference and re-generation rules and the scenarios of "
        "the plans, and the dataset formats.",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import envs
    import fwmg
    from experiments.dataset_formats import FORMATS
    from experiments.plan_options import (
        DEFAULT_ORIENTATION,
        DEFAULT_REFERENCE,
        ORIENTATION_RULES,
        REFERENCE_RULES,
        REPLAN_RATE_HZ,
        REPLAN_RULES,
        SCENARIOS,
    )
    from fwmg.method_registry import OPTIONAL_METHODS

    print("tasks:")
    for task in envs.task_names():
        print(f"  {task:<20} gymnasium.make({envs.gym_id(task)!r})")
    print("methods:")
    names = fwmg.method_names()  # reads every installed package's entry points: once
    available = set(names)
    extras = OPTIONAL_METHODS
    for name in [*names, *(m for m in extras if m not in available)]:
        extra = extras.get(name)
        installed = name in available
        needs = f" [extra {extra!r}]" if extra and installed else ""
        missing = "" if installed else f" (not installed: pip install 'fwmg[{extra}]')"
        try:
            description = fwmg.get_method_spec(name).description if not missing else ""
        except fwmg.UnknownMethodError as exc:  # an installed entry point that does not load
            description = f"(cannot be loaded: {exc})"
        print(f"  {name:<16} {description}{needs}{missing}")
    print(
        f"  {'MODULE:CLASS':<16} a method of your own by import path (package.module:ClassName); "
        f"installed packages add names through the {fwmg.PLUGIN_GROUP!r} entry points"
    )
    print(f"situation sets: {', '.join(envs.SITUATION_SETS)} (or N sampled situations)")
    print(f"orientation rules: {', '.join(ORIENTATION_RULES)} (default {DEFAULT_ORIENTATION})")
    print(f"reference rules: {', '.join(REFERENCE_RULES)} (default {DEFAULT_REFERENCE})")
    print(
        f"re-generation: {', '.join(REPLAN_RULES)} (default none; online at "
        f"{REPLAN_RATE_HZ:g} Hz, the default with --scenario moving)"
    )
    print(
        f"scenarios: {', '.join(SCENARIOS)} (moving: {', '.join(envs.MOVING_SETS)} stored with "
        "their target motions, or N sampled)"
    )
    print(f"dataset formats: {', '.join(FORMATS)}")
    return 0
