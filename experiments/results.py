"""The results store: one JSON object per line (JSONL), appended as each row finishes.

Writers only append rows; tables and figures read the files back. A row is flushed and
fsynced as soon as it is written, so a crash loses at most the rows in flight; a torn last
line (a crash mid-write) is ignored when reading and cut off before the next append. Rows are
identified by a key (for trials: task, method, situation set, situation index, seed, plan
variant and code revision), which is how a rerun skips the work already done.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Hashable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fwmg.atomic_file import write_atomic, write_text_atomic

Row = dict[str, Any]

TRIAL_KEY_FIELDS = ("task", "method", "situation_set", "situation", "seed")
"""Fields that identify a trial row (with ``variant`` and ``code_revision``, "" when absent)."""

TIMING_FIELDS = frozenset(
    {"wall_time_s", "fit_time_s", "trial_wall_time_s", "build_time_s", "worker", "traceback"}
)
"""Fields that vary between otherwise identical runs (timings, which process ran it)."""


def trial_key(row: Row) -> tuple[Any, ...]:
    """The identity of a trial row: (task, method, situation_set, situation, seed, variant,
    code_revision)."""
    return (
        *(row[f] for f in TRIAL_KEY_FIELDS),
        row.get("variant", ""),
        row.get("code_revision", ""),
    )


def sort_rows(rows: Iterable[Row], key: Callable[[Row], Any] = trial_key) -> list[Row]:
    """Rows in a deterministic order (independent of completion order)."""
    return sorted(rows, key=key)


def without_timing(row: Row) -> Row:
    """``row`` without the fields that legitimately differ between identical runs."""
    return {k: v for k, v in row.items() if k not in TIMING_FIELDS}


def json_safe(value: Any) -> Any:
    """``value`` with numpy scalars/arrays as Python types and non-finite floats as None."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


class ResultsStore:
    """An append-only JSONL file of rows.

    Args:
        path: the ``.jsonl`` file; its folder is created on the first append.
        key: function giving a row's identity; the first row with a given key wins. None
            keeps every row.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        key: Callable[[Row], Hashable] | None = trial_key,
    ):
        self.path = Path(path)
        self.key = key

    def read(self) -> list[Row]:
        """Every complete row, in file order, duplicates (same key) after the first dropped."""
        if not self.path.exists():
            return []
        rows: list[Row] = []
        seen: set[Hashable] = set()
        with self.path.open("r", encoding="utf-8") as fh:
            for line in fh:
                if not line.endswith("\n"):
                    break  # torn last line: the write was interrupted
                line = line.strip()
                if not line:
                    continue
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a torn line followed by later appends from an older version
                if self.key is None:
                    rows.append(row)
                    continue
                k = self.key(row)
                if k not in seen:
                    seen.add(k)
                    rows.append(row)
        return rows

    def done_keys(self) -> set[Hashable]:
        """Keys of the rows already stored."""
        key = self.key or trial_key
        return {key(r) for r in self.read()}

    def _cut_torn_tail(self) -> None:
        if not self.path.exists():
            return
        with self.path.open("rb+") as fh:
            data = fh.read()
            if data and not data.endswith(b"\n"):
                fh.truncate(data.rfind(b"\n") + 1)

    def append(self, row: Row) -> None:
        """Append one row and make it durable (flush + fsync) before returning."""
        self.append_many([row])

    def append_many(self, rows: Sequence[Row]) -> None:
        """Append rows, durable before returning."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._cut_torn_tail()
        text = "".join(
            json.dumps(json_safe(r), sort_keys=True, allow_nan=False) + "\n" for r in rows
        )
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())


def save_npz_atomic(path: str | os.PathLike[str], arrays: dict[str, Any]) -> Path:
    """Save ``arrays`` with ``numpy.savez`` atomically (:func:`fwmg.atomic_file.write_atomic`)."""
    return write_atomic(path, lambda f: np.savez(f, **arrays))


def write_json_atomic(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    return write_text_atomic(path, json.dumps(json_safe(obj), indent=2, sort_keys=True) + "\n")
