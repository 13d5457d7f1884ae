"""robomimic HDF5: the layout h5py reads back, from a plan replayed through the Gymnasium env."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import gymnasium
import numpy as np
import pytest

h5py = pytest.importorskip("h5py", reason="robomimic HDF5 needs the 'datasets' extra (h5py)")

import envs  # noqa: E402
from experiments.datasets import RobomimicWriter, demo_episode, env_args, replay_plan, step_dt_of  # noqa: E402
from experiments.errors import UsageError  # noqa: E402
from fwmg.demo_file import DemoRecord  # noqa: E402
from fwmg.frames import Frame  # noqa: E402

if TYPE_CHECKING:
    from conftest import ScriptedRun


@pytest.mark.slow
def test_replayed_plan_writes_the_robomimic_layout(
    tmp_path: Path, scripted_run: ScriptedRun
) -> None:
    task = "roller_on_holder"
    situation = envs.situation_set(task, "train")[0]
    plan, _ = scripted_run(task)
    env = gymnasium.make(envs.gym_id(task), obs_cameras=("front",), image_size=(16, 16)).unwrapped
    episode, info = replay_plan(env, plan, situation)
    assert episode.success and info["reason"] is None
    episode.attrs = {"situation": situation.to_dict(), "reason": "success"}
    writer = RobomimicWriter(tmp_path / "d.hdf5", env_args(task, {"obs_cameras": ["front"]}))
    writer.add(episode)
    failed = demo_episode(_record(), step_dt_of(task))
    failed.success = False
    writer.add(failed)
    path = writer.close()
    with h5py.File(path, "r") as f:
        args = json.loads(f["data"].attrs["env_args"])
        assert args["env_name"] == "fwmg/RollerOnHolder-v0" and args["type"] == 2
        demo = f["data/demo_0"]
        n = int(demo.attrs["num_samples"])
        assert n == len(episode) and f["data"].attrs["total"] == n
        assert demo["actions"].shape == (n, 8)
        assert demo["rewards"].shape == (n,) and demo["rewards"][-1] == 1.0
        assert demo["dones"][-1] == 1 and demo["dones"][:-1].sum() == 0
        assert demo["states"].shape[0] == n
        for key in env.observation_space.spaces:
            assert demo["obs"][key].shape[0] == n and demo["next_obs"][key].shape[0] == n
        assert demo["obs/image_front"].shape == (n, 16, 16, 3)
        assert np.array_equal(demo["next_obs/tcp_pos"][:-1], demo["obs/tcp_pos"][1:])
        assert "failed/demo_0" in f and "demo_1" not in f["data"]
        assert [s.decode() for s in f["mask/successful"][()]] == ["demo_0"]


def _record() -> DemoRecord:
    n = 40
    t = np.linspace(0.0, 2.0, n)
    pos = np.column_stack([t, np.zeros(n), np.ones(n)])
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    frames = [
        Frame(np.eye(3), np.zeros(3)),
        Frame(np.eye(3), np.ones(3)),
        Frame(np.eye(3), -np.ones(3)),
    ]
    return DemoRecord(
        time=t,
        tcp_positions=pos,
        tcp_orientations=quat,
        gripper_command=(t > 1.0).astype(float),
        gripper_width=np.full(n, 0.08),
        joint_positions=np.zeros((n, 7)),
        object_poses=np.column_stack([pos, quat]),
        frames=frames,
        metadata={"task": "roller_on_holder", "source": "scripted"},
    )


def test_recorded_demo_resampled_at_the_env_rate() -> None:
    episode = demo_episode(_record(), 0.1)
    assert len(episode.obs["tcp_pos"]) == 21 and len(episode) == 20
    assert np.allclose(episode.actions[0][:3], episode.obs["tcp_pos"][1])
    assert episode.rewards[-1] == 1.0


def test_lerobot_format_says_why_it_is_absent() -> None:
    from experiments.datasets import check_format

    with pytest.raises(UsageError, match="LeRobot"):
        check_format("lerobot")
    with pytest.raises(UsageError, match="valid formats: robomimic"):
        check_format("rlds")
