"""Fault injection: each failure of issue 14 made to happen, with what must survive it.

Every test asserts that nothing already written is lost or corrupted and, where a run is
interrupted, that the rerun completes with rows identical to a clean run (timing aside). Trials
use a fake pipeline (no simulation) except the determinism test, which runs one real trial twice.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
import warnings
from argparse import Namespace
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import experiments.executors as executors
from experiments.cli import entry_point as cli
from experiments.errors import UsageError
from experiments.results import CorruptRowWarning, ResultsLockedError, ResultsStore, without_timing
from experiments.runner import FitSpec, TrialSpec, clear_model_cache, run_trials
from fwmg.atomic_file import write_atomic, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable

try:
    import movement_primitives  # noqa: F401

    HAS_DMP = True
except ImportError:
    HAS_DMP = False
needs_dmp = pytest.mark.skipif(not HAS_DMP, reason="--method dmp needs the 'dmp' extra")


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}


# -- a fake pipeline whose outcome depends on the demo contents and the situation -----------


def write_demo(path: Path, value: float) -> str:
    np.savez(path, x=np.full(4, value))
    return str(path)


@dataclass(frozen=True)
class DataPipeline:
    """Success iff mean(demo x) + situation x > 1; optional faults by situation index."""

    kill_on: int = -1
    marker: str = ""
    sleep_s: float = 0.0

    def fit(self, spec: FitSpec) -> float:
        return float(np.mean([np.load(d)["x"].mean() for d in spec.demos]))

    def trial(self, model: float, spec: TrialSpec) -> dict[str, Any]:
        if spec.situation == self.kill_on and not os.path.exists(self.marker):
            Path(self.marker).write_text("killed once")
            os.kill(os.getpid(), signal.SIGKILL)  # the worker dies mid-trial
        if self.sleep_s:
            time.sleep(self.sleep_s)
        score = model + spec.situation_params["x"]
        return {"success": score > 1.0, "reason": None, "dtw": score, "sim_time_s": 1.0}


def make_specs(demos: list[str], n: int = 4, xs: list[float] | None = None) -> list[TrialSpec]:
    xs = xs if xs is not None else [0.1 * i for i in range(n)]
    fit = FitSpec(task="t", method="m", demos=tuple(demos), seed=0)
    return [
        TrialSpec("t", "m", "sampled", i, 0, fit, situation_params={"x": xs[i]}) for i in range(n)
    ]


@pytest.fixture
def demos(tmp_path: Path) -> list[str]:
    clear_model_cache()
    return [write_demo(tmp_path / "a.npz", 0.5), write_demo(tmp_path / "b.npz", 0.7)]


def clean_rows(specs: list[TrialSpec], where: Path, pipeline: Any = None) -> list[dict[str, Any]]:
    clear_model_cache()
    report = run_trials(specs, pipeline or DataPipeline(), ResultsStore(where), progress=False)
    clear_model_cache()
    return [without_timing(r) for r in report.rows]


def stored(path: Path) -> list[dict[str, Any]]:
    return [without_timing(r) for r in ResultsStore(path).read()]


# -- case 1: stale results -------------------------------------------------------------------


def test_case1_rows_of_other_demos_settings_or_situations_are_not_reused(
    tmp_path: Path, demos: list[str]
) -> None:
    store = ResultsStore(tmp_path / "trials.jsonl")
    first = run_trials(make_specs(demos), DataPipeline(), store, progress=False)
    assert first.new == 4
    write_demo(Path(demos[0]), 0.9)  # other training data under the same file name
    clear_model_cache()
    changed = run_trials(make_specs(demos), DataPipeline(), store, progress=False)
    assert changed.new == 4 and changed.skipped == 0
    assert [r["dtw"] for r in changed.rows] != [r["dtw"] for r in first.rows]
    clear_model_cache()
    moved = run_trials(
        make_specs(demos, xs=[0.0, 0.1, 0.2, 5.0]), DataPipeline(), store, progress=False
    )
    assert moved.new == 1  # only situation 3's content changed
    spec = make_specs(demos)[0]
    tuned = TrialSpec(
        **{**spec.__dict__, "fit": FitSpec("t", "m", spec.fit.demos, 0, (("n_basis", 7),))}
    )
    assert tuned.key != spec.key
    write_demo(Path(demos[0]), 0.5)  # back to the first data: its rows are reused exactly
    clear_model_cache()
    again = run_trials(make_specs(demos), DataPipeline(), store, progress=False)
    assert again.new == 0 and [without_timing(r) for r in again.rows] == [
        without_timing(r) for r in first.rows
    ]


def test_case1_demo_digest_ignores_recording_time_only(tmp_path: Path) -> None:
    from experiments.identity import demo_digest

    def save(path: Path, created: str, x: float) -> Path:
        meta = json.dumps({"task": "t", "created": created})
        np.savez(path, x=np.full(3, x), metadata=np.array([meta]))
        return path

    a = demo_digest(save(tmp_path / "a.npz", "2020", 1.0))
    b = demo_digest(save(tmp_path / "b.npz", "2026", 1.0))
    c = demo_digest(save(tmp_path / "c.npz", "2020", 2.0))
    assert a == b and a != c


# -- case 2: lost demos ----------------------------------------------------------------------


def _fake_record(out: Path, task: str, seed: int = 5, **kwargs: Any) -> list[dict[str, Any]]:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_recording import SITUATIONS, fake_recorder

    from envs.expert.recording import record_dataset

    return record_dataset(
        task, "pool", out, seed=seed, situations=SITUATIONS, recorder=fake_recorder, **kwargs
    )


def _fake_record_set(out: Path, task: str, set_name: str) -> None:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_recording import SITUATIONS, fake_recorder

    from envs.expert.recording import record_dataset

    record_dataset(task, set_name, out, 5, situations=SITUATIONS, recorder=fake_recorder)


def _files(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.glob("*.npz"))}


def test_case2_record_merges_other_tasks_and_sets_into_the_index(tmp_path: Path) -> None:
    from experiments.cli.args import resolve_demo_folder
    from fwmg.demo_file import read_index

    _fake_record(tmp_path, "flower_in_vase")
    flower = _files(tmp_path)
    _fake_record(tmp_path, "roller_on_holder")
    _fake_record_set(tmp_path, "roller_on_holder", "train")
    index = read_index(tmp_path)
    assert sorted(index["datasets"]) == [
        "flower_in_vase/pool",
        "roller_on_holder/pool",
        "roller_on_holder/train",
    ]
    assert {e["file"] for e in index["demos"]} == set(_files(tmp_path))
    assert {k: v for k, v in _files(tmp_path).items() if k in flower} == flower
    got = resolve_demo_folder(tmp_path, "flower_in_vase", "pool")
    assert [Path(f).name for f in got] == sorted(flower)
    with pytest.raises(UsageError, match="from the sets pool, train"):
        resolve_demo_folder(tmp_path, "roller_on_holder", "validation")


def test_case2_another_seed_or_style_is_refused_naming_overwrite(tmp_path: Path) -> None:
    from envs.expert.recording import RecordingError
    from fwmg.demo_file import read_index

    _fake_record(tmp_path, "flower_in_vase", seed=0)
    _fake_record_set(tmp_path, "roller_on_holder", "train")
    before = _files(tmp_path)
    with pytest.raises(RecordingError, match=r"recorded with seed 0.*--overwrite"):
        _fake_record(tmp_path, "flower_in_vase", seed=1)
    with pytest.raises(RecordingError, match=r"expert style 'direct'.*--overwrite"):
        _fake_record(tmp_path, "flower_in_vase", seed=0, style="base-avoiding")
    with pytest.raises(RecordingError, match="a folder holds one style"):
        _fake_record(tmp_path, "flower_in_vase", seed=0, style="base-avoiding", overwrite=True)
    assert _files(tmp_path) == before  # nothing replaced
    _fake_record(tmp_path, "flower_in_vase", seed=1, overwrite=True)
    index = read_index(tmp_path)
    assert index["datasets"]["flower_in_vase/pool"]["seed"] == 1
    assert {e["seed"][0] for e in index["demos"] if e["task"] == "flower_in_vase"} == {1}
    roller = {k: v for k, v in before.items() if k.startswith("roller")}
    assert {k: v for k, v in _files(tmp_path).items() if k.startswith("roller")} == roller


# -- case 3: messages instead of tracebacks --------------------------------------------------


def _main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    rc = cli.main(argv)
    return rc, capsys.readouterr().err


def test_case3_record_out_is_a_file_or_unwritable(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    rc, err = _main(
        ["record", "--task", "flower_in_vase", "--set", "train", "--out", str(a_file)], capsys
    )
    assert rc == 2 and "is a file, not a folder" in err
    rc, err = _main(
        ["record", "--task", "flower_in_vase", "--set", "train", "--out", "/sys/fwmg-x"], capsys
    )
    assert rc == 2 and "not a writable folder" in err and "Traceback" not in err


@pytest.mark.serial
@pytest.mark.parametrize(
    ("address", "expected"),
    [("nonsense:///x", "unknown protocol"), ("tcp://127.0.0.1:1", "cannot reach a Dask scheduler")],
)
def test_case3_bad_scheduler(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    address: str,
    expected: str,
) -> None:
    pytest.importorskip("distributed")
    monkeypatch.setattr(executors, "DASK_CONNECT_TIMEOUT_S", 1.0)
    t0 = time.perf_counter()
    argv = ["evaluate", "--task", "flower_in_vase", "--method", "fwmg", "--situations", "1"]
    rc, err = _main([*argv, "--out", str(tmp_path), "--scheduler", address], capsys)
    assert rc == 2 and expected in err
    assert time.perf_counter() - t0 < 20


MODEL_BASE = {"format": "fwmg-fitted-model", "version": 2, "task": "flower_in_vase",
              "method": "fwmg", "demos": ["a.npz"], "demo_sha256": ["0" * 64],
              "demo_files": [""], "seed": 0}  # fmt: skip


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"demo_sha256": None}, "missing demo_sha256"),
        ({"method": "magic"}, "unknown method 'magic'; valid methods are fwmg"),
        ({"seed": "x"}, "'seed' must be an integer"),
    ],
)
def test_case3_bad_model_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict[str, Any], expected: str
) -> None:
    from experiments.models import _content_digest

    model = {k: v for k, v in {**MODEL_BASE, **change}.items() if v is not None}
    model["content_sha256"] = _content_digest(model)  # intact file, incomplete description
    (tmp_path / "model.json").write_text(json.dumps(model))
    rc, err = _main(
        ["generate", "--model", str(tmp_path / "model.json"), "--out", str(tmp_path / "g")], capsys
    )
    assert rc == 2 and expected in err, err


# -- case 4: Ctrl-C --------------------------------------------------------------------------


@pytest.mark.serial
def test_case4_ctrl_c_says_how_to_resume_and_exits_130(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import experiments.pipeline as pipeline

    def interrupted(*args: Any, **kwargs: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "prepare_demos", interrupted)
    rc, err = _main(
        ["evaluate", "--task", "flower_in_vase", "--out", str(tmp_path), "--jobs", "1"], capsys
    )
    assert rc == 130
    assert "interrupted" in err and "same command again to resume" in err
    assert "Traceback" not in err


RUN_SCRIPT = textwrap.dedent(
    """
    import signal
    import sys
    from pathlib import Path
    # Ctrl-C as in a terminal, even when the test itself was started in the background (a
    # non-interactive shell starts background jobs with SIGINT ignored, which children inherit).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.path.insert(0, {tests!r})
    from test_faults import DataPipeline, make_specs
    from experiments.results import ResultsStore
    from experiments.runner import run_trials
    specs = make_specs({demos!r}, n=8)
    try:
        run_trials(specs, DataPipeline(sleep_s={sleep}), ResultsStore({out!r}), jobs=2,
                   progress=False)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        sys.exit(130)
    """
)


@pytest.mark.serial
def test_ctrl_c_in_a_pool_run_stops_at_once_and_the_rerun_completes(
    tmp_path: Path, demos: list[str]
) -> None:
    out = tmp_path / "trials.jsonl"
    script = RUN_SCRIPT.format(tests=str(ROOT / "tests"), demos=demos, sleep=1.5, out=str(out))
    proc = subprocess.Popen(
        [PYTHON, "-c", script], env=_env(), stderr=subprocess.PIPE, text=True, cwd=tmp_path
    )
    deadline = time.time() + 300  # generous: a loaded 2-core machine took over 60 s for 2 rows
    # two distinct stored rows (the store's own reading: a line count can see a row twice)
    while time.time() < deadline and not (out.exists() and len(stored(out)) >= 2):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    t0 = time.time()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and time.time() - t0 < 5, err
    assert "Traceback" not in err  # the workers ignore SIGINT: no tracebacks from them either
    partial = stored(out)
    assert 2 <= len(partial) < 8
    clear_model_cache()
    report = run_trials(make_specs(demos, n=8), DataPipeline(), ResultsStore(out), progress=False)
    assert report.skipped == len(partial)
    assert [without_timing(r) for r in report.rows] == clean_rows(
        make_specs(demos, n=8), tmp_path / "clean.jsonl"
    )


# -- case 5: a corrupted line ----------------------------------------------------------------


def test_case5_corrupted_line_reported_kept_aside_and_rerun(
    tmp_path: Path, demos: list[str]
) -> None:
    path = tmp_path / "trials.jsonl"
    specs = make_specs(demos)
    run_trials(specs, DataPipeline(), ResultsStore(path), progress=False)
    lines = path.read_text().splitlines(keepends=True)
    lines[1] = lines[1][:20] + "\x00garbage" + lines[1][30:]
    path.write_text("".join(lines))
    with pytest.warns(CorruptRowWarning, match="line 2 is not a valid row"):
        assert len(ResultsStore(path).read()) == 3  # readers report it too
    clear_model_cache()
    with pytest.warns(
        CorruptRowWarning, match=r"line 2 .*kept it aside in .*trials\.jsonl\.corrupt"
    ):
        report = run_trials(specs, DataPipeline(), ResultsStore(path), progress=False)
    assert report.new == 1
    aside = [json.loads(x) for x in (tmp_path / "trials.jsonl.corrupt").read_text().splitlines()]
    assert aside[0]["line"] == 2 and aside[0]["text"] == lines[1].rstrip("\n")
    assert sorted(stored(path), key=lambda r: r["situation"]) == clean_rows(
        specs, tmp_path / "clean.jsonl"
    )


# -- case 6: file modes ----------------------------------------------------------------------


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_case6_atomic_files_respect_the_umask(tmp_path: Path, umask: int) -> None:
    old = os.umask(umask)
    try:
        write_text_atomic(tmp_path / "a.json", "{}")
        with open(tmp_path / "plain", "w") as fh:
            fh.write("{}")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a.json").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain").stat().st_mode) == 0o666 & ~umask
    (tmp_path / "a.json").chmod(0o640)
    write_text_atomic(tmp_path / "a.json", "{1}")
    assert stat.S_IMODE((tmp_path / "a.json").stat().st_mode) == 0o640  # as open("w") keeps it


# -- case 7: small ones ----------------------------------------------------------------------


def test_case7_weights_refuse_progress_outside_unit_interval() -> None:
    from fwmg import FrameWeightedGenerator, FwmgError, make_synthetic_demos

    model = FrameWeightedGenerator().fit(
        make_synthetic_demos(3, np.random.default_rng(0), n_points=60)
    )
    inside = model.f2_relevance(np.linspace(0, 1, 5))
    assert np.allclose(model.f2_relevance([0.0, 1.0 + 1e-12]), inside[[0, -1]])
    for d in (-1.0, 1.5, float("nan")):
        with pytest.raises(FwmgError, match=r"progress must be in \[0, 1\]"):
            model.f2_relevance(d)


def test_case7_tpgmm_warns_on_a_single_demo() -> None:
    from fwmg import TPGMM, SingleDemoWarning, make_synthetic_demos

    demos = make_synthetic_demos(3, np.random.default_rng(0), n_points=60)
    with pytest.warns(SingleDemoWarning, match="single demonstration"):
        TPGMM(n_components=3).fit(demos[:1])
    with warnings.catch_warnings():
        warnings.simplefilter("error", SingleDemoWarning)
        TPGMM(n_components=3).fit(demos[:2])
        TPGMM(n_components="auto").fit(demos[:2])  # its folds train on one demo, silently


@needs_dmp
def test_case7_render_with_demos_creates_no_results_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from experiments.cli.commands.render import trial_spec_from_args

    demo_dir = tmp_path / "D"
    demo_dir.mkdir()
    sys.path.insert(0, str(ROOT / "tests"))
    from test_recording import SITUATIONS, fake_recorder

    from envs.expert.recording import DemoJob

    for i in range(2):
        fake_recorder(DemoJob("flower_in_vase", "train", i, SITUATIONS[i], 0), str(demo_dir))
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    args = Namespace(
        task="flower_in_vase", method="dmp", situations="random20", index=0,
        demos=str(demo_dir), demos_cache="results", seed=0,
        orientation="paced-slerp", reference="feasible",
    )  # fmt: skip
    spec = trial_spec_from_args(args)
    assert spec.situation == 0 and not (cwd / "results").exists()


# -- the rest of the fault-injection suite ---------------------------------------------------


@pytest.mark.serial
def test_pool_worker_killed_mid_trial_is_rerun(tmp_path: Path, demos: list[str]) -> None:
    specs = make_specs(demos, n=6)
    pipeline = DataPipeline(kill_on=2, marker=str(tmp_path / "killed"))
    report = run_trials(
        specs, pipeline, ResultsStore(tmp_path / "trials.jsonl"), jobs=2, progress=False
    )
    assert (tmp_path / "killed").exists()  # a worker did die
    assert [without_timing(r) for r in report.rows] == clean_rows(specs, tmp_path / "clean.jsonl")


def test_write_failing_half_way_loses_nothing(
    tmp_path: Path, demos: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "trials.jsonl"
    specs = make_specs(demos, n=5)
    real_write = os.write
    calls = {"n": 0}

    def disk_full_on_third(fd: int, data: Any) -> int:
        if os.fstat(fd).st_ino == path.stat().st_ino:
            calls["n"] += 1
            if calls["n"] == 3:
                real_write(fd, bytes(data[: len(data) // 2]))
                raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    monkeypatch.setattr(os, "write", disk_full_on_third)
    with pytest.raises(OSError, match="No space left"):
        run_trials(specs, DataPipeline(), ResultsStore(path), progress=False)
    monkeypatch.setattr(os, "write", real_write)
    assert path.read_bytes().endswith(b"\n") and len(stored(path)) == 2  # cut back, intact
    clear_model_cache()
    report = run_trials(specs, DataPipeline(), ResultsStore(path), progress=False)
    assert report.new == 3
    assert [without_timing(r) for r in report.rows] == clean_rows(specs, tmp_path / "clean.jsonl")


def test_atomic_write_failing_half_way_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "table.md"
    target.write_text("old table\n")

    def half(f: Any) -> None:
        f.write(b"new ta")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError):
        write_atomic(target, half)
    assert target.read_text() == "old table\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]  # no temp file left


def test_demo_changed_between_fit_and_generate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A model file carries its demos (portable models): the demo folder changing after the fit
    cannot change what it generates (the move test of test_cli checks the trajectory); an
    embedded demo that no longer matches its digest is refused."""
    import base64

    from experiments.models import _content_digest, sha256

    demo = tmp_path / "d.npz"
    write_demo(demo, 1.0)
    digest = sha256(demo)
    write_demo(demo, 2.0)  # the bytes embedded are not the ones the digest was taken of
    model = {
        **MODEL_BASE,
        "demos": ["d.npz"],
        "demo_sha256": [digest],
        "demo_files": [base64.b64encode(demo.read_bytes()).decode()],
    }
    model["content_sha256"] = _content_digest(model)
    (tmp_path / "model.json").write_text(json.dumps(model))
    demo.unlink()
    rc, err = _main(
        ["generate", "--model", str(tmp_path / "model.json"), "--out", str(tmp_path / "g")], capsys
    )
    assert rc == 2 and "embedded demo d.npz is corrupted" in err


