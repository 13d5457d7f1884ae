"""The task contract: what every registered task satisfies (``docs/adding_a_task.md``), one test
per rule, parametrized over ``envs.task_names()`` so that a new task is tested without an edit
here. The last tests add a fourth task the way a newcomer does (one module,
``tests/wide_vase_task.py``, and one entry in the tuple of task names) and run the contract on it.

Each task keeps its own predicate tests (``test_success.py``); these check the interface.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import types
from pathlib import Path

import mujoco
import numpy as np
import pytest
import wide_vase_task
from conftest import ExpertRun

import envs
import envs.registry as registry
import envs.task_list as task_list
from envs.expert.config import ExpertConfig
from envs.moving_sets import MOVING_SETS
from envs.package_data import SITUATIONS_DIR
from envs.sampling import sample_training_pair
from envs.sim import scene
from envs.sim.success import TaskChecks
from envs.situation_files import set_seed
from envs.stored_sets import SITUATION_SETS
from envs.tasks import cup_pour, flower_in_vase, flower_past_obstacle, roller_on_holder

TASKS = envs.task_names()

REST_SECONDS = 0.5
"""How long the scene is held at rest in the scene check, s."""


def assert_module_contract(task: str) -> None:
    """The module defines the contract's names, its config is frozen and sensible."""
    spec = envs.get_task(task)
    for name in registry.TASK_MODULE_NAMES:
        assert hasattr(spec.module, name), name
    assert spec.module.NAME == spec.name == task
    config = spec.config
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.physics_dt = 0.01  # type: ignore[misc]
    assert 0 < config.physics_dt <= config.control_dt and config.horizon_s > 0
    assert 0 < config.object_width < scene.GRIPPER_OPEN
    assert 0 < config.left_gripper_width < scene.GRIPPER_OPEN
    assert config.opening_height > 0
    assert isinstance(spec.checks, TaskChecks) and isinstance(spec.expert, ExpertConfig)
    assert 0 < spec.grasp_yaw_step <= math.pi
    assert spec.container_geoms() and spec.object_geoms()


def assert_scene_rests(task: str, situation: envs.Situation) -> None:
    """The scene compiles in ``situation`` and, held at its reset state, steps without MuJoCo
    warnings with the object at rest in the source (within 3 mm)."""
    env = envs.make(task, situation)
    m, d, ids = env.model, env.data, env.ids
    obj0, _ = env.object_pose()
    hold = [(arm, d.qpos[arm.qpos].copy()) for arm in (ids.right, ids.left)]
    for _ in range(round(REST_SECONDS / m.opt.timestep)):
        mujoco.mj_step1(m, d)
        for arm, q0 in hold:
            tau = 600.0 * (q0 - d.qpos[arm.qpos]) - 40.0 * d.qvel[arm.dof] + d.qfrc_bias[arm.dof]
            lim = m.actuator_ctrlrange[arm.actuators, 1]
            d.ctrl[arm.actuators] = np.clip(tau, -lim, lim)
        mujoco.mj_step2(m, d)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    obj1, _ = env.object_pose()
    assert np.all(np.isfinite(d.qpos)) and np.linalg.norm(obj1 - obj0) < 3e-3


def assert_sampling_is_valid(task: str) -> list[envs.Situation]:
    """Sampling is deterministic under a seed, and its situations pass the task's checks."""
    a = envs.sample_situations(task, 2, np.random.default_rng(7))
    assert a == envs.sample_situations(task, 2, np.random.default_rng(7))
    for s in a:
        assert s.task == task
        envs.check_situation(s)
    return a


def assert_seeds_are_the_tasks_own(task: str) -> None:
    """Every stored set's seed is ``[set base seed, the task's situation seed]``: the same with
    the registry in any order."""
    spec = envs.get_task(task)
    for name, (_, base) in SITUATION_SETS.items():
        assert set_seed(task, name) == [base, spec.situation_seed]
    default = getattr(spec.module, "SITUATION_SEED", None)
    assert spec.situation_seed == (registry.name_seed(task) if default is None else default)


def assert_expert_succeeds(task: str, situation: envs.Situation) -> None:
    """The scripted expert demonstrates the task in ``situation`` without a collision."""
    from envs.expert.run import run_expert

    run = run_expert(task, situation, np.random.default_rng(0))
    assert run.outcome.success, (run.outcome.reason, run.outcome.detail)
    assert run.outcome.contact is None and run.record is not None


# -- the registered tasks ----------------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_module_defines_the_contract(task: str) -> None:
    assert_module_contract(task)


@pytest.mark.parametrize("task", TASKS)
def test_scene_rests_in_the_first_training_situation(task: str) -> None:
    assert_scene_rests(task, envs.situation_set(task, "train")[0])


@pytest.mark.parametrize("task", TASKS)
def test_sampling_is_deterministic_and_valid(task: str) -> None:
    assert_sampling_is_valid(task)


@pytest.mark.parametrize("task", TASKS)
def test_seeds_are_the_tasks_own(task: str, monkeypatch: pytest.MonkeyPatch) -> None:
    assert_seeds_are_the_tasks_own(task)
    before = {name: set_seed(task, name) for name in SITUATION_SETS}
    monkeypatch.setattr(registry, "TASKS", dict(reversed(list(registry.TASKS.items()))))
    assert {name: set_seed(task, name) for name in SITUATION_SETS} == before


