"""``fwmg fit``: fit a method on a task's training demos and save the model."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.cli import args as cliargs


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "fit",
        help="fit a method on training demos and save the model (JSON + npz, no pickle)",
        description="Fit METHOD per segment (reach: start->source, transport: source->target) on "
        "the demos in --demos and save <out>/model.json, a portable model: method, parameters, "
        "settings, seed, segment layout, the demos themselves, the transport weights and the "
        "package versions, with a checksum. `fwmg generate --model` needs only this file. "
        "Methods that can save themselves (fwmg) also get <out>/transport_<method>.npz: the "
        "transport segment's model in the library's own format, for your own code without "
        "this command line (fwmg.FrameWeightedGenerator.load(path)); model.json does not need "
        "it. A model whose demo files change where they were is refused (fit again).",
    )
    p.add_argument("--task", required=True, help="task name")
    cliargs.add_method(p, required=True)
    p.add_argument("--demos", required=True, help="folder of training demos (index.json + .npz)")
    cliargs.add_seed(p)
    cliargs.add_out_folder(p, None, " (default results/models/<task>_<method>)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from experiments.models import save_fitted
    from experiments.trial_spec import FitSpec

    task = cliargs.resolve_task(args.task)
    method = cliargs.resolve_method(args.method)
    params = cliargs.method_params(args)
    cliargs.check_method_params([method], params, task)
    files = cliargs.resolve_demo_folder(args.demos, task)
    folder = f"{task}_{method.replace(':', '.')}"  # no ':' in folder names (Windows, PATH-like)
    out = cliargs.writable_dir(args.out or Path("results") / "models" / folder)
    spec = FitSpec(task=task, method=method, demos=tuple(files), seed=args.seed, params=params)
    path, _ = save_fitted(spec, out)
    print(f"fitted {method} on {len(files)} demos of {task}: {path}")
    for transport in sorted(out.glob(f"transport_{method.replace(':', '.')}.npz")):
        print(
            f"  and {transport}: the transport segment's model alone, in the method's own "
            "format (its class's load(path), e.g. fwmg.FrameWeightedGenerator.load), for your "
            "own code; model.json does not need it"
        )
    return 0
