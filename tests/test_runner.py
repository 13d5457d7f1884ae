"""The trial runner, with a fake pipeline (no simulation): resume, caching, failures, executors."""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from experiments.results import ResultsStore, without_timing
from experiments.runner import (
    FAILURE_EXCEPTION,
    FAILURE_FIT,
    FAILURE_NAN,
    FitSpec,
    TrialSpec,
    clear_model_cache,
    execute_trial,
    run_trials,
)


@dataclass(frozen=True)
class FakePipeline:
    """Success drawn from the trial's own generator; optional failures by situation index."""

    fit_log: str = ""
    raise_on: int = -1
    nan_on: int = -1
    fail_fit_method: str = ""

    def fit(self, spec: FitSpec) -> dict[str, Any]:
        if self.fit_log:
            with open(self.fit_log, "a") as fh:
                fh.write(f"{os.getpid()} {spec.task} {spec.method}\n")
        if spec.method == self.fail_fit_method:
            raise RuntimeError("cannot fit")
        return {"threshold": 0.3 if spec.method == "good" else 0.7}

    def trial(self, model: dict[str, Any], spec: TrialSpec) -> dict[str, Any]:
        if spec.situation == self.raise_on:
            raise RuntimeError("boom in trial")
        rng = spec.rng()
        u = float(rng.random())
        success = u > model["threshold"]
        dtw = float("nan") if spec.situation == self.nan_on else float(rng.random())
        return {
            "success": success,
            "reason": None if success else "not_placed",
            "dtw": dtw,
            "sim_time_s": 2.5,
        }


def make_specs(
    n: int = 6, seed: int = 0, methods: tuple[str, ...] = ("good", "bad")
) -> list[TrialSpec]:
    specs = []
    for task in ("task_a", "task_b"):
        for m in methods:
            fit = FitSpec(task=task, method=m, demos=("d0.npz", "d1.npz"), seed=seed)
            for i in range(n):
                specs.append(TrialSpec(task, m, "random20", i, seed, fit, {"i": i}))
    return specs


@pytest.fixture(autouse=True)
def _fresh_cache() -> None:
    clear_model_cache()


def stable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [without_timing(r) for r in rows]


def test_inline_run_writes_one_row_per_trial(tmp_path: Path) -> None:
    specs = make_specs()
    store = ResultsStore(tmp_path / "trials.jsonl")
    report = run_trials(specs, FakePipeline(), store, progress=False)
    assert report.new == len(specs) and report.skipped == 0 and report.remaining == 0
    rows = store.read()
    assert len(rows) == len(specs)
    for r in rows:
        for f in ("task", "method", "situation", "seed", "success", "reason", "dtw"):
            assert f in r
        assert r["sim_time_s"] == 2.5 and r["wall_time_s"] >= 0
        assert (r["reason"] is None) == r["success"]
    # The two methods differ in their threshold, so their success counts differ.
    good = sum(r["success"] for r in rows if r["method"] == "good")
    bad = sum(r["success"] for r in rows if r["method"] == "bad")
    assert good > bad


def test_rerun_skips_finished_trials(tmp_path: Path) -> None:
    specs = make_specs()
    store = ResultsStore(tmp_path / "trials.jsonl")
    run_trials(specs, FakePipeline(), store, progress=False)
    again = run_trials(specs, FakePipeline(), store, progress=False)
    assert again.new == 0 and again.skipped == len(specs)
    assert len(store.path.read_text().splitlines()) == len(specs)


def test_rows_of_other_code_are_not_reused(tmp_path: Path) -> None:
    """A trial's identity includes the code revision: after a code change a rerun redoes the
    trials (the old rows stay in the file, unused); with the code unchanged it resumes."""
    from dataclasses import replace

    store = ResultsStore(tmp_path / "trials.jsonl")
    old = [replace(s, revision="aaaa") for s in make_specs(n=2)]
    new = [replace(s, revision="bbbb") for s in make_specs(n=2)]
    assert run_trials(old, FakePipeline(), store, progress=False).new == len(old)
    report = run_trials(new, FakePipeline(), store, progress=False)
    assert report.new == len(new) and report.skipped == 0
    assert {r["code_revision"] for r in report.rows} == {"bbbb"}
    assert run_trials(new, FakePipeline(), store, progress=False).skipped == len(new)
    assert len(store.read()) == len(old) + len(new)


def test_interrupted_then_resumed_equals_uninterrupted(tmp_path: Path) -> None:
    specs = make_specs()
    full = run_trials(specs, FakePipeline(), ResultsStore(tmp_path / "a.jsonl"), progress=False)
    store = ResultsStore(tmp_path / "b.jsonl")
    part = run_trials(specs, FakePipeline(), store, max_trials=5, progress=False)
    assert part.new == 5 and part.remaining == len(specs) - 5
    clear_model_cache()  # a new process after the interruption
    resumed = run_trials(specs, FakePipeline(), store, progress=False)
    assert resumed.new == len(specs) - 5 and resumed.remaining == 0
    assert stable(resumed.rows) == stable(full.rows)


def test_torn_last_line_is_tolerated_on_resume(tmp_path: Path) -> None:
    specs = make_specs()
    full = run_trials(specs, FakePipeline(), ResultsStore(tmp_path / "a.jsonl"), progress=False)
    store = ResultsStore(tmp_path / "b.jsonl")
    run_trials(specs, FakePipeline(), store, max_trials=4, progress=False)
    with store.path.open("a") as fh:
        fh.write('{"task": "task_a", "method": "go')  # killed mid-write
    assert len(store.read()) == 4
    resumed = run_trials(specs, FakePipeline(), store, progress=False)
    assert stable(resumed.rows) == stable(full.rows)
    assert all(
        line.startswith("{") and line.endswith("}") for line in store.path.read_text().splitlines()
    )