@pytest.mark.parametrize("task", TASKS)
def test_stored_sets_exist_with_their_seeds(task: str) -> None:
    for name, (size, _) in SITUATION_SETS.items():
        path = SITUATIONS_DIR / f"{task}_{name}.json"
        stored = json.loads(path.read_text())
        assert stored["task"] == task and stored["seed"] == set_seed(task, name)
        assert len(envs.situation_set(task, name)) == size
    for name, base in MOVING_SETS.items():
        path = SITUATIONS_DIR / f"{task}_{name}_moving.json"
        stored = json.loads(path.read_text())
        assert stored["seed"] == [base, envs.get_task(task).situation_seed]
        assert all(s.motion is not None for s in envs.moving_situation_set(task, name))


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_expert_succeeds_in_the_first_training_situation(task: str, expert_run: ExpertRun) -> None:
    run = expert_run(task, "train", 0, 0)
    assert run.outcome.success, (run.outcome.reason, run.outcome.detail)
    assert run.outcome.contact is None and run.record is not None


def test_paper_tasks_keep_their_seeds() -> None:
    """The stored sets were drawn with the task's place in the registry as its seed word."""
    assert [envs.get_task(t).situation_seed for t in ("roller_on_holder", "flower_in_vase")] == [
        0,
        1,
    ]


def test_a_task_module_missing_a_name_is_refused_by_name() -> None:
    incomplete = types.ModuleType("incomplete_task")
    incomplete.NAME = "incomplete"  # type: ignore[attr-defined]
    with pytest.raises(TypeError, match="incomplete_task lacks default_config, container_geoms"):
        registry.task_spec(incomplete)


def test_the_registry_is_the_task_list() -> None:
    """The registry holds the modules of ``TASK_NAMES``, in its order: the light list that
    ``fwmg list`` and the Gymnasium ids read is the registry's."""
    assert list(registry.TASKS) == list(task_list.TASK_NAMES) == envs.task_names()
    expected = (roller_on_holder, flower_in_vase, flower_past_obstacle, cup_pour)
    assert registry.task_modules(task_list.TASK_NAMES) == expected


def test_a_task_module_whose_name_is_not_its_listed_name_is_refused(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    renamed = types.ModuleType("envs.tasks.cup_on_saucer")
    renamed.NAME = "saucer_under_cup"  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "envs.tasks.cup_on_saucer", renamed)
    with pytest.raises(TypeError, match="NAME 'saucer_under_cup', not the name 'cup_on_saucer'"):
        registry.task_modules(("flower_in_vase", "cup_on_saucer"))


def test_two_tasks_with_one_name_or_seed_are_refused() -> None:
    with pytest.raises(ValueError, match="flower_in_vase and flower_in_vase have the same name"):
        registry.task_registry((flower_in_vase, flower_in_vase))
    twin = types.ModuleType("twin_task")
    for name in registry.TASK_MODULE_NAMES:
        setattr(twin, name, getattr(flower_in_vase, name))
    twin.NAME, twin.SITUATION_SEED = "twin", 1  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="flower_in_vase and twin have the same situation seed 1"):
        registry.task_registry((roller_on_holder, flower_in_vase, twin))


# -- a fourth task: one module, one registry entry ---------------------------------------------


@pytest.fixture
def with_fourth_task(monkeypatch: pytest.MonkeyPatch) -> str:
    """The registry with ``wide_vase_task`` added: the one name a newcomer adds to
    ``envs.task_list.TASK_NAMES``, and the registry built as it would then be (the module lives
    in ``tests/``, not ``envs/tasks/``, so it is handed to ``task_registry`` directly)."""
    tasks = registry.task_registry((roller_on_holder, flower_in_vase, wide_vase_task))
    monkeypatch.setattr(registry, "TASKS", tasks)
    monkeypatch.setattr(task_list, "TASK_NAMES", (*task_list.TASK_NAMES, wide_vase_task.NAME))
    return wide_vase_task.NAME


def test_fourth_task_keeps_the_contract(with_fourth_task: str) -> None:
    task = with_fourth_task
    assert task in envs.task_names()
    assert_module_contract(task)
    assert_seeds_are_the_tasks_own(task)
    assert envs.get_task(task).situation_seed == registry.name_seed(task)
    for other, word in (("roller_on_holder", 0), ("flower_in_vase", 1)):  # unchanged by the add
        assert envs.get_task(other).situation_seed == word
    situations = assert_sampling_is_valid(task)
    assert_scene_rests(task, situations[0])


@pytest.mark.slow
def test_fourth_task_sets_and_expert(
    with_fourth_task: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Its stored sets are written like the others' (here into a temporary folder) and the
    expert demonstrates it."""
    import envs.sampling as sampling
    import envs.situation_files as situation_files

    task = with_fourth_task
    monkeypatch.setattr(situation_files, "SITUATIONS_DIR", tmp_path)
    paths = sampling.generate_situation_sets(tasks=[task], names=["train"])
    assert [p.name for p in paths] == [f"{task}_train.json"]
    pair = situation_files.situation_set(task, "train")
    assert pair == sample_training_pair(task, np.random.default_rng(set_seed(task, "train")))
    assert_expert_succeeds(task, pair[0])


def test_fwmg_paper_runs_the_papers_tasks_only(
    with_fourth_task: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A registered fourth task joins ``--task all`` but not ``fwmg paper``'s default."""
    import experiments.paper
    from experiments.cli.entry_point import main

    class Ran(Exception):
        pass

    def run_paper(config: experiments.paper.PaperConfig, *args: object, **kwargs: object) -> None:
        raise Ran(config.tasks)

    monkeypatch.setattr(experiments.paper, "run_paper", run_paper)
    with pytest.raises(Ran) as ran:
        main(["paper", "--out", str(tmp_path / "p"), "--no-progress"])
    assert (
        ran.value.args[0] == experiments.paper.PAPER_TASKS == ("roller_on_holder", "flower_in_vase")
    )
    with pytest.raises(Ran) as ran:
        main(["paper", "--task", "all", "--out", str(tmp_path / "p"), "--no-progress"])
    assert with_fourth_task in ran.value.args[0]
