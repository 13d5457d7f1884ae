"""The protocol's expert demos: recorded (or reused) per task and set, loaded preprocessed.

Per task: 2 training demos, 4 validation demos (their situations are trials with ground truth)
and a pool of demos for the "error vs number of demos" study, all recorded by the scripted
expert and cached in :func:`protocol_demo_root` (``<out>/demos``).

**The demos layout**, the one every command writes and reads (docs/commands.md): a demos folder
``DEMOS`` holds ``DEMOS/<task>/<set>/`` with ``index.json`` and one ``.npz`` per demo, ``<set>``
one of train, validation, pool (``fwmg teleop`` saves into ``train``, its demos marked
``teleop``). ``fwmg record --out DEMOS`` writes it, ``--demos DEMOS`` reads it (or a set folder
``DEMOS/<task>/<set>`` itself), and ``evaluate``, ``paper``, ``render`` and ``dataset`` cache the
protocol's demos in ``<out>/demos`` (``<out>/demos-seed<N>`` for ``--seed N`` != 0), which every
``--demos`` takes as it is.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import fwmg
from fwmg import Demonstration

DEMO_SETS = ("train", "validation", "pool")
"""The demo sets of a task, in recording order."""


def demo_set_folder(root: str | Path, task: str, set_name: str) -> Path:
    """``root/<task>/<set_name>``: where a demos folder keeps one task's demos of one set."""
    return Path(root) / task / set_name


def protocol_demo_root(out: str | Path, seed: int) -> Path:
    """The demos folder in which a command with ``--out out --seed seed`` caches the protocol's
    expert demos: ``out/demos`` (``out/demos-seed<N>`` for a seed N != 0: other demos)."""
    return Path(out) / ("demos" if seed == 0 else f"demos-seed{seed}")


@dataclass(frozen=True)
class ProtocolDemos:
    """Demo file paths of one task, per set, in set order."""

    task: str
    train: tuple[str, ...]
    validation: tuple[str, ...]
    pool: tuple[str, ...] = ()


def dataset_files(directory: str | Path) -> list[str]:
    """Paths of the demos a dataset directory's ``index.json`` lists, in order."""
    from fwmg.demo_file import read_index

    directory = Path(directory)
    return [str(directory / e["file"]) for e in read_index(directory)["demos"]]


def record_protocol_demos(
    task: str,
    demo_root: str | Path,
    seed: int,
    *,
    sets: Sequence[str] = DEMO_SETS,
    pool_size: int | None = None,
    jobs: int = 1,
    executor: Executor | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> ProtocolDemos:
    """Record (or reuse the cached) expert demos of ``task`` under ``demo_root/<task>/<set>``
    (``demo_root`` is the demos folder of this ``seed``: :func:`protocol_demo_root`).

    With an executor, the sets are recorded concurrently (each set's demos are submitted to
    it from its own thread), so the workers never wait for a set to finish.

    Args:
        pool_size: record only the first ``pool_size`` pool demos (None: the whole pool).
    """

    def one(set_name: str) -> tuple[str, ...]:
        return record_demo_set(
            task,
            set_name,
            demo_root,
            seed,
            pool_size=pool_size,
            jobs=jobs,
            executor=executor,
            progress=progress,
        )

    if executor is not None and len(sets) > 1:
        with ThreadPoolExecutor(max_workers=len(sets)) as threads:
            files = dict(zip(sets, threads.map(one, sets)))
    else:
        files = {s: one(s) for s in sets}
    return ProtocolDemos(
        task=task,
        train=files.get("train", ()),
        validation=files.get("validation", ()),
        pool=files.get("pool", ()),
    )


def record_demo_set(
    task: str,
    set_name: str,
    demo_root: str | Path,
    seed: int,
    *,
    pool_size: int | None = None,
    jobs: int = 1,
    executor: Executor | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> tuple[str, ...]:
    """Record (or reuse) one demo set of ``task``; return its files in set order."""
    from envs.expert.recording import record_dataset

    out = demo_set_folder(demo_root, task, set_name)
    limit = pool_size if set_name == "pool" else None
    if limit is not None:
        # The pool is recorded in set order; only the missing head is recorded.
        have = len(dataset_files(out)) if (out / "index.json").exists() else 0
        limit = max(0, limit - have)
    try:
        record_dataset(
            task,
            set_name,
            out,
            seed,
            jobs=jobs,
            executor=executor,
            limit=limit,
            progress=None
            if progress is None
            else functools.partial(progress, f"{task} {set_name}"),
        )
    except Exception as exc:
        if set_name != "pool" and type(exc).__name__ != "ExpertFailedError":
            raise
        if set_name != "pool":
            from experiments.errors import UsageError

            raise UsageError(
                f"cannot record the {task} {set_name} demos: {exc}. Record or teleoperate them "
                f"(`fwmg record` / `fwmg teleop`) and pass the folder with --demos."
            ) from None
        # The pool only feeds Fig. 7a: go on with the demos the expert managed to record.
        print(
            f"warning: {task} pool: {type(exc).__name__}: {exc}; using the demos recorded so far",
            file=sys.stderr,
        )
    if set_name == "pool" and not (out / "index.json").exists():
        return ()  # the expert recorded no pool demo at all; Fig. 7a goes without
    paths = dataset_files(out)
    if set_name == "pool" and pool_size is not None:
        paths = paths[:pool_size]
    return tuple(paths)


MIN_POINT_DISTANCE = 0.004
"""Metres; points closer than this to the previous kept one are dropped before learning and
before J_DTW (the authors' preprocessing, ``fwmg.drop_close_points``). Recordings at the
control rate have ~1600 points per segment, mostly standstill; DTW costs grow with the square
of the length."""


@functools.lru_cache(maxsize=256)
def load_demonstration(path: str) -> Demonstration:
    """The 3-frame demonstration [start, source, target] of a demo file, preprocessed with
    ``fwmg.drop_close_points(MIN_POINT_DISTANCE)`` (first, last and gripper-event points kept)."""
    from fwmg.preprocess import drop_close_points

    return drop_close_points(fwmg.load_demo(path).to_demonstration(), MIN_POINT_DISTANCE)


def load_demonstrations(paths: Sequence[str]) -> list[Demonstration]:
    """:func:`load_demonstration` of every path, in order."""
    return [load_demonstration(str(p)) for p in paths]


@functools.lru_cache(maxsize=256)
def demo_place_time(path: str) -> float | None:
    """When the object of the demo file at ``path`` entered the target (s, the demo's clock;
    ``envs.sim.demo_events.recorded_place_time``), or None where it cannot tell."""
    from envs.sim.demo_events import recorded_place_time

    return recorded_place_time(fwmg.load_demo(path))
