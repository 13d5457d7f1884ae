"""``fwmg paper``: the report rebuilt from files alone, and the real pipeline end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_plots import assert_nontrivial_png

from experiments.report import CONFIG_FILE, build_report, expected_files
from experiments.results import ResultsStore
from experiments.tables import read_rows

TASK = "flower_in_vase"
METHODS = ["fwmg", "tpgmm-augmented", "tpgmm", "fixed-f2-0"]


def write_fake_run(out: Path) -> None:
    """The files a paper run leaves behind, with made-up numbers."""
    rng = np.random.default_rng(0)
    (out / "analysis").mkdir(parents=True)
    config = {"tasks": [TASK], "methods": METHODS, "situation_set": "random20", "seed": 0}
    (out / CONFIG_FILE).write_text(json.dumps(config))
    trials = ResultsStore(out / "trials.jsonl")
    for m in METHODS:
        for i in range(4):
            ok = bool(rng.random() < 0.5)
            trials.append(
                {
                    "task": TASK,
                    "method": m,
                    "situation_set": "random20",
                    "situation": i,
                    "seed": 0,
                    "success": ok,
                    "reason": None if ok else "collision_target",
                    "dtw": None,
                }
            )
    t1 = ResultsStore(out / "analysis" / f"{TASK}_table1.jsonl", key=None)
    for m in METHODS:
        for split, n in (("training", 2), ("validation", 4)):
            for i in range(n):
                t1.append(
                    {
                        "experiment": "table1",
                        "task": TASK,
                        "method": m,
                        "split": split,
                        "index": i,
                        "dtw": float(rng.random()),
                    }
                )
    nd = ResultsStore(out / "analysis" / f"{TASK}_n_demos.jsonl", key=None)
    for m in ("fwmg", "tpgmm"):
        for n in (2, 3, 4):
            for c in range(3):
                nd.append(
                    {
                        "experiment": "n_demos",
                        "task": TASK,
                        "method": m,
                        "split": "validation",
                        "index": c,
                        "n_demos": n,
                        "combination": c,
                        "dtw": float(rng.random() / n),
                    }
                )
    aug = ResultsStore(out / "analysis" / f"{TASK}_augmented.jsonl", key=None)
    for k in (0, 1, 3, 7):
        aug.append(
            {
                "experiment": "augmented",
                "task": TASK,
                "method": "tpgmm-augmented",
                "split": "validation",
                "index": 0,
                "n_augmented": k,
                "dtw": float(rng.random()),
            }
        )
    d = np.linspace(0, 1, 101)
    phi = np.exp(-5 * (d[:, None] - np.linspace(0, 1, 10)) ** 2)
    w = np.linspace(-0.3, 0.5, 10)
    np.savez(
        out / "analysis" / f"{TASK}_relevance.npz",
        task=TASK,
        d=d,
        f2=np.clip(phi @ w, 0, 1),
        phi=phi,
        w=w,
    )
    s = np.linspace(0, 1, 40)[:, None]
    arrays = {
        "task": np.array(TASK),
        "situations": np.array([0, 1]),
        "methods": np.array(METHODS[:3]),
    }
    for j in (0, 1):
        gt = np.hstack([s, s**2, np.sin(2 * s)]) * 0.3
        arrays[f"gt_{j}"] = gt
        arrays[f"frames_{j}"] = np.stack([np.eye(4)] * 2)
        for k, m in enumerate(METHODS[:3]):
            arrays[f"{m}_{j}"] = gt + 0.01 * k
    np.savez(out / "analysis" / f"{TASK}_trajectories.npz", **arrays)


def test_report_rebuilt_from_files(tmp_path: Path) -> None:
    write_fake_run(tmp_path)
    written = build_report(tmp_path)
    for name in expected_files([TASK]):
        assert (tmp_path / name).is_file(), name
        assert tmp_path / name in written
        if name.endswith(".png"):
            assert_nontrivial_png(tmp_path / name)
    success = (tmp_path / "success.md").read_text()
    table1 = (tmp_path / "table1.md").read_text()
    for m in METHODS:
        assert f"| {m} |" in success
    for m in METHODS[:3]:
        assert f"| {m} |" in table1
    assert "0.0786 (11%)" in table1  # the paper's number, next to ours
    before = {n: (tmp_path / n).read_text() for n in ("table1.csv", "success.csv")}
    build_report(tmp_path)  # rebuilding from the same files gives the same tables
    assert before == {n: (tmp_path / n).read_text() for n in ("table1.csv", "success.csv")}
    assert len(read_rows(tmp_path / "trials.jsonl")) == 4 * len(METHODS)


@pytest.mark.slow
def test_paper_end_to_end_tiny(tmp_path: Path) -> None:
    """``fwmg paper`` on 1 task, 2 situations, a small pool, no video: every file, every method."""
    pytest.importorskip("envs.trial")
    from experiments.cli import main

    out = tmp_path / "results"
    argv = [
        "paper",
        "--tasks",
        TASK,
        "--situations",
        "2",
        "--pool-size",
        "3",
        "--combinations",
        "2",
        "--repeats",
        "1",
        "--no-video",
        "--jobs",
        "2",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    for name in expected_files([TASK]):
        assert (out / name).is_file(), name
        if name.endswith(".png"):
            assert_nontrivial_png(out / name)
    from experiments.protocol import PAPER_METHODS

    success = (out / "success.md").read_text()
    for m in PAPER_METHODS:
        assert f"| {m} |" in success, m
    rows = read_rows(out / "trials.jsonl")
    assert len(rows) == 2 * len(PAPER_METHODS)
    assert all(r["reason"] not in ("exception", "fit_failed", "worker_error") for r in rows), [
        (r["method"], r.get("error"))
        for r in rows
        if r["reason"] in ("exception", "fit_failed", "worker_error")
    ]
    table1 = (out / "table1.md").read_text()
    for m in ("fwmg", "tpgmm-augmented", "tpgmm"):
        assert f"| {m} |" in table1
