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


def test_report_counts_only_its_own_variant(tmp_path: Path) -> None:
    """Rows of another plan rule in the same trials file (e.g. ``--reference nearest``) are
    not mixed into the paper's success table, nor rows of another code revision."""
    write_fake_run(tmp_path)
    build_report(tmp_path)
    before = (tmp_path / "success.csv").read_text()
    trials = ResultsStore(tmp_path / "trials.jsonl")
    for i in range(4):
        row = {"task": TASK, "method": METHODS[0], "situation_set": "random20", "seed": 0}
        trials.append(
            {**row, "situation": i, "variant": "nearest", "success": False, "reason": "ik_failed"}
        )
        # ... nor rows computed by other code (another code revision).
        trials.append({**row, "situation": i, "code_revision": "0ther", "success": True})
    build_report(tmp_path)
    assert (tmp_path / "success.csv").read_text() == before
    config = json.loads((tmp_path / CONFIG_FILE).read_text())
    (tmp_path / CONFIG_FILE).write_text(json.dumps({**config, "variant": "nearest"}))
    build_report(tmp_path)
    nearest = (tmp_path / "success.md").read_text()
    assert f"| {TASK} | {METHODS[0]} [nearest] | 0/4 |" in nearest and "ik_failed 4" in nearest


@pytest.mark.slow
@pytest.mark.longest  # minutes: started first so that the parallel run does not wait on it
def test_paper_end_to_end_tiny(tmp_path: Path) -> None:
    """``fwmg paper`` on 1 task, 2 situations, a small pool, one training pair with one
    augmentation seed, no video: every file, every method."""
    from experiments.cli.entry_point import main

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
        "1",
        "--repeats",
        "1",
        "--pairs",
        "1",
        "--augmentation-seeds",
        "1",
        "--n-augmented",
        "0,3",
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
    from experiments.motion import PAPER_METHODS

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
    config = json.loads((out / CONFIG_FILE).read_text())
    assert (config["pairs"], config["augmentation_seeds"]) == (1, 1)
    assert "Pairs: 1 training pairs" in table1 and "1 augmentation seeds per pair" in table1


def write_fake_demos(folder: Path, n: int, rng: np.random.Generator) -> list[str]:
    """3-frame demo files (reach + transport) built around fwmg's synthetic transport demos."""
    import fwmg
    from fwmg.synthetic import make_synthetic_demos

    folder.mkdir(parents=True)
    start = fwmg.Frame(np.diag([1.0, -1.0, -1.0]), [0.3, 0.0, 0.6])
    paths = []
    for i, demo in enumerate(make_synthetic_demos(n, rng, n_points=60)):
        s = np.linspace(0.0, 1.0, 30)[:, None]
        reach = (1 - s) * start.b + s * demo.positions[0]
        X = np.vstack([reach[:-1], demo.positions])
        T = len(X)
        grip = np.r_[np.zeros(len(reach) - 1), np.ones(len(demo.positions) - 1), 0.0]
        quats = np.vstack([np.tile(start.quat_wxyz, (len(reach) - 1, 1)), demo.orientations])
        record = fwmg.DemoRecord(
            time=np.arange(T) * 0.05,
            tcp_positions=X,
            tcp_orientations=quats,
            gripper_command=grip,
            gripper_width=0.04 * (1 - grip),
            joint_positions=np.zeros((T, 7)),
            object_poses=np.tile([0, 0, 0, 1.0, 0, 0, 0], (T, 1)),
            frames=[start, *demo.frames],
            metadata={"task": "synthetic", "source": "scripted"},
        )
        paths.append(str(fwmg.save_demo(folder / f"demo_{i:03d}.npz", record)))
    return paths


