"""When a recorded demo's object entered the target (envs.sim.demo_events), against a brute-force
reading of the recorded poses, and the records it cannot tell."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import ExpertRun, TrainDemos
from scipy.spatial.transform import Rotation

import fwmg
from envs.moving_sets import moving_situation_set
from envs.sim.demo_events import recorded_place_time
from envs.sim.success import LIFT_CLEARANCE
from envs.tasks.roller_on_holder import default_config
from experiments.demos import demo_place_time

TASK = "roller_on_holder"


@pytest.fixture(scope="module")
def demo_files(train_demos_copy: TrainDemos) -> list[Path]:
    return sorted((train_demos_copy(TASK) / TASK / "train").glob("*.npz"))


def _lower_end_heights(record: fwmg.DemoRecord, frame: fwmg.Frame) -> np.ndarray:
    """(T,) the height of the roller's lower end face's centre along ``frame``'s axis, from
    the recorded poses (the roller's axis is its body z)."""
    half = default_config().roller_length / 2
    pos = record.object_poses[:, :3]
    axis = Rotation.from_quat(record.object_poses[:, [4, 5, 6, 3]]).as_matrix()[:, :, 2]
    ends = np.stack([pos + half * axis, pos - half * axis], axis=1)  # (T, 2, 3)
    z = (ends - frame.b) @ frame.A[:, 2]
    return np.asarray(z.min(axis=1))


def test_the_place_time_is_the_first_entry_after_lift_off(demo_files: list[Path]) -> None:
    """Brute force: the first sample after the close with the lower end 5 mm above the source's
    rod tip (lift-off), then the first after it within 5 mm of the target's rod tip."""
    assert len(demo_files) == 2
    for path in demo_files:
        record = fwmg.load_demo(path)
        source, target = record.frames[1], record.frames[2]
        closed = int(np.flatnonzero(record.gripper_command > 0.5)[0])
        above_source = _lower_end_heights(record, source) > LIFT_CLEARANCE
        lift = closed + int(np.argmax(above_source[closed:]))
        entered = _lower_end_heights(record, target) <= LIFT_CLEARANCE
        entry = lift + 1 + int(np.argmax(entered[lift + 1 :]))
        assert entered[entry]
        t = recorded_place_time(record)
        assert t == record.time[entry]
        release = float(record.metadata["expert"]["events"][1])
        assert record.time[closed] < t < release
        assert demo_place_time(str(path)) == t


def test_the_place_time_is_the_trials_own_to_within_a_tick(expert_run: ExpertRun) -> None:
    """The expert's trial and the demo recorded from it: the replay finds the trial's place
    event, at most one control tick early (the monitor reads the poses a physics step
    earlier)."""
    import envs

    task = "flower_in_vase"
    run = expert_run(task, "train", 0, 0)
    assert run.outcome.success and run.record is not None
    trial = run.outcome.events["place_time"]
    replay = recorded_place_time(run.record)
    assert replay is not None and trial is not None
    tick = envs.get_task(task).config.control_dt
    assert -1e-9 <= trial - replay <= tick + 1e-9


def test_a_record_that_cannot_tell_has_no_place_time(demo_files: list[Path]) -> None:
    record = fwmg.load_demo(demo_files[0])
    t = recorded_place_time(record)
    assert t is not None
    # teleop-like metadata: no situation to replay the poses in
    meta = {k: v for k, v in record.metadata.items() if k != "situation"}
    assert recorded_place_time(dataclasses.replace(record, metadata=meta)) is None
    # cut before the entry: the object never enters
    k = int(np.searchsorted(record.time, t))
    cut = {
        name: getattr(record, name)[:k]
        for name in (
            "time",
            "tcp_positions",
            "tcp_orientations",
            "gripper_command",
            "gripper_width",
            "joint_positions",
            "object_poses",
        )
    }
    assert recorded_place_time(dataclasses.replace(record, **cut)) is None
    # released before it entered: the monitor stops at the release
    command = record.gripper_command.copy()
    command[k - 5 :] = 0.0
    assert recorded_place_time(dataclasses.replace(record, gripper_command=command)) is None
    # a moving target: its poses during the transport are not in the record
    moving = moving_situation_set(TASK, "random20")[0]
    assert moving.motion is not None
    meta = {**record.metadata, "situation": moving.to_dict()}
    assert recorded_place_time(dataclasses.replace(record, metadata=meta)) is None
    # never closed: no grasp to start from
    opened = dataclasses.replace(record, gripper_command=np.zeros_like(record.gripper_command))
    assert recorded_place_time(opened) is None


def test_a_fitted_motion_keeps_its_place_times_when_its_demo_files_are_gone(
    demo_files: list[Path], tmp_path: Path
) -> None:
    """The fit reads the place events while the files are there: a motion fitted on a copy of
    the demos generates the same held plan after the copy is deleted."""
    import shutil

    from envs import situation_set
    from experiments.motion import fit_segmented
    from experiments.plan_choice import generate_motion
    from experiments.situations import situation_frames
    from experiments.trial_spec import FitSpec

    copies = []
    for path in demo_files:
        copies.append(tmp_path / path.name)
        shutil.copy(path, copies[-1])
    spec = FitSpec(task=TASK, method="fwmg", demos=tuple(str(p) for p in copies), seed=0)
    kept = fit_segmented(dataclasses.replace(spec, demos=tuple(str(p) for p in demo_files)))
    motion = fit_segmented(spec)
    for path in copies:
        path.unlink()
    assert motion.place_times == [demo_place_time(str(p)) for p in demo_files]
    assert all(t is not None for t in motion.place_times)
    frames = situation_frames(TASK, situation_set(TASK, "random20")[0])
    ours = generate_motion(motion, frames, np.random.default_rng(0))
    theirs = generate_motion(kept, frames, np.random.default_rng(0))
    np.testing.assert_array_equal(ours.positions, theirs.positions)
    np.testing.assert_array_equal(ours.orientations, theirs.orientations)
