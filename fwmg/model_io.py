"""Saving models as small files without pickle: ``.npz`` (arrays + a JSON header) or JSON.

A model's state is a mapping of named float/int arrays and a JSON-serialisable ``meta``
dict. In ``.npz`` files the meta is stored as a JSON string under the key ``__meta__``; in
``.json`` files arrays are nested lists (Python's ``repr`` of floats round-trips exactly).
Writes are atomic: a temporary file in the same directory, then ``os.replace``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fwmg.atomic_file import write_atomic, write_text_atomic
from fwmg.errors import ModelFileError
from fwmg.frames import Frame
from fwmg.trajectory import Demonstration

META_KEY = "__meta__"
SUFFIXES = (".npz", ".json")


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ModelFileError(f"model file {path} must end in one of {', '.join(SUFFIXES)}.")
    return suffix


def save_state(
    path: str | os.PathLike[str], arrays: Mapping[str, NDArray[Any]], meta: Mapping[str, Any]
) -> None:
    """Write ``arrays`` and ``meta`` to ``path`` (``.npz`` or ``.json``), atomically."""
    target = Path(path)
    suffix = _suffix(target)
    if META_KEY in arrays:
        raise ModelFileError(f"array name {META_KEY!r} is reserved for the header.")
    header = json.dumps(dict(meta))
    if suffix == ".npz":
        payload = {k: np.asarray(v) for k, v in arrays.items()}
        payload[META_KEY] = np.array(header)
        write_atomic(target, lambda fh: np.savez(fh, **payload))  # type: ignore[arg-type]
    else:
        document = {
            "meta": json.loads(header),
            "arrays": {k: np.asarray(v).tolist() for k, v in arrays.items()},
        }
        write_text_atomic(target, json.dumps(document))


def load_state(path: str | os.PathLike[str]) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """Read what :func:`save_state` wrote: ``(arrays, meta)``. Never unpickles."""
    source = Path(path)
    suffix = _suffix(source)
    if not source.is_file():
        raise ModelFileError(f"model file {source} does not exist.")
    try:
        if suffix == ".npz":
            with np.load(source, allow_pickle=False) as data:
                arrays = {k: np.asarray(data[k]) for k in data.files if k != META_KEY}
                meta = json.loads(str(data[META_KEY]))
        else:
            with open(source) as fh:
                document = json.load(fh)
            meta = document["meta"]
            arrays = {k: np.asarray(v) for k, v in document["arrays"].items()}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ModelFileError(f"model file {source} is corrupt or not a fwmg model: {exc}") from None
    return arrays, meta


def demonstration_state(
    demo: Demonstration, prefix: str
) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """Arrays and meta of one demonstration, array names starting with ``prefix``."""
    arrays: dict[str, NDArray[Any]] = {
        f"{prefix}positions": demo.positions,
        f"{prefix}frames": np.stack([f.as_matrix() for f in demo.frames]),
    }
    for name in ("orientations", "gripper", "time"):
        value = getattr(demo, name)
        if value is not None:
            arrays[f"{prefix}{name}"] = value
    meta = json.loads(json.dumps(demo.metadata, default=str))
    return arrays, meta


def demonstration_from_state(
    arrays: Mapping[str, NDArray[Any]], prefix: str, metadata: Mapping[str, Any]
) -> Demonstration:
    """Inverse of :func:`demonstration_state`."""
    try:
        return Demonstration(
            positions=arrays[f"{prefix}positions"],
            frames=[Frame.from_matrix(T) for T in arrays[f"{prefix}frames"]],
            orientations=arrays.get(f"{prefix}orientations"),
            gripper=arrays.get(f"{prefix}gripper"),
            time=arrays.get(f"{prefix}time"),
            metadata=dict(metadata),
        )
    except KeyError as exc:
        raise ModelFileError(f"model file lacks the array {exc} of a demonstration.") from None


def load_model_state(
    path: str | os.PathLike[str], kind: str, version: int
) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """:func:`load_state` of a model file whose header names ``kind`` and ``version``.

    Raises:
        ModelFileError: missing, corrupt, or another kind or version of model file.
    """
    arrays, meta = load_state(path)
    if meta.get("kind") != kind or meta.get("version") != version:
        raise ModelFileError(
            f"{path} is not a {kind} file of version {version} "
            f"(kind={meta.get('kind')!r}, version={meta.get('version')!r})."
        )
    return arrays, meta
