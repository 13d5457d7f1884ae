"""Demonstration files: one ``.npz`` per demo (no pickles), plus an ``index.json`` per dataset.

A file holds what the robot did, sampled at the control rate (T samples):

=====================  ==========  ===================================================
key                    shape       meaning
=====================  ==========  ===================================================
``schema_version``     ()          integer, :data:`SCHEMA_VERSION`
``time``               (T,)        seconds from the start, non-decreasing
``tcp_positions``      (T, 3)      TCP position, world frame (right arm base), metres
``tcp_orientations``   (T, 4)      TCP orientation, unit quaternion ``wxyz``
``gripper_command``    (T,)        0 open, 1 closed
``gripper_width``      (T,)        measured finger opening, metres
``joint_positions``    (T, 7)      right arm joint angles, radians
``object_poses``       (T, 7)      carried object: position (3) + ``wxyz`` quaternion (4)
``frames``             (3, 4, 4)   homogeneous transforms: start TCP pose, source
                                   container (frame 1), target container (frame 2);
                                   (4, 4, 4) with the obstacle (frame 3) of a task with one
``metadata``           (1,)        a JSON object as a unicode string array
=====================  ==========  ===================================================

Metadata must hold ``task`` and ``source`` (``"scripted"`` or ``"teleop"``); recorders add
``situation`` (dict), ``seed``, ``created`` and anything else JSON-serialisable.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fwmg.atomic_file import write_atomic, write_text_atomic
from fwmg.errors import DemoFileError, FwmgError
from fwmg.frames import Frame
from fwmg.trajectory import Demonstration

SCHEMA_VERSION = 1
"""Version of the ``.npz`` layout written by :func:`save_demo`; :func:`load_demo` accepts only it."""

INDEX_FILE = "index.json"
"""Name of a dataset directory's index, listing its demo files in order."""

DEMO_SOURCES = ("scripted", "teleop")
"""Valid values of ``metadata["source"]``."""

FRAME_NAMES = ("start", "source", "target")
"""The three frames of a demo file, in order: start TCP pose, frame 1, frame 2."""
OBSTACLE_FRAME_NAMES = (*FRAME_NAMES, "obstacle")
"""The frames of a demo of a task with an obstacle: the three, then frame 3, the obstacle."""


def _frame_names(n: int) -> tuple[str, ...]:
    """The frame names of a demo with ``n`` frames (3, or 4 with an obstacle)."""
    return OBSTACLE_FRAME_NAMES if n == len(OBSTACLE_FRAME_NAMES) else FRAME_NAMES


REQUIRED_METADATA = ("task", "source")

QUATERNION_NORM_TOLERANCE = 1e-6
"""Largest allowed ``| |q| - 1 |`` of a stored quaternion."""

# name -> trailing shape (per sample); every array has T samples first.
_ARRAY_SHAPES: dict[str, tuple[int, ...]] = {
    "time": (),
    "tcp_positions": (3,),
    "tcp_orientations": (4,),
    "gripper_command": (),
    "gripper_width": (),
    "joint_positions": (7,),
    "object_poses": (7,),
}
ARRAY_KEYS = tuple(_ARRAY_SHAPES)
"""The per-sample arrays of a demo file (all with the same length T)."""

FILE_KEYS = ("schema_version", *ARRAY_KEYS, "frames", "metadata")
"""Every key a demo file must contain."""