def test_truncated_model_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = json.dumps(MODEL_BASE, indent=2)
    (tmp_path / "model.json").write_text(text[: len(text) // 2])
    rc, err = _main(
        ["generate", "--model", str(tmp_path / "model.json"), "--out", str(tmp_path / "g")], capsys
    )
    assert rc == 2 and "not a valid model file" in err and "Traceback" not in err


APPEND_SCRIPT = textwrap.dedent(
    """
    import sys
    from experiments.results import ResultsStore
    store = ResultsStore(sys.argv[1], key=None)
    pad = "x" * 5000  # long lines: a write of this size is not atomic by itself
    for i in range(150):
        store.append({{"writer": {w}, "i": i, "pad": pad}})
    """
)


@pytest.mark.serial
def test_concurrent_writers_never_interleave(tmp_path: Path) -> None:
    path = tmp_path / "rows.jsonl"
    procs = [
        subprocess.Popen([PYTHON, "-c", APPEND_SCRIPT.format(w=w), str(path)], env=_env())
        for w in range(3)
    ]
    assert all(p.wait(timeout=120) == 0 for p in procs)
    lines = path.read_text().splitlines()
    rows = [json.loads(x) for x in lines]  # every line is one whole row
    assert sorted((r["writer"], r["i"]) for r in rows) == [
        (w, i) for w in range(3) for i in range(150)
    ]


def test_second_run_on_the_same_store_is_refused(tmp_path: Path, demos: list[str]) -> None:
    store = ResultsStore(tmp_path / "trials.jsonl")
    with store.lock():
        with pytest.raises(
            ResultsLockedError, match=rf"another fwmg run \(pid {os.getpid()}\).*another --out"
        ):
            run_trials(make_specs(demos), DataPipeline(), ResultsStore(store.path), progress=False)
    assert run_trials(make_specs(demos), DataPipeline(), store, progress=False).new == 4


# -- determinism -----------------------------------------------------------------------------


def _demo_content(folder: Path) -> dict[str, Any]:
    from fwmg import load_demo

    out = {}
    for p in sorted(folder.rglob("*.npz")):
        rec = load_demo(p)
        meta = {k: v for k, v in rec.metadata.items() if k != "created"}
        arrays = {
            k: getattr(rec, k).tobytes() for k in ("time", "tcp_positions", "joint_positions")
        }
        out[str(p.relative_to(folder))] = (json.dumps(meta, sort_keys=True), arrays)
    return out


@needs_dmp
def test_same_command_twice_gives_identical_rows_tables_and_demos(tmp_path: Path) -> None:
    argv = ["evaluate", "--task", "roller_on_holder", "--method", "dmp", "--situations", "1",
            "--jobs", "1", "--no-progress"]  # fmt: skip
    for run in ("a", "b"):
        subprocess.run(
            [PYTHON, "-m", "experiments.cli", *argv, "--out", str(tmp_path / run)],
            env=_env(), check=True, capture_output=True, cwd=ROOT,
        )  # fmt: skip
    a, b = tmp_path / "a", tmp_path / "b"
    assert stored(a / "trials.jsonl") == stored(b / "trials.jsonl")
    assert (a / "evaluation.csv").read_text() == (b / "evaluation.csv").read_text()
    assert (a / "evaluation.md").read_text() == (b / "evaluation.md").read_text()
    assert _demo_content(a / "demos") == _demo_content(b / "demos") != {}


@pytest.mark.serial
def test_pool_workers_exit_when_the_parent_is_killed(tmp_path: Path) -> None:
    """SIGKILL of the parent (no chance to clean up) must not leave workers computing."""
    script = tmp_path / "parent.py"
    script.write_text(
        "import os, time\n"
        "from experiments.runner import make_process_pool\n"
        "if __name__ == '__main__':\n"
        "    pool = make_process_pool(1)\n"
        "    print(pool.submit(os.getpid).result(), flush=True)\n"
        "    time.sleep(60)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    parent = subprocess.Popen(
        [sys.executable, str(script)], stdout=subprocess.PIPE, text=True, env=env
    )
    assert parent.stdout is not None
    worker = int(parent.stdout.readline())
    os.kill(worker, 0)  # alive
    parent.kill()
    parent.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{worker}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (FileNotFoundError, ProcessLookupError):
            return
        if state == "Z":  # exited; a zombie until whoever adopted it reaps it
            return
        time.sleep(0.2)
    os.kill(worker, signal.SIGKILL)
    pytest.fail("the pool worker outlived its killed parent by 10 s")
