"""Methods of a researcher's own: import paths, entry points, ``--method-param``, in workers.

The plug-in is ``tests/plugins/fwmg_replay_plugin``, outside the ``fwmg`` package; the tests
put it on the path. Its entry point comes from a fake installed distribution: a
``*.dist-info`` folder with ``METADATA`` and ``entry_points.txt`` in a folder on the path,
which ``importlib.metadata`` reads as pip would have written it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

import fwmg
from experiments.cli.entry_point import EXIT_USAGE, main
from experiments.cli.method_params import FrozenParams, parse_method_params
from experiments.errors import UsageError
from experiments.results import ResultsStore

PLUGINS = Path(__file__).parent / "plugins"
REPO = Path(__file__).parent.parent
PLUGIN = "fwmg_replay_plugin:Replay"
TASK = "flower_in_vase"


def write_fake_distribution(folder: Path) -> Path:
    """A ``fwmg_replay_plugin`` distribution (version 0.1.0) whose entry point ``replay`` is
    in the ``fwmg.methods`` group."""
    info = folder / "fwmg_replay_plugin-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: fwmg-replay-plugin\nVersion: 0.1.0\n"
    )
    (info / "entry_points.txt").write_text(f"[{fwmg.PLUGIN_GROUP}]\nreplay = {PLUGIN}\n")
    (info / "top_level.txt").write_text("fwmg_replay_plugin\n")
    return folder


@pytest.fixture
def on_path(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.syspath_prepend(str(PLUGINS))
    yield
    fwmg.method_plugins._LOADED.clear()
    fwmg.method_origin.cache_clear()


@pytest.fixture
def installed(on_path: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    site = write_fake_distribution(tmp_path / "site")
    monkeypatch.syspath_prepend(str(site))
    return site


# --------------------------------------------------------------------------- library


def test_import_path_builds_the_class_with_params(on_path: None) -> None:
    method = fwmg.make_method(PLUGIN, frame=1)
    assert type(method).__name__ == "Replay" and method.frame == 1  # type: ignore[attr-defined]
    assert fwmg.get_method_spec(PLUGIN).description.startswith("Rigid replay")
    origin = fwmg.method_origin(PLUGIN)
    assert origin.import_path == PLUGIN
    assert origin.version == "0.1.0"  # the module's __version__: not installed
    assert len(origin.code_sha256) == 64


def test_the_installed_distributions_are_read_once_per_import_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every method's origin from one scan of the installed distributions (0.3 s each), and a
    new scan when the import path changes."""
    import importlib.metadata

    scans = []
    real = importlib.metadata.packages_distributions

    def counted() -> Any:
        scans.append(1)
        return real()

    monkeypatch.setattr(importlib.metadata, "packages_distributions", counted)
    fwmg.method_plugins._packages_distributions.cache_clear()
    fwmg.method_origin.cache_clear()
    try:
        origins = [fwmg.method_origin(name) for name in fwmg.METHODS]
        assert len(scans) == 1
        assert {o.distribution for o in origins} == {"fwmg"}
        monkeypatch.syspath_prepend(str(PLUGINS))
        fwmg.method_origin.cache_clear()
        fwmg.method_origin("fwmg")
        assert len(scans) == 2
    finally:
        fwmg.method_plugins._packages_distributions.cache_clear()
        fwmg.method_origin.cache_clear()