def test_jdtw_studies_on_synthetic_demos(tmp_path: Path) -> None:
    """Table 1 and Fig. 7a blocks on data the frame-weighted method models exactly."""
    from experiments.analysis import AnalysisBlock, analysis_key, run_block

    rng = np.random.default_rng(7)
    train = tuple(write_fake_demos(tmp_path / "train", 2, rng))
    val = tuple(write_fake_demos(tmp_path / "val", 3, rng))
    pool = tuple(write_fake_demos(tmp_path / "pool", 4, rng))
    common = {
        "task": "synthetic",
        "train": train,
        "validation": val,
        "seed": 0,
        "out_dir": str(tmp_path / "a"),
    }
    t1 = AnalysisBlock("table1", methods=("fwmg", "tpgmm", "fixed-f2-0"), **common)
    # Methods with reference demos: validation under nearest, first and each of the 2 demos.
    assert run_block(t1) == 2 * (2 + 4 * 3) + (2 + 3)
    rows = ResultsStore(t1.rows_path, key=analysis_key).read()
    main = [r for r in rows if r.get("reference") in (None, "loo", "nearest")]
    mean = {
        (m, s): np.mean([r["dtw"] for r in main if r["method"] == m and r["split"] == s])
        for m in ("fwmg", "tpgmm", "fixed-f2-0")
        for s in ("training", "validation")
    }
    assert mean[("fwmg", "validation")] < 0.2 * mean[("tpgmm", "validation")]
    assert mean[("fwmg", "validation")] < 0.5 * mean[("fixed-f2-0", "validation")]
    assert mean[("fwmg", "training")] < 0.005  # leave-one-out on exactly consistent demos
    with np.load(tmp_path / "a" / "synthetic_relevance.npz") as z:
        f2 = z["f2"]
        assert z["phi"].shape == (len(z["d"]), 10)
    assert f2[0] < 0.2 and f2[-1] > 0.8  # the synthetic relevance rises from 0 to 1
    with np.load(tmp_path / "a" / "synthetic_trajectories.npz") as z:
        assert list(z["situations"]) == [0, 1] and z["fwmg_0"].shape[1] == 3
    mtime = t1.rows_path.stat().st_mtime_ns
    run_block(t1)  # up to date: not recomputed
    assert t1.rows_path.stat().st_mtime_ns == mtime

    pairs = AnalysisBlock(
        "table1pairs",
        pool=pool,
        methods=("fwmg", "tpgmm"),
        combinations=2,
        repeats=1,
        n_values=(0, 1),
        **common,
    )
    run_block(pairs)
    rows = ResultsStore(pairs.rows_path, key=analysis_key).read()
    assert sorted({r["combination"] for r in rows}) == [0, 1]
    assert len(rows) == 2 * ((2 + 4 * 3) + (2 + 3))
    assert all(len(r["demos"]) == 2 and r["pair_distance"] > 0 for r in rows)

    nd = AnalysisBlock(
        "n_demos",
        pool=pool,
        methods=("fwmg", "tpgmm"),
        combinations=2,
        n_values=(2, 3, 4),
        **common,
    )
    run_block(nd)
    rows = ResultsStore(nd.rows_path, key=analysis_key).read()
    assert sorted({r["n_demos"] for r in rows}) == [2, 3, 4]
    assert all(np.isfinite(r["dtw"]) for r in rows)
    assert len([r for r in rows if r["n_demos"] == 4]) == 2  # C(4, 4) = 1 combination per method


