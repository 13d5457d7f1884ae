"""The parallel trial runner.

A trial is (task, method, situation, seed). The runner is generic over a *pipeline*: a
picklable object with ``fit(FitSpec) -> model`` and ``trial(model, TrialSpec) -> dict``. Trials
run inline (``jobs=1``), in a ``ProcessPoolExecutor`` or in any ``concurrent.futures.Executor``
passed in (e.g. Dask's ``Client.get_executor()``). Each worker process fits each model once
and caches it. The parent appends each row to the results store as soon as its trial finishes,
so an interrupted run loses only the trials in flight and a rerun skips the finished ones.
Exceptions and NaN inside a trial become a row with a failure reason; they never stop the run.
A worker process that dies (killed, out of memory) takes its trials with it: the pool of
:func:`make_process_pool` restarts and they are run again, up to :data:`WORKER_RETRIES` times.
Workers ignore SIGINT: on Ctrl-C the parent stops them (:func:`stop_executor`) and the rows
already stored stay, so the same command resumes the run.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import threading
import time
import traceback
import zlib
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from tqdm import tqdm

from experiments.errors import UsageError
from experiments.identity import inputs_digest
from experiments.results import ResultsStore, Row, json_safe, sort_rows, trial_key
from fwmg.errors import UnknownMethodError
from fwmg.methods import MethodOrigin

WORKER_RETRIES = 2
"""How many times a trial whose worker process died is run again before it gets a
:data:`FAILURE_WORKER` row."""

FAILURE_FIT = "fit_failed"
"""Reason of a trial whose method could not be fitted."""
FAILURE_EXCEPTION = "exception"
"""Reason of a trial that raised inside the pipeline (message in the row's ``error``)."""
FAILURE_NAN = "nan"
"""Reason of a trial whose outcome contained NaN."""
FAILURE_WORKER = "worker_error"
"""Reason of a trial whose worker process died or could not run it."""


@dataclass(frozen=True)
class FitSpec:
    """What to fit: everything a worker needs to refit the model deterministically.

    Attributes:
        task: task name.
        method: method name (registry key, installed entry point or import path
            ``package.module:ClassName``; a worker imports it by this name).
        demos: demo file paths, in order.
        seed: seed of the fit's random generator.
        params: method parameter overrides as sorted ``(name, value)`` pairs.
    """

    task: str
    method: str
    demos: tuple[str, ...]
    seed: int
    params: tuple[tuple[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "method": self.method,
            "demos": list(self.demos),
            "seed": self.seed,
            "params": dict(self.params),
        }


@dataclass(frozen=True)
class TrialSpec:
    """One trial.

    Attributes:
        task: task name.
        method: method name.
        situation_set: the set the situation comes from ("random20", "validation", "random").
        situation: index of the situation in its set.
        seed: the run's seed.
        fit: how to fit the method the trial executes.
        situation_params: the situation as a JSON-safe dict (``Situation.to_dict()``).
        ground_truth: path of the demo recorded in this situation (for J_DTW), or None.
        variant: how the pipeline runs the trial when it has options ("" for its default).
        revision: the code revision the trial runs under (``experiments.revision``; "" when
            the pipeline does not track one), part of its identity: rows of other code are
            not reused.

    Its identity (:attr:`key`) adds :attr:`inputs_sha256`, the digest of the training demos'
    contents, the fit's settings, the situation's content and the ground truth
    (:func:`experiments.identity.inputs_digest`): rows of other inputs are not reused either.
    """

    task: str
    method: str
    situation_set: str
    situation: int
    seed: int
    fit: FitSpec
    situation_params: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    ground_truth: str | None = None
    variant: str = ""
    revision: str = ""

    @property
    def key(self) -> tuple[Any, ...]:
        """The identity of this trial's row (:func:`experiments.results.trial_key`)."""
        return trial_key(self.base_row())

    @property
    def inputs_sha256(self) -> str:
        """Digest of the inputs that decide the outcome besides the key's names."""
        from fwmg.methods import is_builtin_method

        fit = self.fit.to_dict()
        del fit["demos"]  # their contents are digested, not their paths
        origin = _method_origin(self.fit.method)
        if origin is not None and not is_builtin_method(self.fit.method):
            # the code revision covers fwmg's own methods only: a method of your own counts
            # with its version and source digest, so editing it redoes its trials
            fit["origin"] = origin.to_dict()
        return inputs_digest(self.fit.demos, fit, self.situation_params, self.ground_truth)

    def base_row(self) -> Row:
        row: Row = {
            "task": self.task,
            "method": self.method,
            "situation_set": self.situation_set,
            "situation": self.situation,
            "seed": self.seed,
            "variant": self.variant,
            "code_revision": self.revision,
            "inputs_sha256": self.inputs_sha256,
            "method_params": json_safe(dict(self.fit.params)),
        }
        origin = _method_origin(self.fit.method)
        if origin is not None:
            row.update(method_import_path=origin.import_path, method_version=origin.version)
        return row

    def rng(self) -> np.random.Generator:
        """The trial's own generator, derived from the seed and the trial's identity."""
        return np.random.default_rng(
            spawn_key(self.seed, self.task, self.method, self.situation_set, self.situation)
        )


def _method_origin(name: str) -> MethodOrigin | None:
    """Where method ``name`` comes from; None for a name no registry knows (the runner also
    runs pipelines of their own names). An import path that does not load raises."""
    from fwmg.methods import is_import_path, method_origin

    try:
        return method_origin(name)
    except UnknownMethodError:
        if is_import_path(name):
            raise
        return None


def spawn_key(seed: int, *names: Any) -> np.random.SeedSequence:
    """A seed sequence from ``seed`` and stable hashes of ``names`` (independent streams)."""
    words = [int(seed) & 0xFFFFFFFF]
    for n in names:
        words.append(zlib.crc32(str(n).encode()) if not isinstance(n, int) else int(n) & 0xFFFFFFFF)
    return np.random.SeedSequence(words)


class Pipeline(Protocol):
    """What the runner runs. Implementations must be picklable (module-level classes)."""

    def fit(self, spec: FitSpec) -> Any: ...

    def trial(self, model: Any, spec: TrialSpec) -> Row: ...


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


def default_jobs() -> int:
    """Number of worker processes by default: the number of cores."""
    return max(1, os.cpu_count() or 1)


PARENT_CHECK_S = 1.0
"""How often a worker checks that the process that started it is still alive, s."""


def _init_worker(parent: int) -> None:
    """Worker start-up: ignore SIGINT (Ctrl-C is the parent's to handle) and exit when the
    parent is gone (killed, e.g. by SIGTERM or SIGKILL), so no orphan goes on computing trials
    nobody will collect."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_S)
        os._exit(1)

    threading.Thread(target=watch, name="fwmg-parent-watch", daemon=True).start()


class RestartingProcessPool(Executor):
    """A ``ProcessPoolExecutor`` of clean (spawned) interpreters that starts a new pool when a
    worker died and broke the old one, so that the trials it took with it can be resubmitted.

    Workers ignore SIGINT; :meth:`stop` ends them at once (after Ctrl-C); a worker whose parent
    died exits by itself within :data:`PARENT_CHECK_S`.
    """

    def __init__(self, jobs: int):
        self.jobs = jobs
        self._lock = threading.Lock()
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.jobs,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(os.getpid(),),
        )

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        with self._lock:
            try:
                return self._pool.submit(fn, *args, **kwargs)
            except BrokenProcessPool:
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._new_pool()
                return self._pool.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)

    def stop(self) -> None:
        """Cancel what has not started and kill the workers (what they ran is lost)."""
        # ProcessPoolExecutor has no public way to end running work before Python 3.14.
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.kill()
        for process in processes:
            process.join(timeout=5)


def make_process_pool(jobs: int) -> RestartingProcessPool:
    """A process pool that starts clean interpreters (no forked MuJoCo/EGL state)."""
    return RestartingProcessPool(jobs)


def stop_executor(executor: Executor | None) -> None:
    """Stop ``executor`` now (after Ctrl-C): kill a :class:`RestartingProcessPool`'s workers,
    cancel the pending work of any other executor."""
    if isinstance(executor, RestartingProcessPool):
        executor.stop()
    elif executor is not None:
        executor.shutdown(wait=False, cancel_futures=True)


def dask_executor(address: str) -> Executor:
    """``distributed.Client(address).get_executor()``; needs the optional ``dask`` extra."""
    try:
        import distributed
    except ImportError as exc:  # the optional extra is not installed
        raise UsageError(
            "--scheduler needs the optional Dask extra: pip install 'fwmg[dask]'."
        ) from exc
    if "://" in address and address.split("://", 1)[0] not in DASK_PROTOCOLS:
        raise UsageError(
            f"--scheduler {address!r}: unknown protocol; give a Dask scheduler address such "
            f"as tcp://HOST:8786 (protocols: {', '.join(DASK_PROTOCOLS)})."
        )
    try:
        client = distributed.Client(address, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(
            f"--scheduler {address!r}: cannot reach a Dask scheduler there within "
            f"{DASK_CONNECT_TIMEOUT_S:g} s ({exc}); start one with `dask scheduler` or check "
            "the address (e.g. tcp://HOST:8786)."
        ) from None
    return client.get_executor()


DASK_PROTOCOLS = ("tcp", "tls", "inproc", "ucx", "ws", "wss")
"""Address protocols a Dask scheduler can listen on."""

DASK_CONNECT_TIMEOUT_S = 10.0
"""How long ``--scheduler`` waits for the scheduler to answer."""


@dataclass
class RunReport:
    """What ``run_trials`` did.

    Attributes:
        rows: rows of every requested trial present in the store, sorted by key.
        new: number of trials run now.
        skipped: number already in the store.
        remaining: requested trials still missing (non-zero after ``max_trials``).
    """

    rows: list[Row]
    new: int
    skipped: int
    remaining: int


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
        bar = tqdm(
            total=len(todo_now),
            desc=description,
            unit="trial",
            disable=not progress,
            dynamic_ncols=True,
        )
        n_success = 0

        def record(row: Row) -> None:
            nonlocal n_success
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
        rows=rows, new=len(todo_now), skipped=skipped, remaining=len(specs) - len(rows)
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
        # refits what another one already fitted.
        fit_specs = sorted({s.fit for s in specs}, key=lambda f: (f.task, f.method, f.demos))
        fit_futures = [ex.submit(fit_model, pipeline, f) for f in fit_specs]
        fitted: dict[FitSpec, Fitted | None] = {}
        for f, fit_future in zip(fit_specs, fit_futures):
            try:
                fitted[f] = fit_future.result()
            except Exception:  # e.g. a model that cannot travel back: each worker fits it
                fitted[f] = None
        futures: dict[Future[Row], tuple[TrialSpec, int]] = {
            ex.submit(execute_trial, pipeline, s, fitted[s.fit]): (s, 0) for s in specs
        }
        while futures:
            finished, _ = wait(futures, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=lambda f: futures[f][0].key):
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
