"""A command line you can discover (issue 18, part 4): help texts, uniform flags, render's
options and outcome, paper's singular spellings."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import pytest

from experiments.cli.entry_point import EXIT_USAGE, build_parser, main

TASK = "flower_in_vase"
SIMULATING = ("evaluate", "paper", "record", "render")
"""Commands that run simulations in parallel: the same --jobs and --scheduler on each."""


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def option(command: str, flag: str) -> argparse.Action:
    return next(a for a in subparsers()[command]._actions if flag in a.option_strings)


@pytest.mark.parametrize("command", sorted(subparsers()))
def test_every_help_describes_its_command(command: str) -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    summary = next(c.help for c in sub._choices_actions if c.dest == command)
    assert summary and len(summary) > 20
    description = subparsers()[command].description
    assert description and len(description) > 80, f"fwmg {command} --help has no description"
    for action in subparsers()[command]._actions:
        if action.option_strings and action.help != argparse.SUPPRESS:
            assert action.help, f"fwmg {command} {action.option_strings[0]} has no help"
            assert action.help.count("(default") <= 1, action.help


def test_fit_out_shows_its_default_once(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["fit", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert text.count("results/models/<task>_<method>") == 1
    assert "(default None)" not in text


@pytest.mark.parametrize("command", SIMULATING)
def test_jobs_and_scheduler_are_the_same_everywhere(command: str) -> None:
    reference = option("evaluate", "--jobs")
    jobs = option(command, "--jobs")
    assert (jobs.default, jobs.help) == (reference.default, reference.help)
    assert option(command, "--scheduler").help == option("evaluate", "--scheduler").help


def test_paper_takes_task_and_method_and_still_the_plurals(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["paper", "--task", "juggling", "--out", str(tmp_path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "unknown task 'juggling'" in err and "note" not in err
    assert main(["paper", "--tasks", "juggling", "--out", str(tmp_path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "--tasks is now spelled --task" in err and "unknown task 'juggling'" in err
    argv = ["paper", "--task", TASK, "--methods", "magic", "--out", str(tmp_path)]
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "--methods is now spelled --method" in err and "unknown method 'magic'" in err
    assert main(["paper", "--task", TASK, "--tasks", TASK, "--out", str(tmp_path)]) == EXIT_USAGE
    assert "not both" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "says"),
    [
        (["--size", "640"], "--size must be WIDTHxHEIGHT"),
        (["--size", "0x10"], "--size must be WIDTHxHEIGHT"),
        (["--size", "axb"], "--size must be WIDTHxHEIGHT"),
        (["--fps", "0"], "--fps must be positive"),
        (["--jobs", "0"], "--jobs must be a positive integer"),
    ],
)
def test_render_rejects_bad_options(
    extra: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["render", "--task", TASK, "--method", "fwmg", "--out", str(tmp_path / "t.mp4")]
    assert main([*argv, *extra]) == EXIT_USAGE
    assert says in capsys.readouterr().err


@pytest.fixture(scope="module")
def train_demos(train_demos_copy: Callable[[str], Path]) -> Path:
    return train_demos_copy(TASK)


@pytest.mark.slow
def test_render_prints_the_outcome_with_size_fps_and_free_camera(
    train_demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import imageio.v2 as imageio

    out = tmp_path / "trial.mp4"
    argv = ["render", "--task", TASK, "--method", "fwmg", "--demos", str(train_demos)]
    argv += ["--situations", "validation", "--out", str(out), "--no-progress", "--jobs", "1"]
    assert main([*argv, "--camera", "top", "--size", "4000x100"]) == EXIT_USAGE
    assert "exceeds the scene's offscreen buffer" in capsys.readouterr().err
    assert main([*argv, "--camera", "side"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "unknown --camera 'side'" in err
    for name in ("front", "top", "free"):
        assert name in err
    assert main([*argv, "--size", "160x120", "--fps", "5", "--camera", "free"]) == 0
    text = capsys.readouterr().out
    assert f"{TASK} fwmg validation[0]: " in text
    assert "success" in text or "failure (" in text
    assert "160x120, 5 fps, camera free" in text
    reader = imageio.get_reader(out)
    frame = reader.get_data(0)
    assert frame.shape[:2] == (120, 160)
    assert reader.get_meta_data()["fps"] == 5
    assert len(list(tmp_path.glob("trial_*_free.png"))) == 4
