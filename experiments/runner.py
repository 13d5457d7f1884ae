"""The parallel trial runner.

A trial is (task, method, situation, seed), described by a :class:`TrialSpec`
(:mod:`experiments.trial_spec`). The runner is generic over a *pipeline*: a picklable object
with ``fit(FitSpec) -> model`` and ``trial(model, TrialSpec) -> dict``. Trials run inline
(``jobs=1``), in a ``ProcessPoolExecutor`` or in any ``concurrent.futures.Executor`` passed in
(e.g. Dask's ``Client.get_executor()``; the executors are :mod:`experiments.executors`). Each
worker process fits each model once and caches it. The parent appends each row to the results
store as soon as its trial finishes, so an interrupted run loses only the trials in flight and a
rerun skips the finished ones. Exceptions and NaN inside a trial become a row with a failure
reason; they never stop the run. A worker process that dies (killed, out of memory) takes its
trials with it: the pool of :func:`make_process_pool` restarts and they are run again, up to
:data:`WORKER_RETRIES` times. Workers ignore SIGINT: on Ctrl-C the parent stops them
(:func:`stop_executor`) and the rows already stored stay, so the same command resumes the run.
"""

from __future__ import annotations

import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from experiments.errors import MethodFailedError, UsageError
from experiments.executors import (
    DASK_CONNECT_TIMEOUT_S,
    DASK_PROTOCOLS,
    PARENT_CHECK_S,
    RestartingProcessPool,
    dask_executor,
    default_jobs,
    make_process_pool,
    stop_executor,
)
from experiments.results import ResultsStore, Row, json_safe, sort_rows, trial_key
from experiments.trial_spec import FitSpec, Pipeline, TrialSpec
from fwmg.errors import UnknownMethodError
from fwmg.seeds import spawn_key

__all__ = [
    "DASK_CONNECT_TIMEOUT_S",
    "DASK_PROTOCOLS",
    "FAILURE_EXCEPTION",
    "FAILURE_FIT",
    "FAILURE_NAN",
    "FAILURE_WORKER",
    "PARENT_CHECK_S",
    "WORKER_RETRIES",
    "FitSpec",
    "Fitted",
    "Pipeline",
    "RestartingProcessPool",
    "RunReport",
    "TrialSpec",
    "clear_model_cache",
    "dask_executor",
    "default_jobs",
    "execute_trial",
    "fit_model",
    "make_process_pool",
    "run_trials",
    "spawn_key",
    "stop_executor",
]

WORKER_RETRIES = 2
"""How many times a trial whose worker process died is run again before it gets a
:data:`FAILURE_WORKER` row."""

FAILURE_FIT = "fit_failed"
"""Reason of a trial whose method raised while fitting: a bug in the method, not an outcome of
the task. Such rows are not stored (a rerun after the fix runs them); :attr:`RunReport.fit_failures`
holds them for the command to report."""
FAILURE_EXCEPTION = "exception"
"""Reason of a trial that raised inside the pipeline (message in the row's ``error``)."""
FAILURE_NAN = "nan"
"""Reason of a trial whose outcome contained NaN."""
FAILURE_WORKER = "worker_error"
"""Reason of a trial whose worker process died or could not run it."""


Fitted = tuple[Any, "str | None", float]
"""A fit's result: (model or None, error text or None, fit wall time in seconds)."""

_MODEL_CACHE: dict[tuple[str, FitSpec], Fitted] = {}


def fit_model(pipeline: Pipeline, spec: FitSpec) -> Fitted:
    """Fit ``spec`` (errors become the error text); cached per process."""
    key = (type(pipeline).__qualname__, spec)
    if key not in _MODEL_CACHE:
        t0 = time.perf_counter()
        try:
            _MODEL_CACHE[key] = (pipeline.fit(spec), None, time.perf_counter() - t0)
        except UnknownMethodError:
            raise  # checked in the parent: this process cannot load it, no trial's failure
        except MethodFailedError as exc:  # the method's own exception, as the method raised it
            error = _error_text(exc.__cause__ or exc)
            _MODEL_CACHE[key] = (None, error, time.perf_counter() - t0)
        except Exception as exc:
            _MODEL_CACHE[key] = (None, _error_text(exc), time.perf_counter() - t0)
    return _MODEL_CACHE[key]


