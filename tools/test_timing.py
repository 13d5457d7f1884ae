"""The wall time of the last ``make test`` that passed in this checkout, for ``make bench``.

``make test`` writes its start time into :data:`START` as its first step and, once every step
has passed, calls this module, which writes :data:`RECORD` (``make bench`` reads it): the seconds since the start (the
venv's install apart, which is the target's prerequisite) and the code revision they measured.
A failed run stops before this step and leaves the previous record.

Usage: ``python -m tools.test_timing`` (from the repository's root).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from fwmg.atomic_file import write_text_atomic

START = Path(".make_test.start")
"""The start time (seconds since the epoch) that ``make test`` writes first."""

RECORD = Path(".make_test.json")
"""The last passing run: ``{"seconds": ..., "code_revision": ..., "finished": ...}``."""


def record(start: Path = START, out: Path = RECORD) -> dict[str, object]:
    """Write and return the record of a run that started at the time in ``start``."""
    from experiments.revision import code_revision

    try:
        started = float(start.read_text().strip())
    except (OSError, ValueError) as exc:
        raise SystemExit(
            f"tools.test_timing: cannot read the start time in {start}: {exc}"
        ) from None
    now = time.time()
    entry: dict[str, object] = {
        "seconds": round(now - started, 1),
        "code_revision": code_revision(),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(now)),
    }
    write_text_atomic(out, json.dumps(entry, indent=2, sort_keys=True) + "\n")
    start.unlink(missing_ok=True)
    return entry


if __name__ == "__main__":
    print(f"make test took {record()['seconds']} s", file=sys.stderr)
