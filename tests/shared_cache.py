"""A folder built once per test session and shared by the pytest-xdist workers.

Each worker is its own process with its own session fixtures, so a session fixture alone would
still be built once per worker. :func:`session_cache` builds the folder in the session's base
temporary folder, which the workers share (``getbasetemp().parent`` under xdist, the base
folder itself without it). pytest makes that folder anew for every session, so a cached result
never outlives the checkout that made it; within a session the key names every input.

The first worker to ask builds under an exclusive lock (``fcntl.flock``, as the recorder's
index lock) into a private folder and renames it into place, so a reader sees a finished
folder or none; the other workers wait on the lock, then read.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import pickle
import re
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

_KEY = re.compile(r"[A-Za-z0-9_.=-]+")


def shared_base(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The session's temporary folder that every xdist worker of the session shares."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@contextlib.contextmanager
def _exclusive(lock_file: Path) -> Iterator[None]:
    fd = os.open(lock_file, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the lock


def session_cache(
    tmp_path_factory: pytest.TempPathFactory,
    key: str,
    build: Callable[..., object],
    *args: Any,
) -> Path:
    """The folder ``build(*args, folder)`` fills, built once per session under ``key``.

    Args:
        tmp_path_factory: pytest's session temporary-folder factory.
        key: names everything the folder depends on (letters, digits, ``_.=-``).
        build: fills the empty ``folder`` it is given as its last argument.
        *args: the arguments before ``folder``.

    Returns:
        The finished folder; treat it as read-only (copy it before changing anything).

    Raises:
        ValueError: ``key`` holds a character that is not allowed in it.
    """
    if not _KEY.fullmatch(key):
        raise ValueError(f"cache key {key!r} may hold only letters, digits and '_.=-'")
    root = shared_base(tmp_path_factory) / "shared-cache"
    root.mkdir(exist_ok=True)
    final = root / key
    if final.is_dir():
        return final
    with _exclusive(root / f"{key}.lock"):
        if final.is_dir():  # another worker built it while this one waited
            return final
        partial = root / f".{key}.{os.getpid()}.partial"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        build(*args, partial)
        os.rename(partial, final)
    return final


_RESULT_FILE = "result.pkl"


def _pickle_result(compute: Callable[..., object], *args: Any) -> None:
    *inputs, folder = args
    (folder / _RESULT_FILE).write_bytes(pickle.dumps(compute(*inputs)))


def session_result(
    tmp_path_factory: pytest.TempPathFactory,
    key: str,
    compute: Callable[..., Any],
    *args: Any,
) -> Any:
    """``compute(*args)``, computed once per session under ``key`` (:func:`session_cache`,
    pickled); every call returns a new object, so no caller changes what another reads."""
    folder = session_cache(tmp_path_factory, key, _pickle_result, compute, *args)
    return pickle.loads((folder / _RESULT_FILE).read_bytes())
