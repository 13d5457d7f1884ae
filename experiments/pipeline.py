"""The evaluation pipeline shared by ``fwmg evaluate`` and ``fwmg paper``.

demos (given, or recorded and cached under ``<out>/demos``) -> trial specs -> runner ->
``<out>/trials.jsonl`` -> success tables (read back from the file).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import replace
from pathlib import Path
from typing import Any

from experiments.cli.args import resolve_demo_folder
from experiments.cli.method_params import Params
from experiments.demos import ProtocolDemos, protocol_demo_root, record_protocol_demos
from experiments.plan_options import PlanOptions
from experiments.results import ResultsStore, trial_key
from experiments.rules_tables import write_rules_table
from experiments.runner import Pipeline, RunReport, TrialSpec, run_trials
from experiments.situations import scenario_label, situations_of
from experiments.table_protocol import rows_protocol
from experiments.tables import SuccessSummary, write_paired_table, write_success_tables
from experiments.trial_pipeline import SimPipeline, trial_specs

TRIALS_FILE = "trials.jsonl"


def _progress_printer(enabled: bool) -> Any:
    if not enabled:
        return None

    def show(label: str, done: int, total: int) -> None:
        if done >= total:  # sets record concurrently: one line per finished set
            print(f"demos {label}: {done}/{total}", file=sys.stderr, flush=True)

    return show


def prepare_demos(
    task: str,
    out: Path,
    seed: int,
    *,
    demos_dir: str | None = None,
    sets: Sequence[str] = ("train", "validation"),
    pool_size: int | None = None,
    executor: Executor | None = None,
    jobs: int = 1,
    progress: bool = True,
) -> ProtocolDemos:
    """The demo files of ``task``: training from ``demos_dir`` when given (validated), the rest
    (and everything when it is not given) recorded by the scripted expert into
    :func:`experiments.demos.protocol_demo_root` (``out/demos``).

    A ``demos_dir`` with ``<task>/validation`` or ``<task>/pool`` subfolders supplies those
    sets too.
    """
    given: dict[str, tuple[str, ...]] = {}
    if demos_dir is not None:
        given["train"] = tuple(resolve_demo_folder(demos_dir, task, "train"))
        for s in sets:
            sub = Path(demos_dir) / task / s
            if s != "train" and sub.is_dir():
                given[s] = tuple(resolve_demo_folder(demos_dir, task, s, minimum=1))
    missing = [s for s in sets if s not in given]
    recorded = (
        record_protocol_demos(
            task,
            protocol_demo_root(out, seed),
            seed,
            sets=missing,
            pool_size=pool_size,
            jobs=jobs,
            executor=executor,
            progress=_progress_printer(progress),
        )
        if missing
        else ProtocolDemos(task, (), ())
    )
    pool = given.get("pool", recorded.pool)
    if pool_size is not None:
        pool = pool[:pool_size]
    return ProtocolDemos(
        task=task,
        train=given.get("train", recorded.train),
        validation=given.get("validation", recorded.validation),
        pool=pool,
    )


def situation_label(which: str | int, scenario: str = "static") -> str:
    """The ``situation_set`` field of the trials: a set name, or ``sampledN``; ``-moving``
    appended in the moving scenario."""
    return scenario_label(which if isinstance(which, str) else f"sampled{which}", scenario)


def evaluation_specs(
    task: str,
    methods: Sequence[str],
    which: str | int,
    demos: ProtocolDemos,
    seed: int,
    options: PlanOptions | None = None,
    params: Params = (),
    scenario: str = "static",
) -> list[TrialSpec]:
    """Trials of ``methods`` on the situations ``which`` of ``task`` (validation ones carry their
    ground-truth demo) in ``scenario`` (``static``, ``moving``); ``params``
    (``--method-param``) go to every method's constructor."""
    situations = situations_of(task, which, seed, scenario)
    gt: Sequence[str] | None = None
    if which == "validation":
        gt = demos.validation
    elif which == "train":
        gt = demos.train
    specs = trial_specs(
        task, methods, situation_label(which, scenario), situations, demos.train, seed, gt, options
    )
    if not params:
        return specs
    return [replace(s, fit=replace(s.fit, params=params)) for s in specs]


def run_evaluation(
    specs: Sequence[TrialSpec],
    out: Path,
    *,
    executor: Executor | None = None,
    jobs: int = 1,
    max_trials: int | None = None,
    progress: bool = True,
    pipeline: Pipeline | None = None,
    store: ResultsStore | None = None,
) -> RunReport:
    """Run the trials not yet in ``out/trials.jsonl`` (``store``: that file's store, when the
    caller holds its lock already)."""
    return run_trials(
        specs,
        pipeline if pipeline is not None else SimPipeline(),
        store if store is not None else ResultsStore(out / TRIALS_FILE),
        jobs=jobs,
        executor=executor,
        max_trials=max_trials,
        progress=progress,
        description="trials",
    )


def check_fits(report: RunReport) -> None:
    """Raise :class:`MethodFailedError` naming each (task, method) whose fit raised."""
    from experiments.errors import MethodFailedError

    errors = report.fit_errors()
    if errors:
        lines = "; ".join(f"{m} on {t}: {e}" for (t, m), e in sorted(errors.items()))
        n = len(report.fit_failures)
        raise MethodFailedError(
            f"fitting failed, {lines} ({n} trial(s) not run; fix the method and rerun the same "
            "command to run them)"
        )


def write_evaluation_tables(
    out: Path,
    specs: Sequence[TrialSpec],
    stem: str = "evaluation",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> list[SuccessSummary]:
    """Tables of the trials ``specs`` read back from ``out/trials.jsonl``."""
    rows, protocol = _rows_with_protocol(out, specs)
    return write_success_tables(rows, out, stem, task_order, method_order, protocol)


def write_paired_tables(
    out: Path,
    specs: Sequence[TrialSpec],
    stem: str = "paired",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> Path:
    """``<stem>.md``/``.csv``: exact McNemar tests of fwmg against the other methods."""
    rows, protocol = _rows_with_protocol(out, specs)
    return write_paired_table(rows, out, stem, task_order, method_order, protocol)


def write_rules_tables(
    out: Path,
    specs: Sequence[TrialSpec],
    stem: str = "rules_paired",
    task_order: Sequence[str] = (),
    method_order: Sequence[str] = (),
) -> Path:
    """``<stem>.md``/``.csv``: each method under the ``shared`` against the ``paper`` plan
    rules on the same situations (exact McNemar, ``experiments.rules_tables``)."""
    rows, protocol = _rows_with_protocol(out, specs)
    return write_rules_table(rows, out, stem, task_order, method_order, protocol)


def _demo_names(specs: Sequence[TrialSpec]) -> dict[str, list[str]]:
    """The training demo files' names per task."""
    return {s.task: [Path(p).name for p in s.fit.demos] for s in specs}


def _rows_with_protocol(out: Path, specs: Sequence[TrialSpec]) -> tuple[list[dict[str, Any]], str]:
    """The rows of ``specs`` in ``out/trials.jsonl`` and the protocol paragraph of their tables."""
    rows = _rows_of(out, specs)
    return rows, rows_protocol(rows, _demo_names(specs))


def _rows_of(out: Path, specs: Sequence[TrialSpec]) -> list[dict[str, Any]]:
    wanted = {s.key for s in specs}
    return [r for r in ResultsStore(out / TRIALS_FILE).read() if trial_key(r) in wanted]
