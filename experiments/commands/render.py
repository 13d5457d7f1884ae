"""``fwmg render``: write an MP4 of one trial (a method's plan executed in a situation)."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments import cliargs


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "render",
        help="write an MP4 of a trial (headless, MUJOCO_GL=egl)",
        description="Fit METHOD on the training demos (--demos, or the protocol's demos recorded "
        "and cached in --demos-cache), generate its plan for situation --index of --situations, "
        "execute it and write the video to --out.",
    )
    p.add_argument("--task", required=True, help="task name")
    p.add_argument("--method", required=True, help="method name")
    p.add_argument("--situations", default="random20", help="random20, validation, train or N")
    p.add_argument("--index", type=int, default=0, help="situation index (default 0)")
    p.add_argument("--demos", default=None, help="folder of training demos")
    p.add_argument(
        "--demos-cache", default="results", help="where protocol demos are cached (default results)"
    )
    cliargs.add_plan_options(p)
    cliargs.add_seed(p)
    cliargs.add_out(p, "results/videos/trial.mp4", "output .mp4 file")
    p.set_defaults(func=run)


def trial_spec_from_args(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    """The TrialSpec that ``--task/--method/--situations/--index/--demos`` designate."""
    from experiments.errors import UsageError
    from experiments.pipeline import evaluation_specs, prepare_demos

    task = cliargs.resolve_task(args.task)
    method = cliargs.resolve_method(args.method)
    which = cliargs.parse_situations(args.situations)
    sets = ("train", "validation") if which == "validation" else ("train",)
    given = Path(args.demos) if args.demos is not None else None
    if given is None or any(s != "train" and not (given / task / s).is_dir() for s in sets):
        cache = cliargs.writable_dir(args.demos_cache, "--demos-cache")
    else:  # every set comes from --demos: the cache is not used, so not created
        cache = Path(args.demos_cache)
    demos = prepare_demos(task, cache, args.seed, demos_dir=args.demos, sets=sets)
    specs = evaluation_specs(task, [method], which, demos, args.seed, cliargs.plan_options(args))
    if not 0 <= args.index < len(specs):
        raise UsageError(f"--index must be in 0..{len(specs) - 1} for {which}, got {args.index}.")
    return specs[args.index]


def run(args: argparse.Namespace) -> int:
    from experiments.videos import render_spec

    out = cliargs.writable_file(args.out)
    spec = trial_spec_from_args(args)
    render_spec(spec, str(Path(out)))
    print(f"{spec.task} {spec.method} {spec.situation_set}[{spec.situation}] -> {out}")
    return 0
