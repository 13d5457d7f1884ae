"""Demo datasets: record the scripted expert's demos of a situation set into a directory.

A dataset directory holds one ``.npz`` per demo (``fwmg.demo_file`` schema) and an
``index.json`` listing them in order. Demo ``i`` of a dataset is recorded with its own
generator ``numpy.random.default_rng([seed, i])``, so that it does not depend on the other
demos: an interrupted ``record`` rerun skips the finished, valid files and records only the
rest, and gives the same dataset as an uninterrupted run. Files and the index are written
atomically, so an interruption never leaves a half-written file under its final name.

Sets: ``train`` (2) and ``validation`` (4) are the fixed situation sets of ``envs.situations``;
``pool`` is :data:`POOL_SIZE` demos in situations sampled with ``default_rng([seed, POOL_SALT])``.

A directory can hold several datasets, one per (task, set): recording merges into its index, and
the other tasks' and sets' entries stay. Each dataset has one seed, and a directory holds demos of
one expert style (``envs.expert.planner.EXPERT_STYLES``): recording a (task, set) already there with
another seed or style is refused (:class:`RecordingError` naming ``--overwrite``) unless
``overwrite`` replaces that dataset; nothing is replaced silently. The index names each dataset
(``datasets``), its entries their ``task`` and ``set``; a directory holding a single dataset also
keeps its ``task``, ``set``, ``seed`` and ``n_demos`` at the top as before.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fwmg.demo_file import DemoRecord, load_demo, load_demos, read_index, save_demo, write_index
from fwmg.errors import DemoFileError

if TYPE_CHECKING:
    from envs.situation import Situation

DEMO_SETS = ("train", "validation", "pool")
"""Names accepted by :func:`record_dataset`."""

POOL_SIZE = 14
"""Demos per task in the ``pool`` set (the size of the authors' real flower dataset)."""

POOL_SALT = 14_000
"""Second seed word of the pool's situation sampler, apart from the per-demo seeds."""


class RecordingError(ValueError):
    """A dataset cannot be recorded as asked (unknown set, or the expert kept failing)."""


@dataclass(frozen=True)
class DemoJob:
    """One demo to record: demo ``index`` of set ``set_name``, in ``situation``."""

    task: str
    set_name: str
    index: int
    situation: Situation
    seed: int
    style: str = "direct"

    @property
    def file_name(self) -> str:
        return f"{self.task}_{self.set_name}_{self.index:03d}.npz"

    @property
    def seed_words(self) -> list[int]:
        return [self.seed, self.index]


def dataset_situations(task: str, set_name: str, seed: int) -> list[Situation]:
    """The situations of ``set_name`` for ``task`` (``pool`` depends on ``seed``)."""
    if set_name not in DEMO_SETS:
        raise RecordingError(f"unknown demo set {set_name!r}; valid sets are {list(DEMO_SETS)}.")
    from envs.sampling import sample_situations  # the simulator, where needed
    from envs.situation_files import situation_set

    if set_name == "pool":
        rng = np.random.default_rng([seed, POOL_SALT])
        return list(sample_situations(task, POOL_SIZE, rng))
    return list(situation_set(task, set_name))


def _matches(record: DemoRecord, job: DemoJob) -> bool:
    meta = record.metadata
    return bool(
        meta.get("task") == job.task
        and meta.get("situation") == _json_value(job.situation.to_dict())
        and meta.get("seed") == job.seed_words
        and meta.get("source") == "scripted"
        and meta.get("style") == job.style
    )


def _json_value(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists)."""
    return json.loads(json.dumps(value))


def _existing(path: Path, job: DemoJob) -> DemoRecord | None:
    """The finished demo at ``path`` if it is valid and was recorded for ``job``."""
    if not path.is_file():
        return None
    try:
        record = load_demo(path)
    except DemoFileError:
        return None
    return record if _matches(record, job) else None


def _index_entry(job: DemoJob, record: DemoRecord) -> dict[str, Any]:
    return {
        "file": job.file_name,
        "task": job.task,
        "set": job.set_name,
        "index": job.index,
        "seed": job.seed_words,
        "situation": _json_value(job.situation.to_dict()),
        "attempts": record.metadata.get("attempts", 1),
        "n_samples": len(record),
        "duration_s": float(record.time[-1] - record.time[0]),
    }


def record_one(job: DemoJob, out_dir: str) -> Path:
    """Record the expert's demo for ``job`` and save it; return its path (worker process)."""
    from envs.expert.run import record_expert_demo  # the simulator, only where it is needed

    record = record_expert_demo(
        job.task,
        job.situation,
        np.random.default_rng(job.seed_words),
        metadata={"set": job.set_name, "index": job.index, "seed": job.seed_words},
        style=job.style,
    )
    return save_demo(Path(out_dir) / job.file_name, record)


def record_dataset(
    task: str,
    set_name: str,
    out_dir: str | os.PathLike[str],
    seed: int,
    *,
    jobs: int = 1,
    limit: int | None = None,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
    situations: Sequence[Situation] | None = None,
    recorder: Callable[[DemoJob, str], object] | None = None,
    style: str = "direct",
    overwrite: bool = False,
) -> list[dict[str, Any]]:
    """Record the expert's demos of ``set_name`` for ``task`` into ``out_dir``.

    Finished valid demos already in ``out_dir`` are kept; the index is rewritten atomically
    after each new demo, listing the demos finished so far in set order after the entries of
    the directory's other datasets (kept as they are).

    Args:
        task: a registered task name.
        set_name: ``train``, ``validation`` or ``pool``.
        out_dir: dataset directory (created if missing).
        seed: dataset seed; demo ``i`` uses ``default_rng([seed, i])``.
        jobs: worker processes (ignored when ``executor`` is given).
        limit: record at most this many new demos, then stop (None: all).
        executor: any ``concurrent.futures.Executor`` to record in.
        progress: called as ``progress(done, total)`` after each demo.
        situations: the set's situations (default: :func:`dataset_situations`).
        recorder: records and saves one demo as ``out_dir/job.file_name`` (default
            :func:`record_one`; must be picklable to run in worker processes).
        style: the expert's style (``envs.expert.planner.EXPERT_STYLES``).
        overwrite: replace this (task, set)'s demos if they were recorded with another seed
            or style (the directory's other datasets stay).

    Returns:
        The index entries of the finished demos, in set order.

    Raises:
        RecordingError: unknown set or style; or the directory holds this (task, set) with
            another seed or style, or other datasets of another style.
    """
    from envs.expert.planner import EXPERT_STYLES

    out = Path(out_dir)
    if set_name not in DEMO_SETS:
        raise RecordingError(f"unknown demo set {set_name!r}; valid sets are {list(DEMO_SETS)}.")
    if style not in EXPERT_STYLES:
        raise RecordingError(
            f"unknown expert style {style!r}; valid styles: {', '.join(EXPERT_STYLES)}."
        )
    out.mkdir(parents=True, exist_ok=True)
    with _index_lock(out):
        _check_compatible(_read_datasets(out)[0], task, set_name, seed, style, overwrite, out)
    if situations is None:
        situations = dataset_situations(task, set_name, seed)
    record = recorder or record_one
    all_jobs = [DemoJob(task, set_name, i, s, seed, style) for i, s in enumerate(situations)]
    entries: dict[int, dict[str, Any]] = {}
    todo: list[DemoJob] = []
    for job in all_jobs:
        existing = _existing(out / job.file_name, job)
        if existing is None:
            todo.append(job)
        else:
            entries[job.index] = _index_entry(job, existing)
    if limit is not None:
        todo = todo[: max(0, limit)]
    info = {"task": task, "set": set_name, "seed": seed, "style": style, "n_demos": len(all_jobs)}

    def finish(job: DemoJob) -> None:
        entries[job.index] = _index_entry(job, load_demo(out / job.file_name))
        _merge_index(out, info, [entries[i] for i in sorted(entries)])
        if progress is not None:
            progress(len(entries), len(all_jobs))

    _merge_index(out, info, [entries[i] for i in sorted(entries)])
    if executor is None and jobs <= 1:
        for job in todo:
            record(job, str(out))
            finish(job)
    else:
        own = executor is None
        pool = executor if executor is not None else ProcessPoolExecutor(max_workers=jobs)
        try:
            futures = [(job, pool.submit(record, job, str(out))) for job in todo]
            for job, future in futures:
                future.result()
                finish(job)
        finally:
            if own:
                pool.shutdown(cancel_futures=True)
    return [entries[i] for i in sorted(entries)]


def dataset_name(task: str, set_name: str) -> str:
    """The key of a (task, set) in an index's ``datasets``."""
    return f"{task}/{set_name}"


def _read_datasets(out: Path) -> tuple[dict[str, dict[str, Any]], list[dict[str, Any]]]:
    """(datasets by :func:`dataset_name`, entries with their task and set) of ``out``'s index;
    an index from before merging (one dataset, named at its top) is read as that dataset."""
    if not (out / "index.json").is_file():
        return {}, []
    try:
        index = read_index(out)
    except DemoFileError as exc:
        raise RecordingError(
            f"{exc} Move it away (it is not overwritten) or record into another folder (--out)."
        ) from None
    entries = [dict(e) for e in index["demos"]]
    datasets = {k: dict(v) for k, v in index.get("datasets", {}).items()}
    if not datasets and "task" in index and "set" in index:
        info = {k: index.get(k) for k in ("task", "set", "seed", "style", "n_demos")}
        datasets[dataset_name(index["task"], index["set"])] = info
        for e in entries:
            e.setdefault("task", index["task"])
            e.setdefault("set", index["set"])
    return datasets, entries


def _check_compatible(
    datasets: dict[str, dict[str, Any]],
    task: str,
    set_name: str,
    seed: int,
    style: str,
    overwrite: bool,
    out: Path,
) -> None:
    """Refuse to replace a dataset silently or to mix expert styles in one directory."""
    name = dataset_name(task, set_name)
    mine = datasets.get(name)
    if mine is not None and not overwrite:
        if mine.get("seed") is not None and mine["seed"] != seed:
            raise RecordingError(
                f"{out} already holds the {set_name} demos of {task} recorded with seed "
                f"{mine['seed']}; record seed {seed} into another folder (--out), or pass "
                "--overwrite to replace them (the folder's other demos stay)."
            )
        if mine.get("style") is not None and mine["style"] != style:
            raise RecordingError(
                f"{out} already holds the {set_name} demos of {task} of the expert style "
                f"{mine['style']!r}; record the style {style!r} into another folder (--out), "
                "or pass --overwrite to replace them (the folder's other demos stay)."
            )
    others = sorted(
        k
        for k, d in datasets.items()
        if k != name and d.get("style") is not None and d["style"] != style
    )
    if others:
        raise RecordingError(
            f"{out} holds demos of the expert style {datasets[others[0]]['style']!r} "
            f"({', '.join(others)}); a folder holds one style: record the style {style!r} "
            "into another folder (--out)."
        )


@contextlib.contextmanager
def _index_lock(out: Path) -> Iterator[None]:
    """Serialise read-merge-write of ``out``'s index between processes recording into it."""
    fd = os.open(out, os.O_RDONLY)  # a lock on the folder itself: no lock file left behind
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _merge_index(out: Path, info: dict[str, Any], mine: list[dict[str, Any]]) -> None:
    """Write ``out``'s index with ``mine`` as the entries of ``info``'s (task, set), the other
    datasets' entries kept as they are."""
    name = dataset_name(info["task"], info["set"])
    with _index_lock(out):
        datasets, entries = _read_datasets(out)
        datasets[name] = dict(info)
        kept = [e for e in entries if dataset_name(e.get("task", ""), e.get("set", "")) != name]
        mine_files = {e["file"] for e in mine}
        kept = [e for e in kept if e["file"] not in mine_files]
        top: dict[str, Any] = {"datasets": datasets, "style": info["style"]}
        if len(datasets) == 1:
            top.update({k: info[k] for k in ("task", "set", "seed", "n_demos")})
        write_index(out, kept + mine, **top)


def append_to_index(
    out: str | os.PathLike[str], task: str, set_name: str, entry: dict[str, Any]
) -> None:
    """Add one demo's ``entry`` to ``out``'s index as a demo of (``task``, ``set_name``), e.g. a
    teleoperated demo (set ``teleop``); every other dataset of the folder is kept as it is."""
    folder = Path(out)
    name = dataset_name(task, set_name)
    with _index_lock(folder):
        datasets, entries = _read_datasets(folder)
        info = datasets.setdefault(name, {"task": task, "set": set_name})
        entries = [e for e in entries if e["file"] != entry["file"]]
        entries.append({**entry, "task": task, "set": set_name})
        info["n_demos"] = sum(dataset_name(e["task"], e["set"]) == name for e in entries)
        top: dict[str, Any] = {"datasets": datasets}
        styles = {d.get("style") for d in datasets.values()} - {None}
        if len(styles) == 1:
            top["style"] = styles.pop()
        if len(datasets) == 1:
            top.update({"task": task, "set": set_name})
        write_index(folder, entries, **top)


def load_dataset(out_dir: str | os.PathLike[str]) -> list[DemoRecord]:
    """Every demo of a dataset directory, validated, in index order (``fwmg.load_demos``)."""
    return load_demos(out_dir)


def dataset_info(out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The dataset-level fields of ``out_dir/index.json`` (task, set, seed, n_demos, style and
    ``datasets``, each (task, set)'s)."""
    return {k: v for k, v in read_index(out_dir).items() if k != "demos"}


def is_complete(
    out_dir: str | os.PathLike[str], task: str | None = None, set_name: str | None = None
) -> bool:
    """True if the index lists every demo of the (task, set) (default: of every dataset)."""
    try:
        datasets, entries = _read_datasets(Path(out_dir))
    except RecordingError:
        return False
    if task is not None and set_name is not None:
        datasets = {k: v for k, v in datasets.items() if k == dataset_name(task, set_name)}
    if not datasets:
        return False
    for name, info in datasets.items():
        n = sum(dataset_name(e.get("task", ""), e.get("set", "")) == name for e in entries)
        if n != info.get("n_demos", -1):
            return False
    return True