def test_same_seed_same_rows_different_seed_different(tmp_path: Path) -> None:
    a = run_trials(
        make_specs(seed=3), FakePipeline(), ResultsStore(tmp_path / "a.jsonl"), progress=False
    )
    b = run_trials(
        make_specs(seed=3), FakePipeline(), ResultsStore(tmp_path / "b.jsonl"), progress=False
    )
    c = run_trials(
        make_specs(seed=4), FakePipeline(), ResultsStore(tmp_path / "c.jsonl"), progress=False
    )
    assert stable(a.rows) == stable(b.rows)
    assert [r["dtw"] for r in a.rows] != [r["dtw"] for r in c.rows]


def test_exceptions_and_nan_become_failure_reasons(tmp_path: Path) -> None:
    specs = make_specs(methods=("good", "broken"))
    pipe = FakePipeline(raise_on=1, nan_on=2, fail_fit_method="broken")
    store = ResultsStore(tmp_path / "t.jsonl")
    report = run_trials(specs, pipe, store, progress=False)
    broken = [s for s in specs if s.method == "broken"]
    assert report.remaining == len(broken)  # a fit that raised is a bug, not an outcome
    by = {(r["task"], r["method"], r["situation"]): r for r in report.rows}
    boom = by[("task_a", "good", 1)]
    assert not boom["success"] and boom["reason"] == FAILURE_EXCEPTION
    assert "boom in trial" in boom["error"]
    nan = by[("task_a", "good", 2)]
    assert not nan["success"] and nan["reason"] == FAILURE_NAN and nan["dtw"] is None
    failed = {(r["task"], r["method"], r["situation"]): r for r in report.fit_failures}
    assert all(failed[("task_b", "broken", i)]["reason"] == FAILURE_FIT for i in range(6))
    assert ("task_b", "broken") in report.fit_errors()
    assert not any(r["method"] == "broken" for r in store.read())  # not stored: a rerun runs them
    clear_model_cache()  # the fixed method, as a new run would load it
    again = run_trials(specs, FakePipeline(), store, progress=False)
    assert again.new == len(broken) and again.remaining == 0


def test_model_fitted_once_per_process(tmp_path: Path) -> None:
    log = tmp_path / "fits.log"
    pipe = FakePipeline(fit_log=str(log))
    spec = make_specs()[0]
    for _ in range(3):
        execute_trial(pipe, spec)
    assert len(log.read_text().splitlines()) == 1


@pytest.mark.slow
def test_process_pool_matches_inline_and_caches_fits(tmp_path: Path) -> None:
    specs = make_specs(n=8)
    log = tmp_path / "fits.log"
    inline = run_trials(specs, FakePipeline(), ResultsStore(tmp_path / "a.jsonl"), progress=False)
    pooled = run_trials(
        specs,
        FakePipeline(fit_log=str(log)),
        ResultsStore(tmp_path / "b.jsonl"),
        jobs=2,
        progress=False,
    )
    assert stable(pooled.rows) == stable(inline.rows)
    lines = log.read_text().splitlines()
    assert len(lines) == 4, "each (task, method) is fitted exactly once for the whole pool"
    assert len({line.split(" ", 1)[1] for line in lines}) == 4


def test_any_executor_can_run_trials(tmp_path: Path) -> None:
    specs = make_specs()
    inline = run_trials(specs, FakePipeline(), ResultsStore(tmp_path / "a.jsonl"), progress=False)
    with ThreadPoolExecutor(max_workers=3) as ex:
        threaded = run_trials(
            specs, FakePipeline(), ResultsStore(tmp_path / "b.jsonl"), executor=ex, progress=False
        )
    assert stable(threaded.rows) == stable(inline.rows)


@pytest.mark.slow
def test_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    specs = make_specs(n=3)
    inline = run_trials(specs, FakePipeline(), ResultsStore(tmp_path / "a.jsonl"), progress=False)
    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_trials(
            specs,
            FakePipeline(),
            ResultsStore(tmp_path / "b.jsonl"),
            executor=client.get_executor(),
            progress=False,
        )
    assert stable(dask.rows) == stable(inline.rows)


def test_duplicate_trials_are_rejected(tmp_path: Path) -> None:
    spec = make_specs()[0]
    with pytest.raises(ValueError, match="unique"):
        run_trials([spec, spec], FakePipeline(), ResultsStore(tmp_path / "t.jsonl"), progress=False)


@dataclass(frozen=True)
class SlowFitPipeline(FakePipeline):
    """The ``bad`` model is fitted only once a trial of the ``good`` one has run."""

    good_trial_ran: threading.Event = field(default_factory=threading.Event)

    def fit(self, spec: FitSpec) -> dict[str, Any]:
        if spec.method == "bad" and not self.good_trial_ran.wait(timeout=10):
            raise RuntimeError("no trial ran while this model was being fitted")
        return super().fit(spec)

    def trial(self, model: dict[str, Any], spec: TrialSpec) -> dict[str, Any]:
        if spec.method == "good":
            self.good_trial_ran.set()
        return super().trial(model, spec)


def test_a_models_trials_start_before_the_other_fits_end(tmp_path: Path) -> None:
    specs = [s for s in make_specs(n=3) if s.task == "task_a"]
    with ThreadPoolExecutor(max_workers=2) as ex:
        report = run_trials(
            specs,
            SlowFitPipeline(),
            ResultsStore(tmp_path / "a.jsonl"),
            executor=ex,
            progress=False,
        )
    assert not report.fit_failures and report.remaining == 0
    inline = run_trials(specs, FakePipeline(), ResultsStore(tmp_path / "b.jsonl"), progress=False)
    assert stable(report.rows) == stable(inline.rows)
