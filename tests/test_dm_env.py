"""The dm_env environments: dm_env's conformance mixin, the Gym env's numbers through the dm_env
protocol, discounts, seeding, the dm_control viewer's runtime, plans replayed through step."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

dm_env = pytest.importorskip("dm_env", reason="the dm_env interface needs the 'dm' extra")
pytest.importorskip("tree", reason="dm_env.test_utils needs dm-tree")
from absl.testing import absltest  # noqa: E402  (after the skip: absl comes with dm-env)
from dm_env import test_utils  # noqa: E402
from plan_replay import replay_dm  # noqa: E402
from scripted_plans import scripted_plan  # noqa: E402

import envs  # noqa: E402
from envs.errors import EnvsError  # noqa: E402

if TYPE_CHECKING:
    from conftest import ScriptedRun

FAR = np.array([1.2, 1.0, 1.5, 1.0, 0.0, 0.0, 0.0, 0.0])
"""A pose action out of the right arm's reach: the IK fails within a few steps (a LAST step)."""


class _Conformance(test_utils.EnvironmentTestMixin):
    task = ""

    def make_object_under_test(self) -> envs.TaskDmEnv:
        return envs.dm_env_for(self.task, np.random.default_rng(0))

    def make_action_sequence(self) -> Iterator[np.ndarray]:
        # Reach for a far target until the episode ends, then a few more: the env must restart.
        for _ in range(25):
            yield FAR.copy()


class FlowerInVaseConformanceTest(_Conformance, absltest.TestCase):
    task = "flower_in_vase"


class RollerOnHolderConformanceTest(_Conformance, absltest.TestCase):
    task = "roller_on_holder"


@pytest.mark.parametrize("task", envs.task_names())
def test_the_far_action_sequence_reaches_the_end_of_an_episode(task: str) -> None:
    env = envs.dm_env_for(task, np.random.default_rng(0))
    time_step = env.reset()
    for _ in range(25):
        time_step = env.step(FAR)
        if time_step.last():
            break
    assert time_step.last() and time_step.discount == 0.0 and time_step.reward == 0.0
    assert env.info["reason"] in envs.FAILURE_REASONS and not env.info["success"]
    assert env.step(FAR).first()


def test_specs_and_observations_are_the_gym_envs() -> None:
    situation = envs.situation_set("roller_on_holder", "train")[1]
    dm = envs.dm_env_for(
        "roller_on_holder",
        np.random.default_rng(0),
        situation=situation,
        control="joint",
        obs_cameras=("front",),
        image_size=(24, 32),
    )
    gym = envs.TaskGymEnv("roller_on_holder", control="joint", obs_cameras=("front",))
    gym_obs, _ = gym.reset(options={"situation": situation})
    spec = dm.observation_spec()
    assert list(spec) == list(gym.observation_space.spaces)
    assert spec["image_front"].shape == (24, 32, 3) and spec["image_front"].dtype == np.uint8
    assert dm.action_spec().shape == (8,)
    np.testing.assert_array_equal(dm.action_spec().maximum, gym.action_space.high)
    first = dm.reset()
    assert first.first() and first.reward is None and first.discount is None
    for key in spec:
        if not key.startswith("image_"):
            np.testing.assert_array_equal(first.observation[key], gym_obs[key], err_msg=key)
    hold = np.concatenate([first.observation["robot_q"], [0.0]])
    for _ in range(3):
        gym_step = gym.step(hold)
        step = dm.step(hold)
        assert step.mid() and step.reward == 0.0 and step.discount == 1.0
    np.testing.assert_array_equal(step.observation["robot_q"], gym_step[0]["robot_q"])
    assert dm.info["situation"] == situation.to_dict()


