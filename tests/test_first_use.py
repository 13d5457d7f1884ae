"""What a new user trips on (issue 28), each as it happened: one demos layout for every command,
a plug-in whose fit raises, a project with its own ``envs/``, the README's Gymnasium line,
exported ``env_kwargs``, a busy ``--out``, progress, flags, leftovers, stale models and result
lines, the docs and the README's first screen."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import fwmg
from experiments.cli.entry_point import EXIT_USAGE, build_parser, main
from experiments.results import ResultsStore

ROOT = Path(__file__).parent.parent
PLUGINS = Path(__file__).parent / "plugins"
TASK = "flower_in_vase"
EXIT_METHOD_FAILED = 3


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A demos folder as `fwmg record --out DEMOS` writes it (the two training demos)."""
    root = tmp_path_factory.mktemp("demos")
    assert main(["record", "--task", TASK, "--set", "train", "--out", str(root)]) == 0
    return root


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# -- 1. one demos layout ---------------------------------------------------------------------


def test_record_writes_the_layout_that_every_command_reads(demos: Path) -> None:
    from fwmg.demo_file import read_index

    folder = demos / TASK / "train"
    assert [e["file"] for e in read_index(folder)["demos"]] == [
        f"{TASK}_train_000.npz",
        f"{TASK}_train_001.npz",
    ]


@pytest.mark.slow
def test_demos_recorded_by_evaluate_are_read_by_every_command(
    demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    """The issue's run: `evaluate --seed 3 --out E`, then the demos it recorded given to fit;
    and one demos folder given to fit, generate, render, dataset, export and view."""
    pytest.importorskip("h5py")
    e = tmp_path / "E"
    argv = ["evaluate", "--task", TASK, "--method", "fwmg", "--situations", "1", "--seed", "3"]
    code, out, err = run([*argv, "--out", str(e), "--jobs", "1", "--no-progress"], capsys)
    assert code == 0, err
    recorded = e / "demos-seed3"
    assert f"demos recorded in {recorded}" in out
    fit = ["fit", "--task", TASK, "--method", "fwmg", "--demos", str(recorded)]
    code, _, err = run([*fit, "--out", str(tmp_path / "m")], capsys)
    assert code == 0, err

    given = ["--task", TASK, "--method", "fwmg", "--demos", str(demos)]
    for argv in (
        ["fit", *given, "--out", str(tmp_path / "m2")],
        ["generate", *given, "--out", str(tmp_path / "t.npz")],
        ["render", *given, "--size", "64x48", "--fps", "2", "--out", str(tmp_path / "v.mp4")],
        ["dataset", *given, "--situations", "1", "--jobs", "1", "--out", str(tmp_path / "d.h5")],
        ["export", "--task", TASK, "--demos", str(demos), "--out", str(tmp_path / "x.hdf5")],
    ):
        code, _, err = run(argv, capsys)
        assert code == 0, (argv[0], err)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _, err = run(["view", str(demos / TASK / "train" / f"{TASK}_train_000.npz")], capsys)
    assert code == EXIT_USAGE and "needs a display" in err  # the file was read first


# -- 2. a method whose fit raises ------------------------------------------------------------


@pytest.fixture
def plugins_on_path(monkeypatch: pytest.MonkeyPatch) -> Any:
    monkeypatch.syspath_prepend(str(PLUGINS))
    yield
    fwmg.method_plugins._LOADED.clear()
    fwmg.method_origin.cache_clear()


def test_a_method_whose_fit_raises_fails_the_command_with_its_message(
    demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], plugins_on_path: None
) -> None:
    broken = "fwmg_replay_plugin:BrokenFit"
    argv = ["evaluate", "--task", TASK, "--method", broken, "--situations", "2"]
    out = tmp_path / "e"
    code, _, err = run([*argv, "--demos", str(demos), "--out", str(out), "--jobs", "1"], capsys)
    assert code == EXIT_METHOD_FAILED
    assert "BrokenFit cannot learn from 2 demos" in err and "Traceback" not in err
    assert ResultsStore(out / "trials.jsonl").read() == []  # a rerun after the fix runs them
    fit = ["fit", "--task", TASK, "--method", broken, "--demos", str(demos)]
    code, _, err = run([*fit, "--out", str(tmp_path / "m")], capsys)
    assert code == EXIT_METHOD_FAILED and "BrokenFit cannot learn" in err
    assert not (tmp_path / "m").exists()  # no empty --out left behind


