"""Content digests of a trial's inputs, the part of its identity that file names cannot give.

A trial row is reused only when everything that decides its outcome is the same: the code
revision and plan rules (in the key as they are) and, digested here, the contents of the
training demos, the method's parameters and seed, the situation and the ground-truth demo. A
demo's digest covers its arrays and metadata but not the recording time (``created``) nor the
``.npz`` container's own timestamps, so recording the same demos twice gives the same digest.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

VOLATILE_METADATA = ("created",)
"""Demo metadata fields that differ between identical recordings (left out of the digest)."""

_CACHE: dict[tuple[str, int, int, int], str] = {}
_CACHE_LOCK = threading.Lock()


def canonical_json(value: Any) -> str:
    """``value`` as compact JSON with sorted keys (numpy values as Python ones)."""
    from experiments.results import json_safe

    return json.dumps(json_safe(value), sort_keys=True, separators=(",", ":"), default=repr)


def demo_digest(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a demo file's contents: every array (name, dtype, shape, bytes) and its
    metadata without :data:`VOLATILE_METADATA`. A file that cannot be read as an ``.npz``
    is digested as raw bytes (the fit will report it).

    Cached per (path, inode, size, modification time): a rewritten file is digested again.
    """
    p = Path(path).resolve()
    try:
        st = p.stat()
    except FileNotFoundError:
        return "missing"  # the fit reports it; the trial's row is redone once the file exists
    cache_key = (str(p), st.st_ino, st.st_size, st.st_mtime_ns)
    with _CACHE_LOCK:
        if cache_key in _CACHE:
            return _CACHE[cache_key]
    h = hashlib.sha256()
    try:
        with np.load(p, allow_pickle=False) as npz:
            for name in sorted(npz.files):
                a = np.asarray(npz[name])
                if name == "metadata" and a.dtype.kind == "U" and a.size == 1:
                    meta = json.loads(str(a.reshape(-1)[0]))
                    for k in VOLATILE_METADATA:
                        meta.pop(k, None)
                    h.update(f"metadata:{canonical_json(meta)}\n".encode())
                    continue
                h.update(f"{name}:{a.dtype.str}:{a.shape}\n".encode())
                h.update(np.ascontiguousarray(a).tobytes())
    except (OSError, ValueError):
        h = hashlib.sha256(b"raw:" + p.read_bytes())
    digest = h.hexdigest()
    with _CACHE_LOCK:
        _CACHE[cache_key] = digest
    return digest


def inputs_digest(
    demos: Sequence[str],
    fit: dict[str, Any],
    situation: dict[str, Any],
    ground_truth: str | None,
) -> str:
    """SHA-256 of a trial's inputs: its training demos' :func:`demo_digest`, the fit's
    settings (method, seed, parameters), the situation's content and the ground truth."""
    description = {
        "demos": [demo_digest(d) for d in demos],
        "fit": fit,
        "situation": situation,
        "ground_truth": None if ground_truth is None else demo_digest(ground_truth),
    }
    return hashlib.sha256(canonical_json(description).encode()).hexdigest()