def test_timeout_is_a_truncation_with_discount_one() -> None:
    env = envs.dm_env_for(
        "flower_in_vase",
        np.random.default_rng(1),
        trial_config=envs.TrialConfig(horizon_s=0.5),
    )
    obs = env.reset().observation
    hold = np.concatenate([obs["tcp_pos"], obs["tcp_quat"], [0.0]])
    steps = [env.step(hold) for _ in range(5)]
    assert [s.step_type for s in steps] == [dm_env.StepType.MID] * 4 + [dm_env.StepType.LAST]
    assert steps[-1].discount == 1.0 and env.info["reason"] == "timeout"
    assert env.step(hold).first()


def test_same_rng_seed_same_situations_and_seeds_differ() -> None:
    def situations(seed: int) -> list[dict[str, object]]:
        env = envs.dm_env_for("flower_in_vase", np.random.default_rng(seed))
        out = []
        for _ in range(2):
            env.reset()
            out.append(env.info["situation"])
        return out

    a, b, c = situations(5), situations(5), situations(6)
    assert a == b and a[0] != a[1] and a[0] != c[0]


def test_bad_arguments_fail_clearly() -> None:
    with pytest.raises(EnvsError, match=r"numpy\.random\.Generator"):
        envs.dm_env_for("flower_in_vase", 0)  # type: ignore[arg-type]
    situation = envs.situation_set("roller_on_holder", "train")[0]
    with pytest.raises(EnvsError, match="not 'flower_in_vase'"):
        envs.dm_env_for("flower_in_vase", np.random.default_rng(0), situation=situation)
    with pytest.raises(EnvsError, match="valid: pose, joint"):
        envs.dm_env_for("flower_in_vase", np.random.default_rng(0), control="torque")


def test_import_envs_does_not_import_dm_env_and_a_missing_extra_is_named() -> None:
    code = (
        "import sys\n"
        "sys.modules['dm_env'] = None  # as if the 'dm' extra were not installed\n"
        "import envs\n"
        "assert 'envs.wrappers.dm_env' not in sys.modules\n"
        "try:\n"
        "    envs.dm_env_for\n"
        "except envs.EnvsError as e:\n"
        "    assert isinstance(e, ImportError)\n"
        "    print(e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout
    assert "'dm' extra" in out and "pip install 'fwmg[dm]'" in out


def test_the_dm_control_viewer_runtime_drives_the_env() -> None:
    # What dm_control.viewer.launch(env, policy=...) runs between frames, without a window.
    runtime = pytest.importorskip("dm_control.viewer.runtime", reason="needs dm-control")
    situation = envs.situation_set("flower_in_vase", "train")[0]
    env = envs.dm_env_for("flower_in_vase", np.random.default_rng(0), situation=situation)
    physics = env.physics  # before any reset, as the viewer reads it
    assert physics.data.ptr is env.gym_env.task_env.data
    plan = scripted_plan(envs.make("flower_in_vase", situation))
    replay = env.plan_policy(plan)
    calls = []

    def policy(time_step: Any) -> np.ndarray:
        calls.append(time_step.step_type)
        return replay(time_step)

    run = runtime.Runtime(env, policy=policy)
    for _ in range(10):
        run.tick(time_elapsed=0.1, paused=False)
    assert run.state == runtime.State.RUNNING and calls[0] is dm_env.StepType.FIRST
    assert len(calls) >= 5 and physics.data.time == pytest.approx(len(calls) * env.step_dt)
    assert env.physics is physics  # the same scene: the viewer keeps its renderer
    np.testing.assert_array_equal(run.last_action, env.plan_actions(plan)[len(calls) - 1])


@pytest.mark.slow
@pytest.mark.parametrize("task", envs.task_names())
def test_scripted_plan_replayed_through_step_succeeds_as_in_run_trial(
    task: str, scripted_run: ScriptedRun
) -> None:
    situation = envs.situation_set(task, "train")[0]
    plan, outcome = scripted_run(task)
    assert outcome.success
    total, time_step, info = replay_dm(task, situation, plan)
    assert info["success"] and info["reason"] is None
    assert total == 1.0 and time_step.reward == 1.0 and time_step.discount == 0.0