def _check_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DemoFileError(f"{name} is not a numeric array ({exc}).") from None
    trailing = _ARRAY_SHAPES[name]
    if arr.ndim != 1 + len(trailing) or arr.shape[1:] != trailing:
        expected = "(T" + "".join(f", {n}" for n in trailing) + ")"
        raise DemoFileError(f"{name} must have shape {expected}, got {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr).reshape(arr.shape[0], -1).all(axis=1)))
        raise DemoFileError(
            f"{name} contains NaN or inf in {bad} of {arr.shape[0]} samples; all values must be finite."
        )
    return arr


def _check_unit_quaternions(name: str, q: NDArray[np.float64]) -> None:
    err = np.abs(np.linalg.norm(q, axis=-1) - 1.0)
    if q.size and float(err.max()) > QUATERNION_NORM_TOLERANCE:
        i = int(err.argmax())
        raise DemoFileError(
            f"{name} must be unit quaternions (wxyz); sample {i} has norm {1.0 + err[i]:.6g}."
        )


@dataclass(frozen=True, eq=False)
class DemoRecord:
    """One recorded demonstration, as stored in a demo file (module docstring for the layout).

    Attributes:
        time: (T,) seconds, non-decreasing.
        tcp_positions: (T, 3) TCP positions, world frame, metres.
        tcp_orientations: (T, 4) TCP orientations, unit ``wxyz`` quaternions.
        gripper_command: (T,) gripper command, 0 open and 1 closed.
        gripper_width: (T,) measured finger opening, metres.
        joint_positions: (T, 7) right arm joint angles, radians.
        object_poses: (T, 7) carried object position + ``wxyz`` quaternion.
        frames: ``[start, source, target]``: the TCP pose at ``t = 0``, frame 1 (source
            container) and frame 2 (target container); ``obstacle`` (frame 3) appended in a
            task with an obstacle.
        metadata: JSON-serialisable dict with at least ``task`` and ``source``
            (``"scripted"`` or ``"teleop"``).

    Raises:
        DemoFileError: if any array has the wrong shape, is not finite, the lengths differ,
            time decreases, a quaternion is not unit, the frames are not three ``Frame``s,
            or the metadata is incomplete or not JSON-serialisable.
    """

    time: NDArray[np.float64]
    tcp_positions: NDArray[np.float64]
    tcp_orientations: NDArray[np.float64]
    gripper_command: NDArray[np.float64]
    gripper_width: NDArray[np.float64]
    joint_positions: NDArray[np.float64]
    object_poses: NDArray[np.float64]
    frames: list[Frame]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = {name: _check_array(name, getattr(self, name)) for name in ARRAY_KEYS}
        lengths = {name: a.shape[0] for name, a in arrays.items()}
        if len(set(lengths.values())) > 1:
            listing = ", ".join(f"{k}={v}" for k, v in lengths.items())
            raise DemoFileError(f"arrays must all have the same length T, got {listing}.")
        n = lengths["time"]
        if n < 2:
            raise DemoFileError(f"a demo needs at least 2 samples, got {n}.")
        if np.any(np.diff(arrays["time"]) < 0):
            raise DemoFileError("time must be non-decreasing.")
        gripper = arrays["gripper_command"]
        if np.any((gripper < 0) | (gripper > 1)):
            raise DemoFileError("gripper_command must lie in [0, 1] (0 open, 1 closed).")
        _check_unit_quaternions("tcp_orientations", arrays["tcp_orientations"])
        _check_unit_quaternions("object_poses[:, 3:]", arrays["object_poses"][:, 3:])
        frames = list(self.frames)
        names = _frame_names(len(frames))
        if len(frames) != len(names) or not all(isinstance(f, Frame) for f in frames):
            raise DemoFileError(
                f"frames must be {len(FRAME_NAMES)} fwmg.Frame objects {list(FRAME_NAMES)} "
                f"(or {len(OBSTACLE_FRAME_NAMES)}, {list(OBSTACLE_FRAME_NAMES)}), "
                f"got {[type(f).__name__ for f in frames]}."
            )
        metadata = dict(self.metadata)
        missing = [k for k in REQUIRED_METADATA if k not in metadata]
        if missing:
            raise DemoFileError(
                f"metadata lacks required keys {missing}; it needs {list(REQUIRED_METADATA)}."
            )
        if metadata["source"] not in DEMO_SOURCES:
            raise DemoFileError(
                f"metadata source is {metadata['source']!r}; valid sources are {list(DEMO_SOURCES)}."
            )
        try:
            json.dumps(metadata, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise DemoFileError(f"metadata must be JSON-serialisable ({exc}).") from None
        for name, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "frames", frames)
        object.__setattr__(self, "metadata", metadata)

    def __len__(self) -> int:
        return int(self.time.shape[0])

    @property
    def start_frame(self) -> Frame:
        return self.frames[0]

    @property
    def source_frame(self) -> Frame:
        """Frame 1: the source container."""
        return self.frames[1]

    @property
    def target_frame(self) -> Frame:
        """Frame 2: the target container."""
        return self.frames[2]

    def to_demonstration(self) -> Demonstration:
        """This record as a ``fwmg.Demonstration`` with frames ``[start, source, target]``.

        Positions and orientations are the TCP's; gripper is the command; metadata is copied.
        Splitting it with ``fwmg.split_at_gripper_events(demo, ((0, 1), (1, 2)))`` gives the
        reach-and-grasp segment (start, source) and the transport-and-place segment
        (source, target).
        """
        return Demonstration(
            positions=self.tcp_positions,
            frames=list(self.frames),
            orientations=self.tcp_orientations,
            gripper=self.gripper_command,
            time=self.time,
            metadata=dict(self.metadata),
        )

    def arrays_equal(self, other: DemoRecord) -> bool:
        """True if every array and frame of ``other`` is bit-identical to this record's."""
        same = all(np.array_equal(getattr(self, k), getattr(other, k)) for k in ARRAY_KEYS)
        return same and all(
            np.array_equal(a.as_matrix(), b.as_matrix())
            for a, b in zip(self.frames, other.frames, strict=True)
        )


def save_demo(path: str | os.PathLike[str], record: DemoRecord) -> Path:
    """Write ``record`` to ``path`` (``.npz``, no pickles) atomically; return the path.

    The file appears complete or not at all: it is written to a temp file in the same
    directory and renamed over ``path``.
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise DemoFileError(f"{path}: a demo file name must end in .npz.")
    payload: dict[str, Any] = {
        "schema_version": np.array(SCHEMA_VERSION, dtype=np.int64),
        **{k: np.asarray(getattr(record, k)) for k in ARRAY_KEYS},
        "frames": np.stack([f.as_matrix() for f in record.frames]),
        "metadata": np.array([json.dumps(record.metadata, sort_keys=True)]),
    }
    write_atomic(path, lambda f: np.savez(f, **payload))
    return path


def _read_npz(path: Path) -> dict[str, NDArray[Any]]:
    if not path.is_file():
        raise DemoFileError(f"{path}: no such demo file.")
    with path.open("rb") as f:
        magic = f.read(4)
    if magic != b"PK\x03\x04":
        raise DemoFileError(f"{path}: not an .npz archive (it does not start with a zip header).")
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in FILE_KEYS if k not in npz.files]
            if missing:
                raise DemoFileError(
                    f"{path}: missing keys {missing}; a demo file has {list(FILE_KEYS)}."
                )
            return {k: npz[k] for k in FILE_KEYS}
    except DemoFileError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
        raise DemoFileError(f"{path}: truncated or corrupt .npz archive ({exc}).") from None


def _decode_metadata(raw: NDArray[Any]) -> dict[str, Any]:
    if raw.shape != (1,) or raw.dtype.kind != "U":
        raise DemoFileError(
            f"metadata must be a (1,) unicode array holding JSON, got {raw.dtype}{raw.shape}."
        )
    try:
        metadata = json.loads(str(raw[0]))
    except json.JSONDecodeError as exc:
        raise DemoFileError(f"metadata is not valid JSON ({exc}).") from None
    if not isinstance(metadata, dict):
        raise DemoFileError(f"metadata must be a JSON object, got {type(metadata).__name__}.")
    return metadata


def _decode_frames(raw: NDArray[Any]) -> list[Frame]:
    names = _frame_names(raw.shape[0] if raw.ndim else 0)
    if raw.shape != (len(names), 4, 4):
        raise DemoFileError(
            f"frames must have shape ({len(names)}, 4, 4) for {list(names)}, got {raw.shape}."
        )
    frames = []
    for name, T in zip(names, np.asarray(raw, dtype=np.float64), strict=True):
        if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
            raise DemoFileError(f"frame {name!r} is not a homogeneous transform (last row {T[3]}).")
        try:
            frames.append(Frame.from_matrix(T))
        except FwmgError as exc:
            raise DemoFileError(f"frame {name!r} is invalid: {exc}") from None
    return frames


def load_demo(path: str | os.PathLike[str]) -> DemoRecord:
    """Read and validate a demo file written by :func:`save_demo`.

    Raises:
        DemoFileError: naming the file and the problem: not an npz, truncated, wrong schema
            version, missing keys, NaN, mismatched lengths, bad frames or metadata.
    """
    path = Path(path)
    raw = _read_npz(path)
    try:
        version = raw["schema_version"]
        if version.shape != () or version.dtype.kind not in "iu":
            raise DemoFileError(
                f"schema_version must be an integer scalar, got {version.dtype}{version.shape}."
            )
        if int(version) != SCHEMA_VERSION:
            raise DemoFileError(
                f"schema version {int(version)} is not supported; this fwmg reads version {SCHEMA_VERSION}."
            )
        return DemoRecord(
            **{k: raw[k] for k in ARRAY_KEYS},
            frames=_decode_frames(raw["frames"]),
            metadata=_decode_metadata(raw["metadata"]),
        )
    except DemoFileError as exc:
        raise DemoFileError(f"{path}: {exc}") from None


def write_index(
    directory: str | os.PathLike[str], entries: Sequence[Mapping[str, Any]], **info: Any
) -> Path:
    """Write ``directory/index.json`` atomically.

    Args:
        directory: the dataset directory.
        entries: one mapping per demo, in order, each with at least ``file`` (a name
            relative to ``directory``).
        **info: dataset-level fields (task, set, seed, ...).
    """
    for i, entry in enumerate(entries):
        if "file" not in entry:
            raise DemoFileError(f"index entry {i} lacks 'file'; every entry names its demo file.")
    index = {"schema_version": SCHEMA_VERSION, **info, "demos": [dict(e) for e in entries]}
    text = json.dumps(index, indent=2, sort_keys=True) + "\n"
    path = Path(directory) / INDEX_FILE
    write_text_atomic(path, text)
    return path


def read_index(directory: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and check ``directory/index.json``; entries' ``file`` names are relative."""
    path = Path(directory) / INDEX_FILE
    if not path.is_file():
        raise DemoFileError(f"{path}: no dataset index; record one with `fwmg record`.")
    try:
        index = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DemoFileError(f"{path}: not valid JSON ({exc}).") from None
    if not isinstance(index, dict) or not isinstance(index.get("demos"), list):
        raise DemoFileError(f"{path}: an index is a JSON object with a 'demos' list.")
    for i, entry in enumerate(index["demos"]):
        if not isinstance(entry, dict) or not isinstance(entry.get("file"), str):
            raise DemoFileError(f"{path}: demos[{i}] must be an object with a 'file' name.")
    return index


def load_demos(directory: str | os.PathLike[str]) -> list[DemoRecord]:
    """Load every demo listed in ``directory/index.json``, in index order, validating each."""
    directory = Path(directory)
    return [load_demo(directory / entry["file"]) for entry in read_index(directory)["demos"]]
