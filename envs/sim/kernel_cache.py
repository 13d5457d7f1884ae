"""Keeping cached numba kernels true to the kernels they call in other modules.

numba checks a cached kernel against the source file it is defined in, and nothing else
(numba's documentation, "Cache invalidation"); a kernel that calls a kernel of another module
has that callee's code compiled into its own cache, so an edit of the callee's module alone
would leave it running the old code. :func:`forget_when_changed` flushes such kernels' caches
when a module they call differs from the one they were cached with (they compile again on
their next call); ``envs.sim.ik_qp`` calls it for ``envs.sim.se3_kernels``.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from numba.core.registry import CPUDispatcher


def kernels_of(module: ModuleType) -> list[Any]:
    """The numba kernels defined in ``module`` (not those it imports)."""
    return [
        value
        for value in vars(module).values()
        if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module.__name__
    ]


def forget_when_changed(kernels: Sequence[Any], dependencies: Sequence[str], name: str) -> bool:
    """Flush the caches of ``kernels`` (numba dispatchers defined with ``cache=True``) unless
    the files ``dependencies`` are those their cache was made with, recorded in the cache folder
    as ``<name>.deps.sha256``. Returns whether the caches were flushed.

    Call it where the kernels are defined, before any of them runs. A cache folder that cannot
    be written is left alone (numba does not cache there either).
    """
    digest = hashlib.sha256()
    for path in dependencies:
        digest.update(Path(path).read_bytes())
    folders = {Path(kernel._cache.cache_path) for kernel in kernels}
    flushed = False
    for folder in folders:
        stamp = folder / f"{name}.deps.sha256"
        try:
            if stamp.is_file() and stamp.read_text() == digest.hexdigest():
                continue
            for kernel in kernels:
                if Path(kernel._cache.cache_path) == folder:
                    kernel._cache.flush()
            folder.mkdir(parents=True, exist_ok=True)
            partial = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
            partial.write_text(digest.hexdigest())
            os.replace(partial, stamp)
            flushed = True
        except OSError:
            continue
    return flushed
