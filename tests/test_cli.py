"""The ``fwmg`` command line: help, bad input (exit code 2, clear message), and real
``evaluate`` runs: resume after an interruption and determinism."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from experiments.cli.args import OUT_RULE
from experiments.cli.entry_point import EXIT_USAGE, main
from experiments.results import ResultsStore, without_timing

TASK = "flower_in_vase"
MY_COMMANDS = ("fit", "generate", "evaluate", "paper", "view", "render")


@pytest.mark.parametrize("command", MY_COMMANDS)
def test_help_lists_common_options(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "--seed" in text
    if command == "view":  # it writes nothing: no --out
        assert "--out" not in text
    else:
        assert "--out" in text and " ".join(OUT_RULE.split()[:6]) in " ".join(text.split())
    if command in ("evaluate", "paper"):
        assert "--jobs" in text and "--scheduler" in text


def run_bad(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == EXIT_USAGE
    return capsys.readouterr().err


def fit_argv(demos: Path, out: Path) -> list[str]:
    """``fwmg fit`` of the fwmg method on ``TASK``."""
    return ["fit", "--task", TASK, "--method", "fwmg", "--demos", str(demos), "--out", str(out)]


def test_unknown_task_lists_valid_ones(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import envs

    err = run_bad(["evaluate", "--task", "juggling", "--out", str(tmp_path)], capsys)
    assert "unknown task 'juggling'" in err
    for name in envs.task_names():
        assert name in err


def test_unknown_method_lists_valid_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import fwmg

    err = run_bad(["evaluate", "--task", TASK, "--method", "magic", "--out", str(tmp_path)], capsys)
    assert "unknown method 'magic'" in err
    for name in fwmg.method_names():
        assert name in err
    err = run_bad(
        ["paper", "--tasks", TASK, "--methods", "fwmg,magic", "--out", str(tmp_path)], capsys
    )
    assert "unknown method 'magic'" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["evaluate", "--task", TASK, "--situations", "0"], "must be positive, got 0"),
        (["evaluate", "--task", TASK, "--situations", "-5"], "must be positive, got -5"),
        (["evaluate", "--task", TASK, "--situations", "lots"], "random20"),
        (["evaluate", "--task", TASK, "--jobs", "0"], "--jobs must be a positive integer"),
        (["paper", "--tasks", TASK, "--pool-size", "0"], "--pool-size must be a positive integer"),
        (["paper", "--tasks", TASK, "--combinations", "-1"], "--combinations must be a positive"),
        (["paper", "--tasks", TASK, "--pairs", "0"], "--pairs must be a positive integer"),
        (["paper", "--augmentation-seeds", "-2"], "--augmentation-seeds must be a positive"),
    ],
)
def test_zero_or_negative_counts(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = run_bad([*argv, "--out", str(tmp_path)], capsys)
    assert message in err


@pytest.mark.parametrize("option", ["--reference", "--orientation", "--plan-rules"])
def test_unknown_plan_rule_lists_valid_ones(
    option: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from experiments.plan_options import ORIENTATION_RULES, PLAN_RULES, REFERENCE_RULES

    valid = {"--reference": REFERENCE_RULES, "--orientation": ORIENTATION_RULES}.get(
        option, PLAN_RULES
    )
    for command in ("evaluate", "paper", "generate", "render"):
        try:  # argparse's choices (one rule) or the comma-list check (evaluate): exit code 2
            code = main([command, option, "best", "--out", str(tmp_path)])
        except SystemExit as exc:
            code = exc.code  # type: ignore[assignment]
        assert code == EXIT_USAGE
        err = capsys.readouterr().err
        assert option in err and "'best'" in err and all(v in err for v in valid)


def test_missing_demo_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "no_such_demos"
    for argv in (
        ["evaluate", "--task", TASK, "--method", "fwmg", "--demos", str(missing)],
        ["fit", "--task", TASK, "--method", "fwmg", "--demos", str(missing)],
        ["paper", "--tasks", TASK, "--demos", str(missing)],
    ):
        err = run_bad([*argv, "--out", str(tmp_path / "out")], capsys)
        assert "does not exist" in err and str(missing) in err


def test_unwritable_out(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for argv in (["evaluate", "--task", TASK], ["paper", "--tasks", TASK]):
        err = run_bad([*argv, "--out", str(blocker / "results")], capsys)
        assert "not a writable folder" in err and str(blocker) in err


def test_corrupt_demo_file_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    demos = tmp_path / "demos"
    demos.mkdir()
    good = demos / "demo_000.npz"
    bad = demos / "demo_001.npz"
    np.savez(good, x=np.zeros(3))  # wrong schema
    bad.write_bytes(b"PK\x03\x04 truncated zip")
    (demos / "index.json").write_text(
        json.dumps({"schema_version": 1, "demos": [{"file": bad.name}, {"file": good.name}]})
    )
    err = run_bad(fit_argv(demos, tmp_path / "m"), capsys)
    assert str(bad) in err


@pytest.fixture(scope="module")
def train_demos(train_demos_copy: Callable[[str], Path]) -> Path:
    return train_demos_copy(TASK)


def evaluate(out: Path, demos: Path, *extra: str) -> list[dict[str, object]]:
    argv = [
        "evaluate",
        "--task",
        TASK,
        "--method",
        "fwmg,tpgmm",
        "--situations",
        "2",
        "--demos",
        str(demos),
    ]
    assert main([*argv, "--jobs", "1", "--no-progress", "--out", str(out), *extra]) == 0
    from test_plots import assert_nontrivial_png

    assert_nontrivial_png(out / "evaluation.png")  # the success-rate chart next to the table
    return ResultsStore(out / "trials.jsonl").read()


@pytest.mark.slow
def test_evaluate_resume_and_determinism(
    train_demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    full = evaluate(tmp_path / "full", train_demos)
    assert len(full) == 4
    for r in full:
        for f in (
            "task",
            "method",
            "situation",
            "seed",
            "success",
            "reason",
            "dtw",
            "sim_time_s",
            "wall_time_s",
        ):
            assert f in r
        assert r["reason"] not in ("exception", "fit_failed", "worker_error"), r.get("error")
    text = capsys.readouterr().out
    assert "95% CI" in text and "fwmg" in text
    assert (tmp_path / "full" / "evaluation.csv").is_file() and (
        tmp_path / "full" / "evaluation.md"
    ).is_file()

    part = evaluate(tmp_path / "resumed", train_demos, "--max-trials", "1")
    assert len(part) == 1
    resumed = evaluate(tmp_path / "resumed", train_demos)
    key = lambda r: (r["method"], r["situation"])  # noqa: E731
    assert [without_timing(r) for r in sorted(resumed, key=key)] == [
        without_timing(r) for r in sorted(full, key=key)
    ]
    md_full = (tmp_path / "full" / "evaluation.md").read_text()
    assert (tmp_path / "resumed" / "evaluation.md").read_text() == md_full


def test_view_without_display_is_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    err = run_bad(["view", "--task", TASK, "--method", "fwmg"], capsys)
    assert "needs a display" in err and "fwmg render" in err


@pytest.mark.slow
def test_fit_then_generate_from_the_saved_model(
    train_demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from test_plots import assert_nontrivial_png

    model_dir = tmp_path / "model"
    assert main(fit_argv(train_demos, model_dir)) == 0
    description = json.loads((model_dir / "model.json").read_text())
    assert description["method"] == "fwmg" and len(description["demo_sha256"]) == 2
    assert (model_dir / description["files"]["transport"]).is_file()  # the generator's own file
    out = tmp_path / "traj.npz"
    argv = [
        "generate",
        "--model",
        str(model_dir / "model.json"),
        "--situations",
        "random20",
        "--index",
        "3",
    ]
    assert main([*argv, "--out", str(out), "--plot", str(tmp_path / "traj.png")]) == 0
    with np.load(out) as z:
        X, Q, g = z["positions"], z["orientations"], z["gripper"]
        assert X.shape[1] == 3 and Q.shape == (len(X), 4) and g.shape == (len(X),)
        assert np.allclose(np.linalg.norm(Q, axis=1), 1.0)
        assert set(np.unique(g)) == {0.0, 1.0}
        assert z["frames"].shape == (3, 4, 4)
        assert json.loads(str(z["metadata"][0]))["index"] == 3
    assert_nontrivial_png(tmp_path / "traj.png")
    # The model file refits to the same model: generating again gives the same trajectory.
    out2 = tmp_path / "traj2.npz"
    assert main([*argv, "--out", str(out2)]) == 0
    with np.load(out) as a, np.load(out2) as b:
        assert np.array_equal(a["positions"], b["positions"])
    # Portable: moved to another folder, it never reads the demo folder and generates the same.
    moved = tmp_path / "elsewhere" / "model.json"
    moved.parent.mkdir()
    (model_dir / "model.json").rename(moved)
    out3 = tmp_path / "traj3.npz"
    argv[2] = str(moved)
    assert main([*argv, "--out", str(out3)]) == 0
    with np.load(out) as a, np.load(out3) as b:
        assert np.array_equal(a["positions"], b["positions"])


@pytest.mark.slow
@pytest.mark.parametrize("method", ["fwmg", "tpgmm-augmented"])
def test_feasible_reference_executes_a_plan_the_arm_can_follow(
    train_demos: Path, method: str
) -> None:
    """Every method gets the same plan choice. In the first random20 situation whose nearest
    candidate the robot's IK check rejects and a later one passes, the nearest plan fails and the feasible rule
    executes a later candidate that the check accepts (another reference demo or, under the
    shared rules, another equivalent yaw of the symmetric source)."""
    import envs
    from experiments.demos import dataset_files
    from experiments.plan_options import PlanOptions
    from experiments.trial_pipeline import SimPipeline, choose_spec_plan, trial_specs

    situations = envs.situation_set(TASK, "random20")
    files = dataset_files(train_demos / TASK / "train")
    pipeline = SimPipeline()
    specs = {
        rule: trial_specs(
            TASK, [method], "random20", situations, files, 0, options=PlanOptions(reference=rule)
        )
        for rule in ("nearest", "feasible")
    }
    motion = pipeline.fit(specs["feasible"][0].fit)
    chosen = [choose_spec_plan(motion, spec) for spec in specs["feasible"]]
    index = next(i for i, c in enumerate(chosen) if c.checked > 1 and c.feasible)
    nearest = pipeline.trial(motion, specs["nearest"][index])
    feasible = pipeline.trial(motion, specs["feasible"][index])
    assert not nearest["success"] and nearest["plans_checked"] == 0
    assert feasible["plan_feasible"] is True and feasible["plans_checked"] >= 2

    def candidate(row: dict) -> tuple:  # the shared rules also turn the symmetric source
        return row["reference"], row["orientation_reference"], row.get("source_turn_deg")

    assert candidate(feasible) != candidate(nearest)
    assert feasible["reason"] != "ik_failed"
    if method == "tpgmm-augmented":
        assert feasible["reference"] is None and nearest["reference"] is None
        assert feasible["settings"][1]["tuning"] == "cv-jdtw"
