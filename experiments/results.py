"""The results store: one JSON object per line (JSONL), appended as each row finishes.

Writers only append rows; tables and figures read the files back. A row is flushed and
fsynced as soon as it is written, under an exclusive ``flock`` of the file, so concurrent
writers never interleave lines and a crash loses at most the rows in flight. A write that fails
half-way (disk full) is cut back to the last complete row. Rows are identified by a key (for
trials: task, method, situation set, situation index, seed, plan variant, code revision and the
digest of the trial's inputs: training demo contents, method parameters and the situation's
content), which is how a rerun skips exactly the work already done.

A line that is not a valid row (a torn last line after a crash, or a corrupted one) is never
deleted: :meth:`ResultsStore.repair` moves it to ``<name>.corrupt`` (one JSON object per line:
file, line number, reason, and the line's ``text``, byte for byte: bytes that are not UTF-8
come back with ``text.encode("utf-8", "surrogateescape")``), warns
(:class:`CorruptRowWarning`) and the trial it held is rerun. One run at a time writes a store:
:meth:`ResultsStore.lock` refuses a second one (:class:`ResultsLockedError`).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import math
import os
import warnings
from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from experiments.errors import UsageError
from fwmg.atomic_file import write_atomic, write_text_atomic

Row = dict[str, Any]

TRIAL_KEY_FIELDS = ("task", "method", "situation_set", "situation", "seed")
"""Fields that identify a trial row (with ``variant``, ``code_revision`` and ``inputs_sha256``,
"" when absent)."""

TIMING_FIELDS = frozenset(
    {"wall_time_s", "fit_time_s", "trial_wall_time_s", "build_time_s", "worker", "traceback"}
)
"""Fields that vary between otherwise identical runs (timings, which process ran it)."""


class CorruptRowWarning(UserWarning):
    """A line of a results file is not a valid row; it was kept aside and its trial is rerun."""


class ResultsLockedError(UsageError):
    """Another process is writing the same results file."""


class CorruptLine(NamedTuple):
    """A line of a results file that is not a valid row."""

    number: int
    """1-based line number in the file."""
    text: str
    """The line as it was (without its newline)."""
    reason: str
    """Why it is not a row."""


def trial_key(row: Row) -> tuple[Any, ...]:
    """The identity of a trial row: (task, method, situation_set, situation, seed, variant,
    code_revision, inputs_sha256)."""
    return (
        *(row[f] for f in TRIAL_KEY_FIELDS),
        row.get("variant", ""),
        row.get("code_revision", ""),
        row.get("inputs_sha256", ""),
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
        self._lock_depth = 0

    @property
    def corrupt_path(self) -> Path:
        """Where lines that are not valid rows are kept (``<name>.corrupt``)."""
        return self.path.with_name(self.path.name + ".corrupt")

    @property
    def lock_path(self) -> Path:
        return self.path.with_name(f".{self.path.name}.lock")

    def _parse(self, data: bytes | None = None) -> tuple[list[Row], list[CorruptLine], bool]:
        """(rows, corrupt complete lines, whether the last line is torn) of ``data`` (default:
        the file's bytes)."""
        if data is None:
            if not self.path.exists():
                return [], [], False
            data = self.path.read_bytes()
        rows: list[Row] = []
        bad: list[CorruptLine] = []
        *lines, tail = data.split(b"\n")
        for number, raw in enumerate(lines, start=1):
            if not raw.strip():
                continue
            try:
                row = json.loads(raw)
                if not isinstance(row, dict):
                    raise ValueError("not a JSON object")
                if self.key is not None:
                    self.key(row)
            except (ValueError, KeyError, TypeError) as exc:
                reason = f"missing field {exc}" if isinstance(exc, KeyError) else str(exc)
                bad.append(CorruptLine(number, _lossless_text(raw), reason[:200]))
                continue
            rows.append(row)
        return rows, bad, bool(tail)

    def _unique(self, rows: list[Row]) -> list[Row]:
        if self.key is None:
            return rows
        out: list[Row] = []
        seen: set[Hashable] = set()
        for row in rows:
            k = self.key(row)
            if k not in seen:
                seen.add(k)
                out.append(row)
        return out

    def read(self) -> list[Row]:
        """Every complete row, in file order, duplicates (same key) after the first dropped.

        Lines that are not valid rows are skipped with a :class:`CorruptRowWarning` naming
        their line numbers (a torn last line, a write in flight, silently).
        """
        rows, bad, _ = self._parse()
        for line in bad:
            warnings.warn(
                f"{self.path} line {line.number} is not a valid row ({line.reason}); skipped.",
                CorruptRowWarning,
                stacklevel=2,
            )
        return self._unique(rows)

    def done_keys(self) -> set[Hashable]:
        """Keys of the rows already stored."""
        key = self.key or trial_key
        return {key(r) for r in self.read()}

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the store for one run; a second run on the same file is refused.

        Re-entrant for this store object (a command takes it before any work, the runner
        again); the lock file is removed when the outermost hold ends.

        Raises:
            ResultsLockedError: another run (another process, or another store object on the
                same file) holds the lock.
        """
        if self._lock_depth:
            self._lock_depth += 1
            try:
                yield
            finally:
                self._lock_depth -= 1
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = self._acquire_lock_file()
        self._lock_depth = 1
        try:
            yield
        finally:
            self._lock_depth = 0
            with contextlib.suppress(FileNotFoundError):
                self.lock_path.unlink()  # still holding it: a waiter re-checks the inode
            os.close(fd)  # closing releases the flock

    def _acquire_lock_file(self) -> int:
        """The lock file opened and flocked, with this pid written in it."""
        while True:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "?"
                os.close(fd)
                raise ResultsLockedError(
                    f"{self.path} is being written by another fwmg run (pid {holder}); wait "
                    "for it to finish (then rerun this command to add what is missing) or "
                    "give another --out."
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.lock_path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
                return fd
            os.close(fd)  # its holder removed it as we opened it: lock the new one

    def repair(self) -> list[CorruptLine]:
        """Move the lines that are not valid rows (and a torn last line) to
        :attr:`corrupt_path`, with their line numbers, and drop them from the file.

        Nothing is deleted: the lines are appended (and fsynced) to the side file before the
        results file is rewritten atomically without them. Each one gets a
        :class:`CorruptRowWarning`; the trials they held are no longer done, so a run redoes them.

        Returns:
            The lines moved aside.
        """
        if not self.path.exists():
            return []
        with self._exclusive() as fd:
            data = _read_all(fd)
            _, bad, torn = self._parse(data)
            if torn:
                last = data.rfind(b"\n") + 1
                tail = _lossless_text(data[last:])
                bad.append(
                    CorruptLine(data.count(b"\n") + 1, tail, "torn line (interrupted write)")
                )
            if not bad:
                return []
            self._keep_aside(bad)
            lines = data.split(b"\n")
            dropped = {c.number for c in bad}
            kept = [ln for i, ln in enumerate(lines, start=1) if i not in dropped and ln.strip()]
            write_atomic(self.path, lambda f: f.write(b"".join(ln + b"\n" for ln in kept)))
        for line in bad:
            warnings.warn(
                f"{self.path} line {line.number} is not a valid row ({line.reason}); kept it "
                f"aside in {self.corrupt_path}; its trial will be rerun.",
                CorruptRowWarning,
                stacklevel=2,
            )
        return bad

    def _keep_aside(self, lines: Sequence[CorruptLine]) -> None:
        text = "".join(
            json.dumps(
                {"file": str(self.path), "line": c.number, "reason": c.reason, "text": c.text}
            )
            + "\n"
            for c in lines
        )
        with self.corrupt_path.open("a", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())

    @contextlib.contextmanager
    def _exclusive(self) -> Iterator[int]:
        """The results file opened for appending, under an exclusive ``flock``."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o666)
            fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # repaired (replaced) while we waited: lock the new file
        try:
            yield fd
        finally:
            os.close(fd)

    def append(self, row: Row) -> None:
        """Append one row and make it durable (flush + fsync) before returning."""
        self.append_many([row])

    def append_many(self, rows: Sequence[Row]) -> None:
        """Append rows, durable before returning.

        A torn last line left by a crash is first moved aside (:meth:`repair`). If the write
        fails half-way (e.g. the disk is full), the file is cut back to its previous end and
        the error raised: the rows already there stay intact. An interrupt (Ctrl-C) after the
        rows are written whole, during the fsync, keeps them: they are complete lines.
        """
        text = "".join(
            json.dumps(json_safe(r), sort_keys=True, allow_nan=False) + "\n" for r in rows
        )
        if self.path.exists() and self._has_torn_tail():
            self.repair()
        with self._exclusive() as fd:
            size = os.fstat(fd).st_size
            written = False
            try:
                _write_all(fd, text.encode("utf-8"))
                written = True
                os.fsync(fd)
            except BaseException as exc:
                if not written or isinstance(exc, OSError):
                    with contextlib.suppress(OSError):
                        os.ftruncate(fd, size)
                raise

    def _has_torn_tail(self) -> bool:
        with self.path.open("rb") as fh:
            fh.seek(0, os.SEEK_END)
            if fh.tell() == 0:
                return False
            fh.seek(-1, os.SEEK_END)
            return fh.read(1) != b"\n"


def _lossless_text(raw: bytes) -> str:
    """``raw`` as text that gives back exactly these bytes: bytes that are not UTF-8 become
    lone surrogates (JSON ``\\udcXX``), ``text.encode("utf-8", "surrogateescape")`` undoes it."""
    return raw.decode("utf-8", "surrogateescape")


def _read_all(fd: int) -> bytes:
    chunks = []
    offset = 0
    while chunk := os.pread(fd, 1 << 20, offset):
        chunks.append(chunk)
        offset += len(chunk)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        if n <= 0:
            raise OSError(errno.EIO, "write made no progress")
        view = view[n:]


def save_npz_atomic(path: str | os.PathLike[str], arrays: dict[str, Any]) -> Path:
    """Save ``arrays`` with ``numpy.savez`` atomically (:func:`fwmg.atomic_file.write_atomic`)."""
    return write_atomic(path, lambda f: np.savez(f, **arrays))


def write_json_atomic(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    return write_text_atomic(path, json.dumps(json_safe(obj), indent=2, sort_keys=True) + "\n")