def test_example_videos_one_success_and_one_failure_per_method_and_task(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import imageio.v2 as imageio
    from test_plots import assert_nontrivial_png

    from experiments import videos
    from experiments.report import videos_section
    from experiments.runner import FitSpec, TrialSpec

    other = "roller_on_holder"
    specs, rows = [], []
    for task in (other, TASK):
        fit = FitSpec(task, "fwmg", ("a.npz", "b.npz"), 0)
        for m in ("fwmg", "tpgmm"):
            for i in range(4):
                specs.append(TrialSpec(task, m, "random20", i, 0, fit))
                # fwmg succeeds on the roller first: the flower still gets its own success
                ok = m == "fwmg" and (i in (1, 2) if task == TASK else i == 0)
                reason = None if ok else ("exception" if i == 0 else "grasp_failed")
                rows.append({**specs[-1].base_row(), "success": ok, "reason": reason})
    rendered: list[str] = []

    def fake_render(spec: TrialSpec, path: str, row: dict | None = None) -> videos.RenderedTrial:
        # the example's own row goes along: its plan choice is not made again
        assert row is not None and row["situation"] == spec.situation
        assert (row["task"], row["method"]) == (spec.task, spec.method)
        rendered.append(f"{spec.task}:{spec.method}:{spec.situation}")
        Path(path).write_bytes(b"mp4")
        frames = []
        for k in range(videos.N_SHEET_FRAMES):
            png = Path(path).with_name(f"{Path(path).stem}_{k}_front.png")
            imageio.imwrite(png, np.full((24, 32, 3), 40 * k + spec.situation * 20, np.uint8))
            frames.append(str(png))
        return videos.RenderedTrial(path, frames, spec.situation in (1, 2), None)

    monkeypatch.setattr(videos, "render_spec", fake_render)
    files = videos.render_examples(tmp_path, rows, specs, task_order=(TASK, other))
    # First success and first watchable failure (an exception row has nothing to show), per task.
    expected = [f"{t}:{m}:{i}" for t, m, i in ((TASK, "fwmg", 1), (TASK, "fwmg", 3))]
    expected += [f"{t}:tpgmm:1" for t in (TASK, other)]
    expected += [f"{other}:fwmg:0", f"{other}:fwmg:1"]
    assert sorted(rendered) == sorted(expected)
    names = [p.name for p in files]
    assert f"{TASK}_fwmg_success_random20001.mp4" in names
    assert f"{other}_fwmg_success_random20000.mp4" in names
    for task in (TASK, other):
        sheet = tmp_path / videos.contact_sheet_name(task)
        assert sheet in files
        assert_nontrivial_png(sheet)
    stale = tmp_path / "videos" / f"{TASK}_fwmg_failure_random20002.mp4"  # an earlier run's
    stale.write_bytes(b"mp4")
    tasks, methods = [TASK, other], ["fwmg", "tpgmm"]
    lines = "\n".join(videos_section(tmp_path, tasks, methods, "random20", rows))
    flower = lines[lines.index(f"### {TASK}") : lines.index(f"### {other}")]
    assert f"videos/{TASK}_fwmg_success_random20001.mp4" in flower
    assert f"videos/{TASK}_fwmg_failure_random20003.mp4" in flower
    assert stale.name not in flower  # listed only while the rows pick it
    assert f"](contact_sheet_{TASK}.png)" in flower
    assert other not in flower.replace(f"### {other}", "")
    rows_then = [{**r, "success": False} if r["situation"] == 1 else r for r in rows]
    assert stale.name not in "\n".join(
        videos_section(tmp_path, tasks, methods, "random20", rows_then)
    )
    fail = {"success": False, "reason": "grasp_failed"}
    rows_then = [{**r, **fail} if r["situation"] == 2 else r for r in rows]
    assert stale.name in "\n".join(videos_section(tmp_path, tasks, methods, "random20", rows_then))


def test_training_pairs_are_the_pool_pairs_nearest_the_papers_distance() -> None:
    from experiments.training_sets import frame2_offset, training_pairs
    from fwmg.synthetic import make_synthetic_demos

    demos = make_synthetic_demos(6, np.random.default_rng(4))
    gaps = {
        (i, j): abs(np.linalg.norm(frame2_offset(demos[i]) - frame2_offset(demos[j])) - 0.18)
        for i in range(6)
        for j in range(i + 1, 6)
    }
    brute = sorted(gaps, key=lambda p: (gaps[p], p))[:4]
    assert training_pairs(demos, 4) == brute


def test_the_paper_films_a_moving_target_trial_per_task(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``fwmg paper``'s extra examples: fwmg replanned online on the first moving random20
    situation of each task, filmed next to the other examples and listed in the summary."""
    from experiments import videos
    from experiments.demos import ProtocolDemos
    from experiments.paper import PaperConfig, moving_examples
    from experiments.report import videos_section

    config = PaperConfig(tasks=(TASK,), methods=("fwmg", "tpgmm"))
    demos = {TASK: ProtocolDemos(TASK, ("a.npz", "b.npz"), ())}
    extra = moving_examples(config, demos)
    assert [(s.task, s.method, s.variant, s.situation_set, s.situation) for s, _ in extra] == [
        (TASK, "fwmg", "online", "random20-moving", 0)
    ]
    assert extra[0][0].situation_params["motion"] is not None
    assert moving_examples(PaperConfig(tasks=(TASK,), methods=("tpgmm",)), demos) == []

    def fake_render(spec: object, path: str, row: dict | None = None) -> videos.RenderedTrial:
        assert row is None  # no row of its own: its plan is chosen as the trial's
        Path(path).write_bytes(b"mp4")
        return videos.RenderedTrial(path, [], True, None)

    monkeypatch.setattr(videos, "render_spec", fake_render)
    monkeypatch.setattr("experiments.plots.plot_contact_sheet", lambda ex, path, task: path)
    files = videos.render_examples(tmp_path, [], [], extra=extra)
    assert files[0].name == f"{TASK}_fwmg_online-moving_random20-moving000.mp4"
    lines = "\n".join(videos_section(tmp_path, [TASK], ["fwmg"], "random20", []))
    assert "moving target, re-generated online: [videos/" in lines