def test_a_distribution_installed_since_the_last_lookup_is_found(
    on_path: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    assert fwmg.method_origin("fwmg").distribution == "fwmg"  # the distributions, read once
    write_fake_distribution(site)  # installed into a folder already on the path
    origin = fwmg.method_origin(PLUGIN)
    assert (origin.distribution, origin.version) == ("fwmg-replay-plugin", "0.1.0")


@pytest.mark.parametrize(
    ("path", "says"),
    [
        ("nosuch.module:X", "cannot import module 'nosuch.module'"),
        ("fwmg:NotAClass", "module 'fwmg' has no attribute 'NotAClass'"),
        ("fwmg_replay_plugin:NoFit", "class NoFit has no fit method"),
        ("fwmg:PLUGIN_GROUP", "is a str, not a method class"),
        ("fwmg:", "malformed"),
    ],
)
def test_bad_import_paths_say_what_was_wrong(on_path: None, path: str, says: str) -> None:
    with pytest.raises(fwmg.MethodImportError, match=says) as exc:
        fwmg.get_method_spec(path)
    assert repr(path) in str(exc.value)
    assert isinstance(exc.value, fwmg.UnknownMethodError)


def test_entry_point_appears_by_name(installed: Path) -> None:
    names = fwmg.method_names()
    assert names[-1] == "replay" and names[:-1] == list(fwmg.METHODS)
    assert type(fwmg.make_method("replay")).__name__ == "Replay"
    origin = fwmg.method_origin("replay")
    assert (origin.distribution, origin.version) == ("fwmg-replay-plugin", "0.1.0")


def test_builtin_name_wins_over_an_entry_point(tmp_path: Path, on_path: None, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    site = write_fake_distribution(tmp_path / "site")
    ep = site / "fwmg_replay_plugin-0.1.0.dist-info" / "entry_points.txt"
    ep.write_text(f"[{fwmg.PLUGIN_GROUP}]\nfwmg = {PLUGIN}\n")
    monkeypatch.syspath_prepend(str(site))
    assert fwmg.method_names().count("fwmg") == 1
    assert type(fwmg.make_method("fwmg")).__name__ == "FrameWeightedGenerator"


@pytest.mark.parametrize(
    ("item", "value"),
    [
        ("n=12", 12),
        ("x=4.5", 4.5),
        ("flag=true", True),
        ("flag=False", False),
        ("none=null", None),
        ("mode=fast", "fast"),
        ('text="12"', "12"),
        ("lst=[1, 2]", (1, 2)),
        ('obj={"a": [1]}', FrozenParams(a=(1,))),
        ("empty=", ""),
    ],
)
def test_method_params_are_typed(item: str, value: object) -> None:
    ((_, parsed),) = parse_method_params([item])
    assert parsed == value and type(parsed) is type(value)
    hash(parsed)  # a FitSpec holding it is a dict key


def test_method_params_sorted_and_checked() -> None:
    assert parse_method_params(["b=1", "a=2"]) == (("a", 2), ("b", 1))
    for bad, says in (("novalue", "NAME=VALUE"), ("1x=2", "NAME=VALUE"), ("a=1", "twice")):
        with pytest.raises(UsageError, match=says):
            parse_method_params(["a=0", bad] if bad == "a=1" else [bad])


# --------------------------------------------------------------------------- command line


@pytest.mark.parametrize(
    ("method", "says"),
    [
        ("nosuch.module:X", "cannot import module 'nosuch.module'"),
        ("fwmg:NotAClass", "has no attribute 'NotAClass'"),
        ("fwmg_replay_plugin:NoFit", "has no fit method"),
    ],
)
@pytest.mark.parametrize("command", ["evaluate", "fit", "render", "generate", "dataset", "paper"])
def test_bad_method_path_exits_2_naming_it(
    on_path: None,
    command: str,
    method: str,
    says: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = [command, "--task", TASK, "--method", method, "--out", str(tmp_path / "o")]
    argv += {"fit": ["--demos", str(tmp_path)], "generate": ["--demos", str(tmp_path)]}.get(
        command, []
    )
    argv += ["--n", "1"] if command == "dataset" else []
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert method in err and says in err and "Traceback" not in err


def test_method_param_the_method_does_not_take(
    on_path: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["evaluate", "--task", TASK, "--method", PLUGIN, "--out", str(tmp_path)]
    assert main([*argv, "--method-param", "nosuch=1"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "cannot be built with --method-param nosuch=1" in err and "nosuch" in err
    assert main([*argv, "--method-param", "frame=7"]) == EXIT_USAGE
    assert "frame must be 0 or 1" in capsys.readouterr().err


def test_list_shows_installed_methods(installed: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "replay" in out and "Rigid replay of the first demo" in out


# --------------------------------------------------------------------------- from the shell


@pytest.fixture(scope="module")
def train_demos(train_demos_copy: Callable[[str], Path]) -> Path:
    return train_demos_copy(TASK)


def shell(argv: list[str], *path: Path) -> subprocess.CompletedProcess[str]:
    """``python -m experiments.cli ARGV`` in a fresh process, with ``path`` on PYTHONPATH."""
    env = dict(os.environ, MUJOCO_GL="egl")
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *map(str, path)])
    return subprocess.run(
        [sys.executable, "-m", "experiments.cli", *argv],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def evaluate_argv(method: str, demos: Path, out: Path, *extra: str) -> list[str]:
    return [
        "evaluate",
        *("--task", TASK, "--method", method, "--situations", "2", "--demos", str(demos)),
        *("--out", str(out), "--no-progress", *extra),
    ]


def check_rows(out: Path, method: str, params: dict[str, object]) -> list[dict[str, object]]:
    rows = ResultsStore(out / "trials.jsonl").read()
    assert len(rows) == 2
    for r in rows:
        assert r["method"] == method
        assert r["reason"] not in ("fit_failed", "exception", "worker_error"), r
        assert r["method_import_path"] == PLUGIN
        assert r["method_version"] == "0.1.0"
        assert r["method_params"] == params
    assert (out / "evaluation.png").stat().st_size > 1000
    return rows


@pytest.mark.slow
def test_plugin_from_the_shell_in_a_process_pool(train_demos: Path, tmp_path: Path) -> None:
    done = shell(
        evaluate_argv(PLUGIN, train_demos, tmp_path, "--jobs", "2", "--method-param", "frame=1"),
        PLUGINS,
    )
    assert done.returncode == 0, done.stderr
    rows = check_rows(tmp_path, PLUGIN, {"frame": 1})
    assert len({r["worker"] for r in rows}) >= 1
    assert PLUGIN in done.stdout
    # another parameter is another trial: nothing is reused
    again = shell(
        evaluate_argv(PLUGIN, train_demos, tmp_path, "--jobs", "1", "--method-param", "frame=0"),
        PLUGINS,
    )
    assert again.returncode == 0, again.stderr
    assert "2 trials run, 0 already done" in again.stdout


@pytest.mark.slow
def test_entry_point_method_from_the_shell(train_demos: Path, tmp_path: Path) -> None:
    site = write_fake_distribution(tmp_path / "site")
    listed = shell(["list"], PLUGINS, site)
    assert listed.returncode == 0 and "replay" in listed.stdout
    done = shell(evaluate_argv("replay", train_demos, tmp_path / "o", "--jobs", "2"), PLUGINS, site)
    assert done.returncode == 0, done.stderr
    rows = ResultsStore(tmp_path / "o" / "trials.jsonl").read()
    assert {r["method"] for r in rows} == {"replay"}
    assert all(r["method_import_path"] == PLUGIN for r in rows)


@pytest.mark.slow
def test_plugin_on_a_local_dask_cluster(
    train_demos: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    distributed = pytest.importorskip("distributed")
    argv = evaluate_argv(PLUGIN, train_demos, tmp_path, "--scheduler")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:  # workers without the plug-in: a clear error, and no rows to reuse later
        done = shell([*argv, cluster.scheduler_address], PLUGINS)
    assert done.returncode == EXIT_USAGE, done.stderr
    assert "a worker cannot load the method" in done.stderr and PLUGIN in done.stderr
    assert "Traceback" not in done.stderr
    assert ResultsStore(tmp_path / "trials.jsonl").read() == []
    # the cluster's workers find the plug-in as a cluster's would: on their path (spawned
    # here, they copy this process's sys.path)
    monkeypatch.syspath_prepend(str(PLUGINS))
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        done = shell([*argv, cluster.scheduler_address], PLUGINS)
    assert done.returncode == 0, done.stderr
    check_rows(tmp_path, PLUGIN, {})


@pytest.mark.slow
def test_fit_records_the_plugin_in_the_model_file(
    on_path: None, train_demos: Path, tmp_path: Path
) -> None:
    argv = ["fit", "--task", TASK, "--method", PLUGIN, "--demos", str(train_demos)]
    assert main([*argv, "--method-param", "frame=1", "--out", str(tmp_path)]) == 0
    model = json.loads((tmp_path / "model.json").read_text())
    assert model["method"] == PLUGIN and model["params"] == {"frame": 1}
    assert model["method_origin"]["import_path"] == PLUGIN
    out = tmp_path / "traj.npz"
    assert main(["generate", "--model", str(tmp_path / "model.json"), "--out", str(out)]) == 0


def test_import_path_is_found_in_the_current_folder(monkeypatch: pytest.MonkeyPatch) -> None:
    """As the ``fwmg`` console script runs (its folder, not the current one, on sys.path)."""
    from experiments.cli import args as cliargs

    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", os.getcwd())])
    monkeypatch.chdir(PLUGINS)
    try:
        assert cliargs.resolve_method(PLUGIN) == PLUGIN
        assert sys.path[-1] == str(PLUGINS)  # last: a project's own envs/ never hides fwmg's
    finally:
        fwmg.method_plugins._LOADED.clear()
        sys.modules.pop("fwmg_replay_plugin", None)
