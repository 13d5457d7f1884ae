"""``fwmg paper``: regenerate the paper's tables, figures and videos (docs/design.md section 4)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from experiments.cli import args as cliargs
from experiments.cli import plan_args
from experiments.errors import UsageError


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "paper",
        help="regenerate the paper's tables, figures and videos into results/",
        description="Record the protocol's demos (training 2, validation 4, pool 14 per task) "
        "with the scripted expert unless --demos is given, compute Table 1 (J_DTW, percentage "
        "of TP-GMM, next to the paper's numbers), the relevance weights (Fig. 5), trajectories "
        "against ground truth (Fig. 6), error against the number of demos (Fig. 7a) and of "
        "augmented demos (Fig. 7b), run the success-rate trials of every method on both tasks "
        "(Fig. 8 and a table) and render, per task, one successful and one failed trial per "
        "method, and a contact sheet of them. --method (default: the paper's three and the "
        "ablations) also takes package.module:ClassName with --method-param NAME=VALUE, for the "
        "success study. --tasks and --methods are accepted as before. Everything goes into "
        "--out; a rerun reuses what is there.",
    )
    p.add_argument(
        "--task",
        default=None,
        help="task name, comma list, or all (default: the paper's tasks, "
        "experiments.paper.PAPER_TASKS)",
    )
    cliargs.add_method(p, several=True)
    for plural in ("--tasks", "--methods"):  # the spellings before --task/--method
        p.add_argument(plural, dest=f"{plural[2:]}_plural", default=None, help=argparse.SUPPRESS)
    p.add_argument(
        "--situations",
        default="random20",
        help="random20 (default) or a count N of sampled situations",
    )
    p.add_argument(
        "--demos", default=None, help="folder of demos (<task>/{train,validation,pool}/)"
    )
    p.add_argument(
        "--pool-size", type=int, default=14, help="pool demos per task (Fig. 7a; default 14)"
    )
    p.add_argument(
        "--combinations",
        type=int,
        default=10,
        help="combinations per number of demos (Fig. 7a; default 10)",
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=2,
        help="seeds per number of augmented demos (Fig. 7b; default 2)",
    )
    p.add_argument(
        "--pairs",
        type=int,
        default=None,
        help="training pairs from the pool for Table 1's intervals (default 10)",
    )
    p.add_argument(
        "--augmentation-seeds",
        type=int,
        default=None,
        help="augmented TP-GMM seeds per training pair in Table 1 (default 5)",
    )
    p.add_argument(
        "--n-augmented",
        default=None,
        help="numbers of augmented demos of Fig. 7b, comma list (default 0,1,2,3,5,7,10)",
    )
    p.add_argument("--no-video", action="store_true", help="do not render the example videos")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="only rebuild tables and figures from the files in --out",
    )
    plan_args.add_plan_options(p)
    cliargs.add_seed(p)
    cliargs.add_out_folder(p, cliargs.DEFAULT_OUT)
    cliargs.add_jobs(p)
    p.add_argument("--max-trials", type=int, default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from experiments.paper import PAPER_TASKS, PaperConfig, run_paper
    from experiments.protocol import PAPER_METHODS
    from experiments.report import CONFIG_FILE, build_report

    out = cliargs.writable_dir(args.out)
    if args.report_only:
        if not (Path(out) / CONFIG_FILE).exists():
            raise UsageError(
                f"{out} holds no paper run ({CONFIG_FILE} missing); run `fwmg paper` first."
            )
        for f in build_report(out):
            print(f)
        return 0
    tasks = cliargs.resolve_tasks(_singular(args, "task"), default=PAPER_TASKS)
    methods = cliargs.resolve_methods(_singular(args, "method"), default=PAPER_METHODS)
    params = cliargs.method_params(args)
    cliargs.check_method_params(methods, params, tasks[0])
    which = cliargs.parse_situations(args.situations)
    if which in ("validation", "train"):
        raise UsageError(
            "fwmg paper's success study uses random20 or a count N; use fwmg evaluate for other sets."
        )
    pool_size = cliargs.positive(args.pool_size, "--pool-size", allow_none=False)
    combinations = cliargs.positive(args.combinations, "--combinations", allow_none=False)
    repeats = cliargs.positive(args.repeats, "--repeats", allow_none=False)
    assert pool_size is not None and combinations is not None and repeats is not None
    if pool_size < 2:
        raise UsageError(
            f"--pool-size must be at least 2 (Fig. 7a starts at 2 demos), got {pool_size}."
        )
    if args.demos is not None and not Path(args.demos).is_dir():
        raise UsageError(f"demo folder {args.demos!r} does not exist (--demos).")
    from experiments.analysis import N_AUGMENTATION_SEEDS, N_AUGMENTED, N_PAIRS

    pairs = cliargs.positive(args.pairs, "--pairs", allow_none=True)
    seeds = cliargs.positive(args.augmentation_seeds, "--augmentation-seeds", allow_none=True)

    n_augmented: tuple[int, ...] = N_AUGMENTED
    if args.n_augmented is not None:
        try:
            n_augmented = tuple(int(v) for v in args.n_augmented.split(",") if v.strip())
        except ValueError:
            raise UsageError(
                f"--n-augmented must be a comma list of counts, got {args.n_augmented!r}."
            ) from None
        if not n_augmented or min(n_augmented) < 0:
            raise UsageError(f"--n-augmented counts must be >= 0, got {args.n_augmented!r}.")
    executor, jobs = cliargs.executor_from_args(args)
    config = PaperConfig(
        tasks=tuple(tasks),
        methods=tuple(methods),
        situations=which,
        seed=args.seed,
        pool_size=pool_size,
        combinations=combinations,
        repeats=repeats,
        pairs=N_PAIRS if pairs is None else pairs,
        augmentation_seeds=N_AUGMENTATION_SEEDS if seeds is None else seeds,
        n_augmented=n_augmented,
        video=not args.no_video,
        plan=plan_args.plan_options(args),
        demos_dir=args.demos,
        method_params=params,
    )
    t0 = time.perf_counter()
    files = run_paper(
        config,
        out,
        executor=executor,
        jobs=jobs,
        progress=cliargs.progress_enabled(args),
        max_trials=args.max_trials,
    )
    print((out / "table1.md").read_text())
    print((out / "success.md").read_text())
    print(f"{len(files)} files in {out} ({time.perf_counter() - t0:.0f} s)")
    return 0


def _singular(args: argparse.Namespace, name: str) -> str | None:
    """``--NAME``, or the older ``--NAMEs`` with a note (not both)."""
    value, plural = getattr(args, name), getattr(args, f"{name}s_plural")
    if plural is None:
        return value
    if value is not None:
        raise UsageError(f"give --{name} or --{name}s, not both (they are the same option).")
    print(
        f"fwmg paper: note: --{name}s is now spelled --{name}, as in the other commands; "
        f"--{name}s still works.",
        file=sys.stderr,
    )
    return plural
