"""The Gymnasium environments: the env checker, seeded resets, plans replayed through step."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from plan_replay import replay_gym

import envs
from envs.errors import EnvsError

if TYPE_CHECKING:
    from conftest import ScriptedRun


@pytest.mark.parametrize("env_id", envs.GYM_IDS)
def test_env_checker_passes(env_id: str) -> None:
    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        # Absolute TCP targets in metres: not the normalised box the checker recommends.
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(env.unwrapped)  # raises on any violation of the Gymnasium API
    observation, _ = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    # A task with an obstacle observes it (frame 3); the others have two frames.
    has_obstacle = len(env.unwrapped.task_env.frames) > 2
    assert ("frame3_pos" in observation) == has_obstacle
    if has_obstacle:
        assert np.allclose(observation["frame3_pos"], env.unwrapped.task_env.frames[2].b)
    env.close()


def test_every_task_has_an_id() -> None:
    assert envs.GYM_IDS == [envs.gym_id(t) for t in envs.task_names()]
    assert envs.gym_id("flower_in_vase") == "fwmg/FlowerInVase-v0"


ROOT = Path(__file__).resolve().parents[1]

REGISTERED = (
    "import gymnasium, json, sys\n"
    "ids = [i for i in gymnasium.registry if i.startswith('fwmg/')]\n"
    "specs = [[gymnasium.spec(i).entry_point, gymnasium.spec(i).kwargs] for i in ids]\n"
    "hooks = [type(f).__name__ for f in sys.meta_path if 'Register' in type(f).__name__]\n"
    "loader = type(gymnasium.__loader__).__name__, type(gymnasium.__spec__.loader).__name__\n"
    "print(json.dumps([ids, specs, hooks, loader]))\n"
)
"""Prints the fwmg ids Gymnasium knows, their specs, the hooks left in ``sys.meta_path`` and
the loader Gymnasium's module keeps."""


def _registered_after(code: str) -> list[object]:
    run = subprocess.run(
        [sys.executable, "-c", code + REGISTERED],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    return list(json.loads(run.stdout.splitlines()[-1]))


@pytest.mark.parametrize(
    "imports",
    [
        "import gymnasium, envs\n",
        "import envs, sys\nassert 'gymnasium' not in sys.modules\nimport gymnasium\n",
        "import envs\nimport gymnasium.envs.registration\n",
    ],
    ids=["gymnasium first", "envs first", "a submodule of gymnasium first"],
)
def test_the_ids_are_registered_in_either_import_order(imports: str) -> None:
    ids, specs, hooks, loader = _registered_after(imports)
    assert ids == envs.GYM_IDS
    tasks = [{"task": t} for t in envs.task_names()]
    assert specs == [["envs.wrappers.gym_env:TaskGymEnv", kwargs] for kwargs in tasks]
    assert hooks == [] and loader == ["SourceFileLoader", "SourceFileLoader"]


def test_a_gymnasium_import_that_fails_registers_on_the_retry(tmp_path: Path) -> None:
    broken = tmp_path / "gymnasium"
    broken.mkdir()
    (broken / "__init__.py").write_text("raise ImportError('broken gymnasium')\n")
    code = (
        "import importlib, sys\n"
        "import envs\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "try:\n"
        "    import gymnasium\n"
        "except ImportError as exc:\n"
        "    assert str(exc) == 'broken gymnasium', exc\n"
        "else:\n"
        "    raise AssertionError('the broken gymnasium imported')\n"
        "sys.path.pop(0)\n"
        "importlib.invalidate_caches()\n"
    )
    ids, _, hooks, _ = _registered_after(code)
    assert ids == envs.GYM_IDS and hooks == []


def test_seeded_reset_draws_the_same_situation_and_seeds_differ() -> None:
    env = gymnasium.make("fwmg/FlowerInVase-v0").unwrapped
    _, a = env.reset(seed=3)
    _, b = env.reset(seed=3)
    _, c = env.reset(seed=4)
    assert a["situation"] == b["situation"] != c["situation"]


def test_situation_option_and_joint_control_with_images() -> None:
    situation = envs.situation_set("roller_on_holder", "train")[1]
    env = gymnasium.make(
        "fwmg/RollerOnHolder-v0",
        control="joint",
        render_mode="rgb_array",
        obs_cameras=("front",),
        image_size=(32, 48),
    )
    obs, info = env.reset(options={"situation": situation.to_dict()})
    assert info["situation"] == situation.to_dict()
    assert obs["image_front"].shape == (32, 48, 3) and obs["image_front"].dtype == np.uint8
    assert np.allclose(obs["frame2_pos"], env.unwrapped.task_env.frames[1].b)
    hold = np.concatenate([obs["robot_q"], [0.0]])
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(hold)
    assert not (terminated or truncated) and reward == 0.0 and info["reason"] is None
    assert np.abs(obs["robot_q"] - hold[:7]).max() < 0.02
    assert env.render().shape == (480, 640, 3)
    with pytest.raises(EnvsError, match="valid: pose, joint"):
        gymnasium.make("fwmg/RollerOnHolder-v0", control="torque")


def test_unreachable_target_fails_with_a_trial_reason() -> None:
    env = gymnasium.make("fwmg/FlowerInVase-v0").unwrapped
    obs, _ = env.reset(seed=0)
    far = np.concatenate([[1.2, 1.0, 1.5], obs["tcp_quat"], [0.0]])
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(far)
        if terminated:
            break
    assert terminated and not truncated and reward == 0.0
    assert info["reason"] in envs.FAILURE_REASONS


@pytest.mark.slow
@pytest.mark.parametrize("task", envs.task_names())
def test_scripted_plan_replayed_through_step_succeeds_as_in_run_trial(
    task: str, scripted_run: ScriptedRun
) -> None:
    situation = envs.situation_set(task, "train")[0]
    plan, outcome = scripted_run(task)
    assert outcome.success
    total, terminated, info = replay_gym(task, situation, plan)
    assert terminated and info["success"] and info["reason"] is None and total == 1.0
