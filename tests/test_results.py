"""The JSONL results store and the Wilson interval."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from experiments.results import (
    ResultsStore,
    json_safe,
    sort_rows,
    trial_key,
    without_timing,
    write_json_atomic,
)
from experiments.stats import wilson_interval


def row(i: int, method: str = "fwmg", **extra: object) -> dict[str, object]:
    base = {"task": "t", "method": method, "situation_set": "random20", "situation": i, "seed": 0}
    return {**base, "success": i % 2 == 0, "reason": None, "dtw": 0.1 * i, **extra}


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [  # Newcombe (1998), Stat. Med. 17:857, Table I, method 3 (Wilson score, no correction)
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_matches_published_values(k: int, n: int, low: float, high: float) -> None:
    ci = wilson_interval(k, n)
    assert ci.rate == pytest.approx(k / n)
    assert ci.low == pytest.approx(low, abs=6e-5)
    assert ci.high == pytest.approx(high, abs=6e-5)


def test_wilson_symmetry_and_narrowing() -> None:
    a, b = wilson_interval(3, 20), wilson_interval(17, 20)
    assert a.low == pytest.approx(1 - b.high) and a.high == pytest.approx(1 - b.low)
    assert wilson_interval(20, 20).high == 1.0 and wilson_interval(0, 20).low == 0.0
    w20 = wilson_interval(14, 20)
    w200 = wilson_interval(140, 200)
    assert (w200.high - w200.low) < 0.5 * (w20.high - w20.low)


@pytest.mark.parametrize(("k", "n"), [(0, 0), (-1, 5), (6, 5)])
def test_wilson_rejects_bad_counts(k: int, n: int) -> None:
    with pytest.raises(ValueError):
        wilson_interval(k, n)


def test_append_read_roundtrip_and_durable_lines(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "sub" / "r.jsonl")
    assert store.read() == []
    store.append(row(0))
    store.append_many([row(1), row(2)])
    assert [r["situation"] for r in store.read()] == [0, 1, 2]
    assert store.done_keys() == {("t", "fwmg", "random20", i, 0, "", "", "") for i in range(3)}
    for line in store.path.read_text().splitlines():
        json.loads(line)


def test_torn_last_line_ignored_then_cut_before_append(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "r.jsonl")
    store.append(row(0))
    with store.path.open("a") as fh:
        fh.write('{"task": "t", "meth')
    assert len(store.read()) == 1
    store.append(row(1))
    assert [r["situation"] for r in store.read()] == [0, 1]
    assert store.path.read_text().count("\n") == 2


def test_duplicate_keys_keep_the_first(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "r.jsonl")
    store.append(row(0, dtw=1.0))
    store.append(row(0, dtw=2.0))
    assert [r["dtw"] for r in store.read()] == [1.0]
    assert len(ResultsStore(store.path, key=None).read()) == 2


def test_json_safe_converts_numpy_and_nonfinite() -> None:
    out = json_safe(
        {"a": np.float64(1.5), "b": np.arange(3), "c": float("nan"), "d": (np.int64(2),)}
    )
    assert out == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": [2]}
    json.dumps(out, allow_nan=False)


def test_sort_and_strip_timing() -> None:
    rows = [row(2, wall_time_s=1.0), row(0, method="tpgmm"), row(1)]
    assert [trial_key(r) for r in sort_rows(rows)] == sorted(trial_key(r) for r in rows)
    assert "wall_time_s" not in without_timing(rows[0])


def test_atomic_json_leaves_no_temp_files(tmp_path: Path) -> None:
    write_json_atomic(tmp_path / "x.json", {"v": np.float32(0.5), "n": math.inf})
    assert json.loads((tmp_path / "x.json").read_text()) == {"n": None, "v": 0.5}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


@pytest.mark.parametrize(("error", "kept"), [(KeyboardInterrupt, 2), (OSError, 1)])
def test_an_interrupt_during_the_fsync_keeps_the_whole_row_an_io_error_cuts_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, error: type[BaseException], kept: int
) -> None:
    """Ctrl-C after a row is written whole (during its fsync) keeps it; a failing fsync (the
    disk) cuts the file back to its previous end."""
    import experiments.results as results

    store = results.ResultsStore(tmp_path / "trials.jsonl")
    store.append({"a": 1})

    def fsync(fd: int) -> None:
        raise error()

    monkeypatch.setattr(results.os, "fsync", fsync)
    with pytest.raises(error):
        store.append({"a": 2})
    monkeypatch.undo()
    lines = store.path.read_text().splitlines()
    assert [json.loads(line)["a"] for line in lines] == [1, 2][:kept]
