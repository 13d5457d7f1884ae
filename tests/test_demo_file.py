"""Demo file schema: round trip, atomic writes, and a clear error for every kind of bad file."""

from __future__ import annotations

import ast
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import fwmg
from fwmg.demo_file import (
    ARRAY_KEYS,
    FILE_KEYS,
    INDEX_FILE,
    DemoRecord,
    load_demo,
    load_demos,
    read_index,
    save_demo,
    write_index,
)
from fwmg.errors import DemoFileError


def _quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = Rotation.random(n, random_state=np.random.RandomState(rng.integers(2**31))).as_quat()
    return q[:, [3, 0, 1, 2]]


def make_record(rng: np.random.Generator, n: int = 50) -> DemoRecord:
    """A synthetic demo with a gripper close at 1/3 and an opening near the end."""
    t = np.linspace(0.0, 5.0, n)
    gripper = np.zeros(n)
    gripper[n // 3 : n - 5] = 1.0
    positions = np.cumsum(rng.normal(0.0, 0.01, (n, 3)), axis=0) + np.array([0.5, 0.0, 0.3])
    return DemoRecord(
        time=t,
        tcp_positions=positions,
        tcp_orientations=_quats(rng, n),
        gripper_command=gripper,
        gripper_width=0.08 * (1.0 - gripper) + 0.02 * gripper,
        joint_positions=rng.uniform(-1.0, 1.0, (n, 7)),
        object_poses=np.hstack([positions - [0.0, 0.0, 0.1], _quats(rng, n)]),
        frames=[
            fwmg.Frame.from_pose(positions[0], _quats(rng, 1)[0]),
            fwmg.Frame.from_pose([0.5, 0.2, 0.0], [np.cos(0.3), 0.0, 0.0, np.sin(0.3)]),
            fwmg.Frame.from_pose([0.2, -0.6, 0.3], _quats(rng, 1)[0]),
        ],
        metadata={"task": "flower_in_vase", "source": "scripted", "seed": 3, "situation": {"x": 1}},
    )


@pytest.fixture
def record() -> DemoRecord:
    return make_record(np.random.default_rng(0))


@pytest.fixture
def saved(tmp_path: Path, record: DemoRecord) -> Path:
    return save_demo(tmp_path / "demo.npz", record)


def _rewrite(path: Path, **changes: Any) -> None:
    """Rewrite the demo file at ``path`` with some keys replaced (None deletes a key)."""
    with np.load(path, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    for k, v in changes.items():
        if v is None:
            del data[k]
        else:
            data[k] = v
    np.savez(path, **data)


def test_round_trip_preserves_every_array_exactly(saved: Path, record: DemoRecord) -> None:
    loaded = load_demo(saved)
    for k in ARRAY_KEYS:
        np.testing.assert_array_equal(getattr(loaded, k), getattr(record, k), err_msg=k)
    for a, b in zip(loaded.frames, record.frames, strict=True):
        np.testing.assert_array_equal(a.as_matrix(), b.as_matrix())
    assert loaded.metadata == record.metadata
    assert loaded.arrays_equal(record)


def test_round_trip_to_demonstration(saved: Path, record: DemoRecord) -> None:
    demo = load_demo(saved).to_demonstration()
    assert isinstance(demo, fwmg.Demonstration)
    np.testing.assert_array_equal(demo.positions, record.tcp_positions)
    np.testing.assert_array_equal(demo.gripper, record.gripper_command)
    np.testing.assert_array_equal(demo.time, record.time)
    # Demonstration renormalises quaternions: equal to rounding.
    np.testing.assert_allclose(demo.orientations, record.tcp_orientations, rtol=0, atol=1e-15)
    assert demo.n_frames == 3
    assert all(f.allclose(g, atol=0) for f, g in zip(demo.frames, record.frames, strict=True))
    assert demo.metadata["task"] == "flower_in_vase"


def test_segments_at_gripper_events(saved: Path) -> None:
    split = getattr(fwmg, "split_at_gripper_events", None)
    if split is None:
        pytest.skip("fwmg.split_at_gripper_events (stream A) not available yet")
    demo = load_demo(saved).to_demonstration()
    reach, transport = split(demo, segment_frames=((0, 1), (1, 2)))[:2]
    close = int(np.flatnonzero(np.diff(demo.gripper) > 0.5)[0]) + 1
    opening = int(np.flatnonzero(np.diff(demo.gripper) < -0.5)[0]) + 1
    assert reach.frames[0].allclose(demo.frames[0]) and reach.frames[1].allclose(demo.frames[1])
    assert transport.frames[0].allclose(demo.frames[1])
    assert transport.frames[1].allclose(demo.frames[2])
    np.testing.assert_array_equal(reach.positions[0], demo.positions[0])
    assert abs(len(reach) - close) <= 1
    assert abs(len(transport) - (opening - close)) <= 2
    assert np.all(transport.gripper[1:-1] == 1.0)


def test_file_is_plain_npz_without_pickles(saved: Path) -> None:
    with np.load(saved, allow_pickle=False) as npz:
        assert set(npz.files) == set(FILE_KEYS)
        assert int(npz["schema_version"]) == fwmg.SCHEMA_VERSION
        assert npz["frames"].shape == (3, 4, 4)
        assert json.loads(str(npz["metadata"][0]))["source"] == "scripted"
        for k in npz.files:
            assert npz[k].dtype != object


def test_save_is_atomic_and_leaves_no_temp_files(tmp_path: Path, record: DemoRecord) -> None:
    path = tmp_path / "sub" / "d.npz"
    save_demo(path, record)
    save_demo(path, record)  # overwrite in place
    assert sorted(p.name for p in path.parent.iterdir()) == ["d.npz"]


def test_failed_save_keeps_the_old_file(tmp_path: Path, record: DemoRecord, monkeypatch) -> None:
    path = save_demo(tmp_path / "d.npz", record)
    before = path.read_bytes()

    def boom(*args: Any, **kwargs: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(OSError, match="disk full"):
        save_demo(path, record)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.npz"]


def test_rejects_truncated_file(saved: Path) -> None:
    data = saved.read_bytes()
    saved.write_bytes(data[: len(data) // 2])
    with pytest.raises(DemoFileError, match=r"demo\.npz.*truncated or corrupt"):
        load_demo(saved)


def test_rejects_not_npz(tmp_path: Path) -> None:
    path = tmp_path / "notes.npz"
    path.write_text("time,x,y,z\n0,1,2,3\n")
    with pytest.raises(DemoFileError, match=r"notes\.npz.*not an \.npz"):
        load_demo(path)
    npy = tmp_path / "array.npz"
    np.save(npy.open("wb"), np.zeros(3))
    with pytest.raises(DemoFileError, match=r"array\.npz.*not an \.npz"):
        load_demo(npy)


def test_rejects_zip_that_is_not_a_demo(tmp_path: Path) -> None:
    path = tmp_path / "other.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("readme.txt", "hello")
    with pytest.raises(DemoFileError, match=r"other\.npz.*missing keys"):
        load_demo(path)


def test_rejects_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DemoFileError, match=r"nope\.npz.*no such"):
        load_demo(tmp_path / "nope.npz")


def test_rejects_wrong_schema_version(saved: Path) -> None:
    _rewrite(saved, schema_version=np.array(99))
    with pytest.raises(DemoFileError, match=r"demo\.npz.*schema version 99.*version 1"):
        load_demo(saved)


@pytest.mark.parametrize("key", ["tcp_positions", "frames", "metadata", "schema_version"])
def test_rejects_missing_keys(saved: Path, key: str) -> None:
    _rewrite(saved, **{key: None})
    with pytest.raises(DemoFileError, match=rf"demo\.npz.*missing keys \['{key}'\]"):
        load_demo(saved)


@pytest.mark.parametrize("key", ["time", "tcp_positions", "joint_positions", "object_poses"])
def test_rejects_nan(saved: Path, record: DemoRecord, key: str) -> None:
    bad = np.array(getattr(record, key))
    bad[3] = np.nan
    _rewrite(saved, **{key: bad})
    with pytest.raises(DemoFileError, match=rf"demo\.npz.*{key}.*NaN"):
        load_demo(saved)


def test_rejects_mismatched_lengths(saved: Path, record: DemoRecord) -> None:
    _rewrite(saved, gripper_width=record.gripper_width[:-1])
    with pytest.raises(DemoFileError, match=r"demo\.npz.*same length.*gripper_width=49"):
        load_demo(saved)


def test_rejects_wrong_shapes(saved: Path, record: DemoRecord) -> None:
    _rewrite(saved, joint_positions=record.joint_positions[:, :6])
    with pytest.raises(DemoFileError, match=r"demo\.npz.*joint_positions must have shape \(T, 7\)"):
        load_demo(saved)


def test_rejects_bad_frames(saved: Path) -> None:
    frames = np.stack([np.eye(4)] * 3)
    frames[2, :3, :3] = np.diag([1.0, 1.0, -1.0])
    _rewrite(saved, frames=frames)
    with pytest.raises(DemoFileError, match=r"demo\.npz.*frame 'target' is invalid.*determinant"):
        load_demo(saved)
    _rewrite(saved, frames=np.stack([np.eye(4)] * 2))
    with pytest.raises(DemoFileError, match=r"demo\.npz.*frames must have shape \(3, 4, 4\)"):
        load_demo(saved)


def test_rejects_bad_metadata(saved: Path) -> None:
    _rewrite(saved, metadata=np.array(['{"task": "x", "source": "dream"}']))
    with pytest.raises(DemoFileError, match=r"demo\.npz.*source.*'scripted', 'teleop'"):
        load_demo(saved)
    _rewrite(saved, metadata=np.array(["{not json"]))
    with pytest.raises(DemoFileError, match=r"demo\.npz.*metadata is not valid JSON"):
        load_demo(saved)


def test_rejects_non_unit_quaternions(record: DemoRecord) -> None:
    q = np.array(record.tcp_orientations)
    q[5] *= 2.0
    with pytest.raises(DemoFileError, match="tcp_orientations must be unit quaternions"):
        DemoRecord(**{**_fields(record), "tcp_orientations": q})


def test_record_arrays_are_read_only(record: DemoRecord) -> None:
    with pytest.raises(ValueError):
        record.tcp_positions[0, 0] = 1.0


def _fields(record: DemoRecord) -> dict[str, Any]:
    return {
        **{k: getattr(record, k) for k in ARRAY_KEYS},
        "frames": record.frames,
        "metadata": record.metadata,
    }


def test_index_round_trip_and_load_demos(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    records = [make_record(rng, n=20 + i) for i in range(3)]
    entries = [
        {"file": save_demo(tmp_path / f"demo_{i:03d}.npz", r).name} for i, r in enumerate(records)
    ]
    write_index(tmp_path, entries, task="flower_in_vase", set="train")
    assert read_index(tmp_path)["task"] == "flower_in_vase"
    loaded = fwmg.load_demos(tmp_path)
    assert [len(r) for r in loaded] == [20, 21, 22]
    assert all(a.arrays_equal(b) for a, b in zip(loaded, records, strict=True))
    assert sorted(p.name for p in tmp_path.iterdir()) == [*(e["file"] for e in entries), INDEX_FILE]


def test_load_demos_names_the_problem(tmp_path: Path) -> None:
    with pytest.raises(DemoFileError, match=r"index\.json.*no dataset index"):
        load_demos(tmp_path)
    write_index(tmp_path, [{"file": "gone.npz"}])
    with pytest.raises(DemoFileError, match=r"gone\.npz.*no such demo file"):
        load_demos(tmp_path)


def test_demo_file_module_is_pure_numpy() -> None:
    source = Path(fwmg.demo_file.__file__).read_text()
    imported = {
        (node.module or "").split(".")[0]
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.ImportFrom)
    } | {
        alias.name.split(".")[0]
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.Import)
        for alias in node.names
    }
    assert not imported & {"mujoco", "dm_control", "mink", "envs"}
