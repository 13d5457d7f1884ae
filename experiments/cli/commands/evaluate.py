"""``fwmg evaluate``: run trials headless, print success rates, write JSONL, CSV, Markdown, PNG."""

from __future__ import annotations

import argparse
import sys
import time
from typing import TYPE_CHECKING

from experiments.cli import args as cliargs
from experiments.cli import plan_args
from experiments.errors import UsageError

if TYPE_CHECKING:
    from experiments.cli.method_params import Params
    from experiments.plan_options import PlanOptions
    from experiments.results import ResultsStore

CHART_FILE = "evaluation.png"
"""The success-rate chart written next to the tables."""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "evaluate",
        help="run trials headless and report success rates (Wilson 95%%) and J_DTW",
        description="Fit each method on the training demos and execute its plans in simulation, "
        "headless. Prints, per task and method, the success rate with a Wilson 95% interval, "
        "the failure reasons and J_DTW where ground truth exists (validation situations). "
        "Writes <out>/trials.jsonl (one row per trial; a rerun skips finished trials), "
        "<out>/evaluation.csv, <out>/evaluation.md, a success-rate chart <out>/evaluation.png "
        "(Wilson 95% error bars), and <out>/paired.md: an exact McNemar "
        "test of fwmg against every other method on the same situations (and, with "
        "--plan-rules shared,paper, <out>/rules_paired.md: each method under the two rule "
        "sets). --method expert adds the scripted expert re-planned in each situation. --orientation and "
        "--reference take comma lists (every combination runs). Without --demos, the "
        "protocol's training and validation demos are recorded by the scripted expert and "
        "cached in <out>/demos (<out>/demos-seed<N> for --seed N), a demos folder that every "
        "--demos takes. --method also takes package.module:ClassName, a method of "
        "your own, with --method-param NAME=VALUE for its constructor.",
    )
    p.add_argument("--task", default="all", help="task name, comma list, or all (default all)")
    cliargs.add_method(p, several=True, default="all")
    p.add_argument(
        "--situations",
        default="random20",
        help="random20, validation, train, or a count N of situations sampled from --seed",
    )
    p.add_argument(
        "--demos",
        default=None,
        help="folder of training demos (index.json + .npz, or <task>/train/ inside it)",
    )
    plan_args.add_plan_options(p, several=True, replan=True)
    plan_args.add_scenario(p)
    cliargs.add_seed(p)
    cliargs.add_out_folder(p, "results/evaluate")
    cliargs.add_jobs(p)
    p.add_argument("--max-trials", type=int, default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    tasks = cliargs.resolve_tasks(args.task)
    methods = cliargs.resolve_methods(args.method)
    params = cliargs.method_params(args)
    cliargs.check_method_params(methods, params, tasks[0])
    which = cliargs.parse_situations(args.situations)
    plan_args.check_scenario(which, plan_args.scenario(args))
    plan_options = plan_args.plan_options_list(args)  # bad rules fail before any recording
    if args.max_trials is not None and args.max_trials < 0:
        raise UsageError(f"--max-trials must be >= 0, got {args.max_trials}.")
    if args.demos is not None:
        for task in tasks:  # a bad demos folder fails before --out is made or locked
            cliargs.resolve_demo_folder(args.demos, task)
    from experiments.pipeline import TRIALS_FILE  # after the checks: it loads the simulation
    from experiments.results import ResultsStore

    out = cliargs.writable_dir(args.out)
    print(_what_runs(tasks, methods, which, len(plan_options), args), file=sys.stderr)
    store = ResultsStore(out / TRIALS_FILE)
    with store.lock():  # a busy --out is refused before any work
        return _run(args, store, tasks, methods, params, which, plan_options)


def _what_runs(
    tasks: list[str], methods: list[str], which: str | int, variants: int, args: argparse.Namespace
) -> str:
    """What a run will do, said before it starts (a bare ``fwmg evaluate`` runs a lot)."""
    from envs.situation_files import situation_set

    if isinstance(which, int):
        per_task, named = which, f"sampled from --seed {args.seed}"
    else:
        per_task, named = len(situation_set(tasks[0], which)), which
    n = len(tasks) * len(methods) * per_task * variants
    rules = f" x {variants} plan-rule combinations" if variants > 1 else ""
    return (
        f"fwmg evaluate: {len(tasks)} task(s) ({', '.join(tasks)}) x {len(methods)} method(s) "
        f"({', '.join(methods)}) x {per_task} situations ({named}){rules} = {n} trials into "
        f"{args.out} (--task, --method and --situations choose)"
    )


def _run(
    args: argparse.Namespace,
    store: ResultsStore,
    tasks: list[str],
    methods: list[str],
    params: Params,
    which: str | int,
    plan_options: list[PlanOptions],
) -> int:
    from experiments.demos import protocol_demo_root
    from experiments.pipeline import (
        check_fits,
        evaluation_specs,
        prepare_demos,
        run_evaluation,
        write_evaluation_tables,
        write_paired_tables,
        write_rules_tables,
    )
    from experiments.plots import plot_success_bars
    from experiments.runner import make_process_pool, stop_executor
    from experiments.tables import success_text

    out = store.path.parent
    executor, jobs = cliargs.executor_from_args(args)
    progress = cliargs.progress_enabled(args)
    t0 = time.perf_counter()
    own = executor is None and jobs > 1
    if own:
        executor = make_process_pool(jobs)
    try:
        sets = ("train", "validation") if which == "validation" else ("train",)
        specs = []
        for task in tasks:
            demos = prepare_demos(
                task,
                out,
                args.seed,
                demos_dir=args.demos,
                sets=sets,
                executor=executor,
                jobs=jobs,
                progress=progress,
            )
            for options in plan_options:
                specs += evaluation_specs(
                    task,
                    methods,
                    which,
                    demos,
                    args.seed,
                    options,
                    params,
                    plan_args.scenario(args),
                )
        report = run_evaluation(
            specs,
            out,
            executor=executor,
            jobs=jobs,
            max_trials=args.max_trials,
            progress=progress,
            store=store,
        )
    except KeyboardInterrupt:
        if own:
            stop_executor(executor)  # do not wait for the trials in flight
        raise
    finally:
        if own and executor is not None:
            executor.shutdown(cancel_futures=True)
    if not report.rows:
        check_fits(report)  # nothing ran: no tables to write
    summaries = write_evaluation_tables(out, specs, task_order=tasks, method_order=methods)
    write_paired_tables(out, specs, task_order=tasks, method_order=methods)
    if len({o.rules for o in plan_options}) > 1:
        write_rules_tables(out, specs, task_order=tasks, method_order=methods)
    on = f"{which} sampled situations" if isinstance(which, int) else f"the {which} situations"
    chart = plot_success_bars(summaries, out / CHART_FILE, title=f"success rate on {on}")
    sys.stdout.write(_run_header(report.new, report.skipped, report.remaining, t0))
    sys.stdout.write(success_text(summaries))
    written = ", ".join(str(out / f) for f in ("trials.jsonl", "evaluation.csv", "evaluation.md"))
    print(f"wrote {written}, {chart}, {out / 'paired.md'}")
    if args.demos is None:
        root = protocol_demo_root(out, args.seed)
        print(f"demos recorded in {root} (every --demos takes it: fwmg fit --demos {root} ...)")
    check_fits(report)
    return 0


def _run_header(new: int, skipped: int, remaining: int, t0: float) -> str:
    left = f", {remaining} still to run (rerun to resume)" if remaining else ""
    return f"{new} trials run, {skipped} already done{left} ({time.perf_counter() - t0:.1f} s)\n"
