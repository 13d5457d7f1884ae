"""``fwmg paper`` as a function: demos -> J_DTW studies -> trials -> report -> videos.

Every step writes files into the output folder and skips what is already there, so a rerun
after an interruption continues where it stopped; the report is then rebuilt from the files.
One process pool serves all steps, so each worker fits each model once.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from experiments.analysis import (
    N_AUGMENTATION_SEEDS,
    N_AUGMENTED,
    N_DEMOS_METHODS,
    N_DEMOS_RANGE,
    N_PAIRS,
    AnalysisBlock,
    run_block,
)
from experiments.cli.method_params import Params
from experiments.demos import ProtocolDemos
from experiments.executors import make_process_pool
from experiments.jdtw_tables import TABLE1_METHODS
from experiments.motion import PAPER_METHODS
from experiments.pipeline import (
    TRIALS_FILE,
    check_fits,
    evaluation_specs,
    prepare_demos,
    run_evaluation,
    situation_label,
)
from experiments.plan_options import PlanOptions
from experiments.report import CONFIG_FILE, TIMING_FILE, build_report
from experiments.results import ResultsStore, write_json_atomic
from experiments.revision import code_revision, dependency_versions
from experiments.trial_spec import TrialSpec


@dataclass(frozen=True)
class PaperConfig:
    """What ``fwmg paper`` regenerates.

    Attributes:
        tasks: tasks, in report order.
        methods: methods of the success-rate study.
        situations: ``random20`` or a count of sampled situations.
        seed: the run's seed.
        pool_size: pool demos per task (Fig. 7a; numbers of demos go up to min(6, pool_size)).
        combinations: combinations of pool demos per number of demos (Fig. 7a).
        repeats: sampler seeds per number of augmented demos (Fig. 7b).
        pairs: training pairs from the pool for Table 1's intervals.
        augmentation_seeds: augmented TP-GMM seeds per training pair in Table 1.
        n_augmented: numbers of augmented demos (Fig. 7b).
        video: render one successful and one failed trial per method.
        plan: the rules that make the executed plans (orientation, reference demos).
        demos_dir: folder of given demos (None: record the protocol's).
        method_params: constructor arguments of the success study's methods
            (``--method-param``).
    """

    tasks: tuple[str, ...]
    methods: tuple[str, ...] = PAPER_METHODS
    situations: str | int = "random20"
    seed: int = 0
    pool_size: int = 14
    combinations: int = 10
    repeats: int = 2
    pairs: int = N_PAIRS
    augmentation_seeds: int = N_AUGMENTATION_SEEDS
    n_augmented: tuple[int, ...] = N_AUGMENTED
    video: bool = True
    plan: PlanOptions = field(default_factory=PlanOptions)
    demos_dir: str | None = field(default=None)
    method_params: Params = ()

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["situation_set"] = situation_label(self.situations)
        d["variant"] = self.plan.variant
        d["code_revision"] = code_revision()
        d["versions"] = dependency_versions()
        return d


def analysis_blocks(
    config: PaperConfig, demos: dict[str, ProtocolDemos], out: Path
) -> list[AnalysisBlock]:
    """The J_DTW studies of every task, one block per number of demos (Figs. 7a, 7b) so that
    they spread over the workers."""
    blocks = []
    adir = str(out / "analysis")
    for t in config.tasks:
        d = demos[t]
        common: dict[str, Any] = {
            "task": t,
            "train": d.train,
            "validation": d.validation,
            "seed": config.seed,
            "out_dir": adir,
        }
        extra = tuple(m for m in config.methods if m not in TABLE1_METHODS)
        blocks.append(AnalysisBlock("table1", methods=(*TABLE1_METHODS, *extra), **common))
        if len(d.pool) >= 2:
            for c in range(config.pairs):
                blocks.append(
                    AnalysisBlock(
                        "table1pairs",
                        pool=d.pool,
                        combinations=config.pairs,
                        repeats=config.augmentation_seeds,
                        n_values=(c,),
                        **common,
                    )
                )
        for n in (n for n in N_DEMOS_RANGE if n <= len(d.pool)):
            blocks.append(
                AnalysisBlock(
                    "n_demos",
                    pool=d.pool,
                    methods=N_DEMOS_METHODS,
                    combinations=config.combinations,
                    n_values=(n,),
                    **common,
                )
            )
        for k in config.n_augmented:
            blocks.append(
                AnalysisBlock("augmented", repeats=config.repeats, n_values=(k,), **common)
            )
    # Longest first, so that the pool is not left waiting on one big block at the end.
    return sorted(blocks, key=_block_cost, reverse=True)


def _block_cost(block: AnalysisBlock) -> float:
    if block.study == "table1":
        return 30.0
    if block.study == "table1pairs":
        return 5.0 * block.repeats
    if block.study == "n_demos":
        return block.combinations * block.n_values[0] ** 1.5
    return block.repeats * (2.0 + block.n_values[0])


def _log(msg: str, progress: bool) -> None:
    if progress:
        print(msg, file=sys.stderr, flush=True)


def run_paper(
    config: PaperConfig,
    out: Path,
    *,
    executor: Executor | None = None,
    jobs: int = 1,
    progress: bool = True,
    max_trials: int | None = None,
) -> list[Path]:
    """Regenerate the paper's tables, figures (and videos) into ``out``; return the files.

    A second run on the same ``out`` is refused before any work (``ResultsLockedError``)."""
    store = ResultsStore(out / TRIALS_FILE)
    with store.lock():
        return _run_paper(config, out, store, executor, jobs, progress, max_trials)


def _run_paper(
    config: PaperConfig,
    out: Path,
    store: ResultsStore,
    executor: Executor | None,
    jobs: int,
    progress: bool,
    max_trials: int | None,
) -> list[Path]:
    timing: dict[str, float] = {}
    t_start = time.perf_counter()
    write_json_atomic(out / CONFIG_FILE, config.to_dict())
    own = executor is None and jobs > 1
    ex = make_process_pool(jobs) if own else executor
    try:
        t0 = time.perf_counter()

        def demos_of(t: str) -> ProtocolDemos:
            return prepare_demos(
                t,
                out,
                config.seed,
                demos_dir=config.demos_dir,
                sets=("train", "validation", "pool"),
                pool_size=config.pool_size,
                executor=ex,
                jobs=jobs,
                progress=progress,
            )

        if ex is not None:  # record every task's sets at once, each from its own thread
            with ThreadPoolExecutor(max_workers=len(config.tasks)) as threads:
                demos = dict(zip(config.tasks, threads.map(demos_of, config.tasks)))
        else:
            demos = {t: demos_of(t) for t in config.tasks}
        timing["demos_s"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        _log("J_DTW studies (Table 1, Figs. 5-7) ...", progress)
        blocks = analysis_blocks(config, demos, out)
        if ex is None:
            for b in blocks:
                run_block(b)
        else:
            for f in [ex.submit(run_block, b) for b in blocks]:
                f.result()
        timing["analysis_s"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        specs = []
        for t in config.tasks:
            specs += evaluation_specs(
                t,
                config.methods,
                config.situations,
                demos[t],
                config.seed,
                config.plan,
                config.method_params,
            )
        report = run_evaluation(
            specs,
            out,
            executor=ex,
            jobs=jobs,
            max_trials=max_trials,
            progress=progress,
            store=store,
        )
        timing["trials_s"] = time.perf_counter() - t0
        timing["trials"] = float(report.new)
        check_fits(report)

        videos: list[Path] = []
        if config.video and report.remaining == 0:
            from experiments.videos import render_examples

            t0 = time.perf_counter()
            _log("videos ...", progress)
            videos = render_examples(
                out,
                report.rows,
                specs,
                executor=ex,
                task_order=config.tasks,
                extra=moving_examples(config, demos),
            )
            timing["videos_s"] = time.perf_counter() - t0
    finally:
        if own and ex is not None:
            ex.shutdown(cancel_futures=True)
    timing["total_s"] = time.perf_counter() - t_start
    write_json_atomic(out / TIMING_FILE, timing)
    files = build_report(out)
    return [*files, *videos]


def moving_examples(
    config: PaperConfig, demos: dict[str, ProtocolDemos]
) -> list[tuple[TrialSpec, str]]:
    """One moving-target trial per task to film (fwmg replanned online on the first moving
    ``random20`` situation), when fwmg is among the methods."""
    from experiments.videos import MOVING_LABEL

    if "fwmg" not in config.methods:
        return []
    online = replace(config.plan, replan="online")
    return [
        (
            evaluation_specs(
                t, ["fwmg"], "random20", demos[t], config.seed, online, scenario="moving"
            )[0],
            MOVING_LABEL,
        )
        for t in config.tasks
    ]


PAPER_TASKS = ("roller_on_holder", "flower_in_vase")
"""The paper's two tasks, in its order: what ``fwmg paper`` runs, so that a task added to the
registry joins ``fwmg evaluate --task all`` without changing the paper's results."""


def default_tasks() -> Sequence[str]:
    """The tasks of ``fwmg paper``: :data:`PAPER_TASKS`."""
    return PAPER_TASKS