def clear_model_cache() -> None:
    """Forget the models fitted in this process."""
    _MODEL_CACHE.clear()


def _has_nan(value: Any) -> bool:
    if isinstance(value, float):
        return math.isnan(value)
    if isinstance(value, dict):
        return any(_has_nan(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return any(_has_nan(v) for v in value)
    return False


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"[:500]


def execute_trial(pipeline: Pipeline, spec: TrialSpec, fitted: Fitted | None = None) -> Row:
    """Run one trial in this process and return its row; never raises for trial failures.

    Args:
        fitted: the model, fitted elsewhere (it joins this process's cache); None fits here.
    """
    t0 = time.perf_counter()
    row = spec.base_row()
    row.update(success=False, reason=None, dtw=None, sim_time_s=0.0, worker=os.getpid())
    if fitted is not None:
        _MODEL_CACHE.setdefault((type(pipeline).__qualname__, spec.fit), fitted)
    model, fit_error, fit_time = fit_model(pipeline, spec.fit)
    row["fit_time_s"] = fit_time
    if fit_error is not None:
        row.update(reason=FAILURE_FIT, error=fit_error)
    else:
        try:
            result = pipeline.trial(model, spec)
        except Exception as exc:
            row.update(reason=FAILURE_EXCEPTION, error=_error_text(exc))
            row["traceback"] = traceback.format_exc(limit=4)[-2000:]
        else:
            nan_fields = sorted(k for k, v in result.items() if _has_nan(v))
            row.update(json_safe(result))
            if nan_fields:
                row.update(
                    success=False, reason=FAILURE_NAN, error=f"NaN in {', '.join(nan_fields)}"
                )
            row["success"] = bool(row.get("success", False))
            if row["success"]:
                row["reason"] = None
            elif row.get("reason") is None:
                row["reason"] = FAILURE_EXCEPTION
    row["wall_time_s"] = time.perf_counter() - t0
    return json_safe(row)


@dataclass
class RunReport:
    """What ``run_trials`` did.

    Attributes:
        rows: rows of every requested trial present in the store, sorted by key.
        new: number of trials run now.
        skipped: number already in the store.
        remaining: requested trials still missing (non-zero after ``max_trials``, and for
            the trials whose fit failed).
        fit_failures: rows of the trials whose method raised while fitting (not stored).
    """

    rows: list[Row]
    new: int
    skipped: int
    remaining: int
    fit_failures: list[Row] = field(default_factory=list)

    def fit_errors(self) -> dict[tuple[str, str], str]:
        """The error text of each (task, method) whose fit raised."""
        return {(r["task"], r["method"]): str(r.get("error")) for r in self.fit_failures}


def run_trials(
    specs: Sequence[TrialSpec],
    pipeline: Pipeline,
    store: ResultsStore,
    *,
    jobs: int = 1,
    executor: Executor | None = None,
    max_trials: int | None = None,
    progress: bool = True,
    description: str = "trials",
    on_row: Callable[[Row], None] | None = None,
) -> RunReport:
    """Run the trials of ``specs`` not yet in ``store``, appending each row as it finishes.

    Args:
        specs: the trials (their keys must be unique).
        pipeline: fits models and runs trials; pickled to the workers.
        store: where rows go; trials whose key is already there are skipped.
        jobs: worker processes when no executor is given; 1 runs inline in this process.
        executor: any ``concurrent.futures.Executor`` (it is not shut down here).
        max_trials: stop after this many new trials (the rest stay to do), None for all.
        progress: show a tqdm bar (done, success rate so far, ETA) on stderr.
        description: label of the bar.
        on_row: called in this process with each new row after it is stored.
    """
    keys = [s.key for s in specs]
    if len(set(keys)) != len(keys):
        raise ValueError("trial specs must have unique (task, method, situation set, index, seed).")
    with store.lock():
        store.repair()
        done = store.done_keys()
        todo = sorted((s for s in specs if s.key not in done), key=lambda s: s.key)
        skipped = len(specs) - len(todo)
        if max_trials is not None:
            todo_now = todo[: max(0, max_trials)]
        else:
            todo_now = todo
        if progress and not todo_now:
            print(f"{description}: all {len(specs)} trials already done", file=sys.stderr)
        bar = tqdm(
            total=len(todo_now),
            desc=description,
            unit="trial",
            disable=not progress or not todo_now,
            dynamic_ncols=True,
        )
        n_success = 0
        fit_failures: list[Row] = []

        def record(row: Row) -> None:
            nonlocal n_success
            if row.get("reason") == FAILURE_FIT:
                fit_failures.append(row)
            else:
                store.append(row)
            n_success += bool(row.get("success"))
            bar.update(1)
            bar.set_postfix(success=f"{n_success}/{bar.n}")
            if on_row is not None:
                on_row(row)

        try:
            if executor is None and jobs <= 1:
                for spec in todo_now:
                    record(execute_trial(pipeline, spec))
            else:
                _run_in_executor(todo_now, pipeline, record, executor, jobs)
        finally:
            bar.close()
        wanted = set(keys)
        rows = sort_rows(r for r in store.read() if trial_key(r) in wanted)
    return RunReport(
        rows=rows,
        new=len(todo_now) - len(fit_failures),
        skipped=skipped,
        remaining=len(specs) - len(rows),
        fit_failures=fit_failures,
    )


def _worker_failure_row(spec: TrialSpec, exc: BaseException) -> Row:
    row = spec.base_row()
    row.update(success=False, reason=FAILURE_WORKER, error=_error_text(exc), dtw=None)
    row.update(sim_time_s=0.0, wall_time_s=0.0)
    return row


def _run_in_executor(
    specs: Iterable[TrialSpec],
    pipeline: Pipeline,
    record: Callable[[Row], None],
    executor: Executor | None,
    jobs: int,
) -> None:
    own = executor is None
    ex = make_process_pool(jobs) if executor is None else executor
    specs = list(specs)
    try:
        # Each model is fitted once, in parallel, then shipped with its trials: no worker
        # refits what another one already fitted. A model's trials go to the pool as soon as
        # it is fitted, so that no worker waits for the last fit.
        fit_specs = sorted({s.fit for s in specs}, key=lambda f: (f.task, f.method, f.demos))
        fits: dict[Future[Fitted], FitSpec] = {
            ex.submit(fit_model, pipeline, f): f for f in fit_specs
        }
        fitted: dict[FitSpec, Fitted | None] = {}
        futures: dict[Future[Row], tuple[TrialSpec, int]] = {}
        while fits or futures:
            pending: list[Future[Any]] = [*fits, *futures]
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            done_fits = [f for f in finished if f in fits]
            for fit_future in sorted(done_fits, key=lambda f: fit_specs.index(fits[f])):
                f = fits.pop(fit_future)
                try:
                    fitted[f] = fit_future.result()
                except Exception:  # e.g. a model that cannot travel back: each worker fits it
                    fitted[f] = None
                for s in specs:
                    if s.fit == f:
                        futures[ex.submit(execute_trial, pipeline, s, fitted[f])] = (s, 0)
            trials = [f for f in finished if f in futures]
            for fut in sorted(trials, key=lambda f: futures[f][0].key):
                spec, attempt = futures.pop(fut)
                try:
                    row = fut.result()
                except BrokenProcessPool as exc:  # a worker died and took its trials with it
                    if attempt < WORKER_RETRIES and isinstance(ex, RestartingProcessPool):
                        again = ex.submit(execute_trial, pipeline, spec, fitted[spec.fit])
                        futures[again] = (spec, attempt + 1)
                        continue
                    row = _worker_failure_row(spec, exc)
                except UnknownMethodError as exc:  # not a trial's failure: nothing to store
                    raise UsageError(
                        f"a worker cannot load the method: {exc} Make it importable where the "
                        "workers run (install the package there, or put it on their PYTHONPATH)."
                    ) from None
                except Exception as exc:  # the worker could not unpickle or run the trial
                    row = _worker_failure_row(spec, exc)
                record(row)
    except BaseException:
        if own:
            stop_executor(ex)
        raise
    finally:
        if own:
            ex.shutdown(wait=True, cancel_futures=True)
