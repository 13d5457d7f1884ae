"""``fwmg generate``: a method's trajectory for one situation, as ``.npz`` (optional PNG)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from experiments.cli import args as cliargs
from experiments.cli import plan_args
from experiments.errors import UsageError

if TYPE_CHECKING:
    import numpy as np


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "generate",
        help="generate a trajectory for a situation of a set (npz, optional PNG plot)",
        description="Fit METHOD on the demos (or load a model written by `fwmg fit`) and "
        "generate the full motion (reach + transport, orientations, gripper) for situation "
        "--index of --situations (the plan that `evaluate` would execute). Writes positions "
        "(T,3), orientations (T,4) wxyz, gripper (T,), frames (3,4,4: start, source, target) "
        "and JSON metadata (with the method, its parameters and origin) to --out.",
    )
    p.add_argument("--task", default=None, help="task name (default: the model's)")
    cliargs.add_method(p)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--demos", help="folder of training demos")
    src.add_argument("--model", help="model.json written by `fwmg fit`")
    p.add_argument(
        "--situations",
        default="validation",
        help="random20, validation, train or N (default validation)",
    )
    p.add_argument("--index", type=int, default=0, help="situation index in the set (default 0)")
    p.add_argument("--plot", default=None, help="also write a 3-D plot to this PNG")
    plan_args.add_plan_options(p)
    cliargs.add_seed(p)
    cliargs.add_out_file(p, ".npz", "results/trajectory.npz")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from experiments.models import load_fitted
    from experiments.plan_rules import plan_check_for
    from experiments.protocol import (
        choose_plan,
        fit_segmented,
        situation_frames,
        situations_of,
    )
    from experiments.results import save_npz_atomic
    from experiments.trial_spec import FitSpec
    from fwmg import method_origin
    from fwmg.seeds import spawn_key

    out = cliargs.writable_file(args.out)
    if args.plot:
        cliargs.writable_file(args.plot, "--plot")
    if args.model:
        if args.method_param:
            raise UsageError("--method-param goes with --demos; a model keeps its parameters.")
        spec, motion = load_fitted(args.model)
        if args.task is not None and args.task != spec.task:
            raise UsageError(f"--task {args.task!r} differs from the model's task {spec.task!r}.")
    else:
        if args.task is None or args.method is None:
            raise UsageError("with --demos, give --task and --method.")
        task = cliargs.resolve_task(args.task)
        method = cliargs.resolve_method(args.method)
        params = cliargs.method_params(args)
        cliargs.check_method_params([method], params, task)
        files = cliargs.resolve_demo_folder(args.demos, task)
        spec = FitSpec(task=task, method=method, demos=tuple(files), seed=args.seed, params=params)
        motion = fit_segmented(spec)
    which = cliargs.parse_situations(args.situations)
    situations = situations_of(spec.task, which, args.seed)
    if not 0 <= args.index < len(situations):
        raise UsageError(
            f"--index must be in 0..{len(situations) - 1} for {which}, got {args.index}."
        )
    situation = situations[args.index]
    frames = situation_frames(spec.task, situation)
    rng = np.random.default_rng(
        spawn_key(args.seed, spec.task, spec.method, "generate", args.index)
    )
    options = plan_args.plan_options(args)
    chosen = choose_plan(
        motion, frames, rng, options, plan_check_for(options.rules, spec.task, situation)
    )
    traj = chosen.trajectory
    meta = {
        "task": spec.task,
        "method": spec.method,
        "method_params": dict(spec.params),
        "method_origin": method_origin(spec.method).to_dict(),
        "situations": str(which),
        "index": args.index,
        "situation": situation.to_dict(),
        "seed": args.seed,
        "orientation": options.orientation,
        "reference_rule": options.reference,
        "plan_rules": options.rules,
        **chosen.row_fields(),
        "demos": list(spec.demos),
    }
    arrays = {
        "positions": traj.positions,
        "orientations": traj.orientations,
        "gripper": traj.gripper if traj.gripper is not None else np.zeros(len(traj)),
        "frames": np.stack([f.as_matrix() for f in frames]),
        "metadata": np.array([json.dumps(meta)]),
    }
    if traj.time is not None:
        arrays["time"] = traj.time
    save_npz_atomic(out, arrays)
    print(f"{len(traj)} points -> {out}")
    if args.plot:
        _plot(traj.positions, frames, meta, Path(args.plot))
        print(f"plot -> {args.plot}")
    return 0


def _plot(X: np.ndarray, frames: list, meta: dict, path: Path) -> None:
    from experiments.plots import label, plt, save_figure

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(X[:, 0], X[:, 1], X[:, 2], "C0", lw=2, label=label(meta["method"]))
    for f, name in zip(frames, ("start", "source", "target")):
        ax.scatter(*f.b, s=30, label=name)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{meta['task']} {meta['situations']}[{meta['index']}]")
    ax.legend(fontsize=8)
    save_figure(fig, path)
