"""Executors the runner runs trials in: a process pool of clean interpreters that restarts when
a worker dies (:class:`RestartingProcessPool`), stopping any executor after Ctrl-C, and a Dask
cluster's executor.

Workers ignore SIGINT: on Ctrl-C the parent stops them (:func:`stop_executor`). A worker whose
parent died exits by itself, so no orphan goes on computing trials nobody will collect.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from experiments.errors import UsageError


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
