"""Demo datasets: resumable, atomic recording; interrupted + rerun equals uninterrupted."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from envs.expert.recording import DemoJob, RecordingError, record_dataset
from fwmg.demo_file import INDEX_FILE, DemoRecord, load_demo, load_demos, read_index, save_demo
from fwmg.frames import Frame


@dataclass(frozen=True)
class FakeSituation:
    x: float

    def to_dict(self) -> dict[str, Any]:
        return {"x": self.x, "pair": (1, 2)}


SITUATIONS = [FakeSituation(0.1 * i) for i in range(5)]
CALLS: list[int] = []


def fake_recorder(job: DemoJob, out_dir: str) -> None:
    """Stands in for the simulated expert: a random walk seeded like a real demo."""
    CALLS.append(job.index)
    rng = np.random.default_rng(job.seed_words)
    n = 30
    X = np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    record = DemoRecord(
        time=np.arange(n) * 0.01,
        tcp_positions=X,
        tcp_orientations=q,
        gripper_command=(np.arange(n) > 10).astype(float),
        gripper_width=np.full(n, 0.04),
        joint_positions=rng.normal(size=(n, 7)),
        object_poses=np.hstack([X, q]),
        frames=[
            Frame.identity(),
            Frame.from_pose([job.situation.x, 0, 0], [1, 0, 0, 0]),
            Frame.identity(),
        ],
        metadata={
            "task": job.task,
            "source": "scripted",
            "situation": job.situation.to_dict(),
            "seed": job.seed_words,
            "style": job.style,
            "created": f"call {len(CALLS)}",
        },
    )
    save_demo(Path(out_dir) / job.file_name, record)


def _record(out: Path, **kwargs: Any) -> list[dict[str, Any]]:
    return record_dataset(
        "fake_task",
        "pool",
        out,
        seed=5,
        situations=SITUATIONS,
        recorder=fake_recorder,
        **kwargs,
    )


def _dataset(out: Path) -> tuple[list[DemoRecord], dict[str, Any]]:
    return load_demos(out), read_index(out)


def _same(a: list[DemoRecord], b: list[DemoRecord]) -> bool:
    strip = lambda m: {k: v for k, v in m.items() if k != "created"}  # noqa: E731
    return len(a) == len(b) and all(
        x.arrays_equal(y) and strip(x.metadata) == strip(y.metadata) for x, y in zip(a, b)
    )


def test_interrupted_then_rerun_equals_uninterrupted(tmp_path: Path) -> None:
    full, part = tmp_path / "full", tmp_path / "part"
    _record(full)
    CALLS.clear()
    entries = _record(part, limit=2)  # the interruption: stop after two demos
    assert [e["index"] for e in entries] == [0, 1]
    assert len(read_index(part)["demos"]) == 2
    CALLS.clear()
    _record(part)
    assert CALLS == [2, 3, 4]  # finished demos are not redone
    demos_full, index_full = _dataset(full)
    demos_part, index_part = _dataset(part)
    assert _same(demos_full, demos_part)
    assert index_full == index_part
    assert sorted(p.name for p in part.iterdir()) == sorted(p.name for p in full.iterdir())


def test_rerun_replaces_a_corrupt_or_foreign_file(tmp_path: Path) -> None:
    _record(tmp_path)
    reference = load_demos(tmp_path)
    files = [tmp_path / e["file"] for e in read_index(tmp_path)["demos"]]
    files[1].write_bytes(files[1].read_bytes()[:100])  # truncated by a crash
    files[3].unlink()  # deleted
    # A valid demo file, but recorded for another situation: must not be kept.
    other = load_demo(files[4])
    save_demo(
        files[4],
        DemoRecord(
            **{k: getattr(other, k) for k in ("time", "tcp_positions", "tcp_orientations")},
            gripper_command=other.gripper_command,
            gripper_width=other.gripper_width,
            joint_positions=other.joint_positions,
            object_poses=other.object_poses,
            frames=other.frames,
            metadata={**other.metadata, "situation": {"x": 99.0}},
        ),
    )
    CALLS.clear()
    _record(tmp_path)
    assert CALLS == [1, 3, 4]
    assert _same(load_demos(tmp_path), reference)


def test_complete_dataset_rerun_records_nothing(tmp_path: Path) -> None:
    _record(tmp_path)
    before = (tmp_path / INDEX_FILE).read_text()
    CALLS.clear()
    _record(tmp_path)
    assert CALLS == []
    assert (tmp_path / INDEX_FILE).read_text() == before


def test_index_lists_demos_in_order_with_dataset_fields(tmp_path: Path) -> None:
    entries = _record(tmp_path, executor=ThreadPoolExecutor(2))
    index = json.loads((tmp_path / INDEX_FILE).read_text())
    assert index["task"] == "fake_task" and index["set"] == "pool" and index["seed"] == 5
    assert index["n_demos"] == 5
    assert [d["file"] for d in index["demos"]] == [f"fake_task_pool_{i:03d}.npz" for i in range(5)]
    assert [d["seed"] for d in index["demos"]] == [[5, i] for i in range(5)]
    assert entries == index["demos"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_unknown_set_is_rejected(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match=r"'tests'.*'train', 'validation', 'pool'"):
        record_dataset("fake_task", "tests", tmp_path, 0, situations=SITUATIONS)


# -- with the simulated expert --------------------------------------------------------------


@pytest.mark.slow
def test_record_command_resumes_with_the_real_expert(tmp_path: Path) -> None:
    import envs
    from envs.expert.recording import record_one
    from experiments.cli.entry_point import main

    args = [
        "record",
        "--task",
        "flower_in_vase",
        "--set",
        "train",
        "--out",
        str(tmp_path),
        "--seed",
        "3",
    ]
    out = tmp_path / "flower_in_vase" / "train"  # the demos layout: DEMOS/<task>/<set>
    assert main([*args, "--limit", "1"]) == 0  # interrupted after one demo
    first = out / "flower_in_vase_train_000.npz"
    before = first.read_bytes()
    assert len(read_index(out)["demos"]) == 1
    assert main(args) == 0  # the rerun completes it
    assert first.read_bytes() == before  # the finished demo was not redone
    demos = envs.load_demos(out)
    situations = envs.situation_set("flower_in_vase", "train")
    assert len(demos) == len(situations) == 2
    for demo, situation in zip(demos, situations):
        assert demo.metadata["situation"] == json.loads(json.dumps(situation.to_dict()))
        assert demo.metadata["source"] == "scripted"
    # Demo 1 is what an uninterrupted run records: it depends on (seed, index) alone.
    job = DemoJob("flower_in_vase", "train", 1, situations[1], 3)
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    record_one(job, str(fresh))
    assert load_demo(fresh / job.file_name).arrays_equal(demos[1])


def test_pool_situations_are_seeded() -> None:
    from envs.expert.recording import POOL_SIZE, dataset_situations

    a = dataset_situations("roller_on_holder", "pool", 1)
    b = dataset_situations("roller_on_holder", "pool", 1)
    assert len(a) == POOL_SIZE == 14
    assert [s.to_dict() for s in a] == [s.to_dict() for s in b]
    assert a[0].to_dict() != dataset_situations("roller_on_holder", "pool", 2)[0].to_dict()


def test_a_folder_holds_one_expert_style(tmp_path: Path) -> None:
    _record(tmp_path)
    assert read_index(tmp_path)["style"] == "direct"
    with pytest.raises(RecordingError, match=r"style 'direct'.*another folder"):
        _record(tmp_path, style="base-avoiding")
    with pytest.raises(RecordingError, match="valid styles: direct, base-avoiding"):
        _record(tmp_path / "x", style="sideways")


def test_demos_of_another_style_are_not_reused(tmp_path: Path) -> None:
    """A demo whose metadata names another style (or none, from before styles) is redone."""
    _record(tmp_path, style="base-avoiding")
    index = json.loads((tmp_path / INDEX_FILE).read_text())
    del index["style"], index["datasets"]  # an index written before styles existed
    (tmp_path / INDEX_FILE).write_text(json.dumps(index))
    CALLS.clear()
    _record(tmp_path)
    assert CALLS == [0, 1, 2, 3, 4]
    assert {d.metadata["style"] for d in load_demos(tmp_path)} == {"direct"}