# -- 3. a project of one's own beside fwmg ---------------------------------------------------


@pytest.mark.slow
def test_a_project_with_its_own_envs_and_experiments_does_not_hide_fwmgs(
    demos: Path, tmp_path: Path
) -> None:
    project = tmp_path / "proj"
    for package in ("envs", "experiments"):
        (project / package).mkdir(parents=True)
        (project / package / "__init__.py").write_text('"""The user\'s own."""\n')
    (project / "mymod.py").write_text((PLUGINS / "fwmg_replay_plugin" / "__init__.py").read_text())
    fwmg_script = Path(sys.executable).parent / "fwmg"
    argv = ["evaluate", "--task", TASK, "--method", "mymod:Replay", "--situations", "2"]
    argv += ["--demos", str(demos), "--out", str(tmp_path / "o"), "--jobs", "2", "--no-progress"]
    done = subprocess.run(
        [str(fwmg_script), *argv],
        cwd=project,
        env=dict(os.environ, MUJOCO_GL="egl"),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    rows = ResultsStore(tmp_path / "o" / "trials.jsonl").read()
    assert len(rows) == 2
    assert all(r["reason"] not in ("exception", "worker_error") for r in rows), rows


# -- 4. Gymnasium ----------------------------------------------------------------------------


def readme_gymnasium_code() -> str:
    """The README's Gymnasium line, as printed (the backticked code holding gymnasium.make)."""
    text = (ROOT / "README.md").read_text()
    spans = [s for s in re.findall(r"`([^`\n]+)`", text) if "gymnasium.make(" in s]
    assert spans, "the README shows no gymnasium.make line"
    return spans[0]


def test_the_readmes_gymnasium_line_runs_as_printed(tmp_path: Path) -> None:
    code = readme_gymnasium_code()
    check = f"import gymnasium\n{code.replace('; ', chr(10))}\n"
    check += "e = gymnasium.make('fwmg/FlowerInVase-v0')\nprint(e.spec.max_episode_steps)\n"
    done = subprocess.run(
        [sys.executable, "-c", check], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == "300"  # 30 s at 10 Hz


def test_spec_max_episode_steps_is_where_the_env_truncates() -> None:
    import gymnasium

    import envs
    from envs.sim.trial import TrialConfig

    gymnasium.register_envs(envs)
    env = gymnasium.make("fwmg/FlowerInVase-v0", trial_config=TrialConfig(horizon_s=1.0))
    obs, _ = env.reset(seed=0)
    hold = np.concatenate([obs["tcp_pos"], obs["tcp_quat"], [0.0]])
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(hold)
        steps += 1
        assert not terminated and steps <= 100
    assert env.spec is not None and steps == env.spec.max_episode_steps == 10
    assert (
        gymnasium.make("envs:fwmg/FlowerInVase-v0", action_rate_hz=20).spec.max_episode_steps == 600
    )
    env.close()


# -- 5. exported env_kwargs rebuild the env --------------------------------------------------


def test_exported_env_args_rebuild_the_env(
    demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    h5py = pytest.importorskip("h5py")
    import gymnasium

    path = tmp_path / "x.hdf5"
    argv = ["export", "--task", TASK, "--demos", str(demos), "--out", str(path)]
    code, _, err = run(argv, capsys)
    assert code == 0, err
    with h5py.File(path, "r") as f:
        env_args = json.loads(f["data"].attrs["env_args"])
        notes = json.loads(f["data"].attrs["fwmg_notes"])
    assert "gripper width" in notes["states"]
    env = gymnasium.make(env_args["env_name"], **env_args["env_kwargs"])  # as robomimic does
    env.close()


# -- 6. a busy --out, the lock file ----------------------------------------------------------


def test_a_busy_out_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "busy"
    other = ResultsStore(out / "trials.jsonl")
    with other.lock():  # another run holds it
        code, _, err = run(
            ["evaluate", "--task", TASK, "--method", "fwmg", "--out", str(out)], capsys
        )
        assert code == EXIT_USAGE and "being written by another fwmg run" in err
        assert not (out / "demos").exists()  # refused before recording any demo
    assert not other.lock_path.exists()  # no lock file left behind


def test_the_lock_file_goes_with_the_run(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "trials.jsonl")
    with store.lock():
        assert store.lock_path.exists()
        with store.lock():  # the runner, inside the command's hold
            pass
    assert not store.lock_path.exists()
    with store.lock():  # and it can be taken again
        pass


# -- 7. progress -----------------------------------------------------------------------------


def test_all_done_is_said_in_words(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from test_runner import FakePipeline, make_specs

    from experiments.runner import run_trials

    store = ResultsStore(tmp_path / "t.jsonl")
    specs = make_specs(n=2)
    run_trials(specs, FakePipeline(), store, progress=False)
    capsys.readouterr()
    run_trials(specs, FakePipeline(), store, progress=True)
    err = capsys.readouterr().err
    assert f"all {len(specs)} trials already done" in err and "0trial" not in err


@pytest.mark.slow
def test_render_and_dataset_show_progress_with_an_eta(
    demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("h5py")
    given = ["--task", TASK, "--method", "fwmg", "--demos", str(demos)]
    code, _, err = run(
        ["render", *given, "--size", "64x48", "--fps", "2", "--out", str(tmp_path / "v.mp4")],
        capsys,
    )
    assert code == 0, err
    assert re.search(r"\d+\.\d/\d+\.\d sim s \[\d\d:\d\d<\d\d:\d\d\]", err), err[-300:]
    argv = ["dataset", *given, "--situations", "2", "--jobs", "1"]
    code, _, err = run([*argv, "--out", str(tmp_path / "d.hdf5")], capsys)
    assert code == 0, err
    assert re.search(r"2/2 \[\d\d:\d\d<\d\d:\d\d", err), err[-300:]


# -- 8. consistent flags ---------------------------------------------------------------------


def help_of(command: str, capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit):
        main([command, "--help"])
    return " ".join(capsys.readouterr().out.split())


def subparsers() -> dict[str, Any]:
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return dict(action.choices)


def options_of(command: str) -> set[str]:
    return {o for a in subparsers()[command]._actions for o in a.option_strings}


def test_dataset_takes_situations_as_evaluate_does(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ["dataset", "--task", TASK, "--out", str(tmp_path / "d.hdf5")]
    code, _, err = run([*argv, "--situations", "random20"], capsys)
    assert code == EXIT_USAGE and "is a count of situations" in err
    code, _, err = run([*argv, "--n", "0"], capsys)  # the older name: a note, then its checks
    assert code == EXIT_USAGE and "--n is now --situations N" in err and "positive" in err
    assert {"--jobs", "--scheduler", "--no-progress"} <= options_of("dataset")
    code, _, err = run([*argv, "--situations", "1", "--scheduler", "nonsense:///x"], capsys)
    assert code == EXIT_USAGE and "unknown protocol" in err


def test_out_follows_one_rule_said_in_every_help(capsys: pytest.CaptureFixture[str]) -> None:
    from experiments.cli.args import OUT_RULE

    files = {"generate", "dataset", "export", "render"}
    folders = {"evaluate", "fit", "paper", "record", "teleop"}
    with_out = {c for c in subparsers() if "--out" in options_of(c)}
    assert with_out == files | folders
    for command in sorted(with_out):
        text = help_of(command, capsys)
        assert OUT_RULE in text
        assert ("--out FILE" in text) == (command in files), command


def test_bare_evaluate_says_what_it_will_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import envs

    out = tmp_path / "e"
    n = len(envs.task_names()) * len(fwmg.method_names()) * 20
    with ResultsStore(out / "trials.jsonl").lock():  # so that it stops there
        code, _, err = run(["evaluate", "--out", str(out)], capsys)
    assert code == EXIT_USAGE
    assert f"x 20 situations (random20) = {n} trials" in err
    assert "(default random20)" in help_of("evaluate", capsys)
    assert "(default random20)" in help_of("render", capsys)


def test_the_commands_doc_says_which_commands_take_seed_and_out() -> None:
    doc = (ROOT / "docs" / "commands.md").read_text()
    for option in ("--seed", "--out", "--jobs"):
        match = re.search(rf"`{option}` on: ([a-z, ]+)\.", doc)
        assert match, f"docs/commands.md does not list the commands with {option}"
        listed = {c.strip() for c in match.group(1).split(",")}
        assert listed == {c for c in subparsers() if option in options_of(c)}, option


def test_a_method_without_its_extra_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], demos: Path
) -> None:
    monkeypatch.delitem(fwmg.method_registry.METHODS, "dmp", raising=False)
    code, _, err = run(["fit", "--task", TASK, "--method", "dmp", "--demos", str(demos)], capsys)
    assert code == EXIT_USAGE and "pip install 'fwmg[dmp]'" in err


def test_list_says_installed_or_how_to_install_an_optional_method(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("movement_primitives", reason="needs the 'dmp' extra installed")
    code, out, _ = run(["list"], capsys)
    (line,) = [x for x in out.splitlines() if x.strip().startswith("dmp ")]
    assert code == 0 and "[extra 'dmp']" in line and "not installed" not in line
    monkeypatch.delitem(fwmg.method_registry.METHODS, "dmp", raising=False)
    code, out, _ = run(["list"], capsys)
    (line,) = [x for x in out.splitlines() if x.strip().startswith("dmp ")]
    assert code == 0 and "(not installed: pip install 'fwmg[dmp]')" in line


def test_an_unknown_flag_prints_the_subcommands_usage(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--no-such-flag", "3"])
    assert exc.value.code == EXIT_USAGE
    err = capsys.readouterr().err
    assert (
        err.startswith("usage: fwmg evaluate") and "unrecognized arguments: --no-such-flag 3" in err
    )


def test_view_takes_the_demo_file_as_an_argument(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(["view", str(tmp_path / "missing.npz")], capsys)
    assert code == EXIT_USAGE and "missing.npz: no such demo file" in err


# -- 9. leftovers ----------------------------------------------------------------------------


def test_fit_says_what_its_transport_file_is(
    demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["fit", "--task", TASK, "--method", "fwmg", "--demos", str(demos)]
    code, out, err = run([*argv, "--out", str(tmp_path)], capsys)
    assert code == 0, err
    transport = tmp_path / "transport_fwmg.npz"
    assert f"{transport}: the transport segment's model alone" in out
    model = json.loads((tmp_path / "model.json").read_text())
    loaded = fwmg.FrameWeightedGenerator.load(transport)
    np.testing.assert_array_equal(loaded.w, model["transport_model"]["w"])


def test_paired_table_of_one_method_says_why_it_is_empty(tmp_path: Path) -> None:
    from experiments.success_tables import write_paired_table

    rows = [
        {"task": TASK, "method": "fwmg", "situation_set": "random20", "situation": i,
         "seed": 0, "success": i % 2 == 0, "variant": ""}
        for i in range(3)
    ]  # fmt: skip
    text = write_paired_table(rows, tmp_path).read_text()
    assert "No paired tests" in text and "only fwmg ran" in text


def test_a_demos_error_leaves_no_empty_out(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "no_demos"
    empty.mkdir()
    for command in ("evaluate", "dataset", "render", "generate", "export"):
        out = tmp_path / command / "deeper"
        argv = [command, "--task", TASK, "--demos", str(empty), "--out", str(out)]
        if command in ("render", "generate"):
            argv += ["--method", "fwmg"]
        if command == "dataset":
            argv += ["--situations", "1"]
        code, _, err = run(argv, capsys)
        assert code == EXIT_USAGE and "no train demos" in err, (command, err)
        assert not (tmp_path / command).exists(), command


# -- 10. models and result lines that no longer match their inputs ---------------------------


def test_a_model_whose_demo_files_changed_is_refused(
    demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import shutil

    from experiments.models import load_fitted

    mine = tmp_path / "demos"
    shutil.copytree(demos, mine)
    argv = ["fit", "--task", TASK, "--method", "fwmg", "--demos", str(mine)]
    assert run([*argv, "--out", str(tmp_path / "m")], capsys)[0] == 0
    model = tmp_path / "m" / "model.json"
    load_fitted(model)  # the demos as they were: fine
    first = mine / TASK / "train" / f"{TASK}_train_000.npz"
    record = fwmg.load_demo(first)
    record.metadata["seed"] = 99
    fwmg.save_demo(first, record)  # re-recorded since the fit
    with pytest.raises(Exception, match="fitted on another version of"):
        load_fitted(model)
    code, _, err = run(
        ["generate", "--model", str(model), "--out", str(tmp_path / "t.npz")], capsys
    )
    assert code == EXIT_USAGE and "fit again" in err
    shutil.rmtree(mine)  # a model moved away from its demos uses its own copies
    load_fitted(model)


def test_a_corrupted_result_line_survives_byte_for_byte_and_its_trial_reruns(
    tmp_path: Path,
) -> None:
    from test_runner import FakePipeline, make_specs

    from experiments.results import CorruptRowWarning
    from experiments.runner import run_trials

    store = ResultsStore(tmp_path / "trials.jsonl")
    specs = make_specs(n=2)
    run_trials(specs, FakePipeline(), store, progress=False)
    lines = store.path.read_bytes().split(b"\n")
    damaged = lines[1][:40] + b"\xff\xfe\x00 disk garbage \x9c" + lines[1][60:]
    lines[1] = damaged
    store.path.write_bytes(b"\n".join(lines))
    with pytest.warns(CorruptRowWarning, match="line 2"):
        again = run_trials(specs, FakePipeline(), store, progress=False)
    assert again.new == 1 and again.remaining == 0
    kept = [json.loads(x) for x in store.corrupt_path.read_text().splitlines()]
    assert [k["line"] for k in kept] == [2]
    assert kept[0]["text"].encode("utf-8", "surrogateescape") == damaged


# -- 11, 12. the docs and the README ---------------------------------------------------------


def test_dm_env_doc_is_not_stale() -> None:
    assert "in progress" not in (ROOT / "docs" / "dm_env.md").read_text()


def readme_first_screen() -> str:
    return "\n".join((ROOT / "README.md").read_text().splitlines()[:30])


def test_readme_first_screen_shows_a_picture_the_set_up_and_a_first_command() -> None:
    screen = readme_first_screen()
    pictures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", screen)
    assert pictures and all((ROOT / p).is_file() for p in pictures)
    for command in ("make install", "make run", "make test", "fwmg evaluate"):
        assert command in screen, command
    assert "robotics student gets" in screen


@pytest.mark.parametrize("term", ["f2(d)", "J_DTW", "Wilson", "McNemar", "plan rules"])
def test_readme_explains_or_links_each_term_where_it_first_appears(term: str) -> None:
    text = (ROOT / "README.md").read_text()
    paragraphs = re.split(r"\n\s*\n", text)
    first = next(p for p in paragraphs if term in p)
    sentence = first[max(0, first.index(term) - 200) : first.index(term) + 300]
    assert "](docs/" in sentence or "](results/" in sentence, (term, sentence)
