"""``make test``'s record of its wall time (tools/test_timing.py), which ``make bench`` reads."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from experiments.revision import code_revision
from tools.test_timing import record


def test_a_passing_run_records_the_seconds_since_its_start(tmp_path: Path) -> None:
    start, out = tmp_path / "start", tmp_path / "record.json"
    start.write_text(f"{time.time() - 12.5:.3f}\n")
    entry = record(start, out)
    assert 12.4 <= float(entry["seconds"]) <= 20.0  # type: ignore[arg-type]
    assert json.loads(out.read_text()) == entry
    assert entry["code_revision"] == code_revision()
    assert not start.exists()  # the next run writes its own


@pytest.mark.parametrize("content", [None, "not a time"])
def test_a_missing_or_unreadable_start_says_so_and_keeps_the_last_record(
    tmp_path: Path, content: str | None
) -> None:
    start, out = tmp_path / "start", tmp_path / "record.json"
    out.write_text('{"seconds": 1.0}\n')
    if content is not None:
        start.write_text(content)
    with pytest.raises(SystemExit, match="cannot read the start time"):
        record(start, out)
    assert json.loads(out.read_text()) == {"seconds": 1.0}
