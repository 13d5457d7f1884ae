"""Fixtures shared by several test modules: what more than one slow test would rebuild.

The expert's training demos of a task are recorded once per test session, into the session's
temporary folder, shared by the xdist workers (:mod:`shared_cache`); each module then gets its
own copy, so no test can change what another reads and every fitted model still comes from its
module's own files, as when each module recorded them itself. The same holds for the scripted
plan of a training situation and its trial, which the trial, episode, Gymnasium, dm_env and
dataset tests all start from, and for the expert's runs in the ``random20`` situations (the
expert's 95 % test and the cup's turned-bowl test share one): computed once per session, each
caller unpickles its own.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from shared_cache import session_cache, session_result

TrainDemos = Callable[[str], Path]
"""Takes a task name, gives a folder ``ROOT`` with ``ROOT/task/train`` holding the expert's two
training demos of the task (seed 0, the default style), as ``fwmg record`` writes them."""


def _record_train(task: str, folder: Path) -> None:
    from envs.expert.recording import record_dataset

    record_dataset(task, "train", folder / task / "train", seed=0)


@pytest.fixture(scope="session")
def recorded_train_demos(tmp_path_factory: pytest.TempPathFactory) -> TrainDemos:
    """``recorded(task)``: the folder holding ``task``'s training demos, recorded once per
    session. Read it through :func:`train_demos_copy`, never directly."""

    def recorded(task: str) -> Path:
        return session_cache(tmp_path_factory, f"train-demos-{task}-seed0", _record_train, task)

    return recorded


ScriptedRun = Callable[..., tuple[Any, Any]]
"""Takes a task name and a training-situation index (default 0), gives (plan, outcome):
``scripted_plans.find_scripted_plan`` in that situation and ``envs.run_trial`` of the plan."""


def _scripted_run(task: str, index: int) -> tuple[Any, Any]:
    from scripted_plans import find_scripted_plan

    import envs

    situation = envs.situation_set(task, "train")[index]
    plan = find_scripted_plan(task, situation)
    return plan, envs.run_trial(task, situation, plan)


@pytest.fixture(scope="session")
def scripted_run(tmp_path_factory: pytest.TempPathFactory) -> ScriptedRun:
    """``run(task, index=0)``: the scripted plan of ``task``'s training situation ``index``
    and its trial's outcome, computed once per session; every call returns new objects."""

    def run(task: str, index: int = 0) -> tuple[Any, Any]:
        key = f"scripted-run-{task}-train{index}"
        return session_result(tmp_path_factory, key, _scripted_run, task, index)

    return run


ExpertRandom20 = Callable[[str, int], Any]
"""Takes a task name and a ``random20`` index ``i``, gives the ``envs.expert.run.ExpertRun``
of ``run_expert(task, situation i, np.random.default_rng([0, i]))``."""


def _expert_random20(task: str, index: int) -> Any:
    import numpy as np

    import envs
    from envs.expert.run import run_expert

    situation = envs.situation_set(task, "random20")[index]
    return run_expert(task, situation, np.random.default_rng([0, index]))


@pytest.fixture(scope="session")
def expert_random20(tmp_path_factory: pytest.TempPathFactory) -> ExpertRandom20:
    """``run(task, i)``: the expert's run in ``random20`` situation ``i`` with the generator
    seeded ``[0, i]``, computed once per session; every call returns a new object."""

    def run(task: str, index: int) -> Any:
        key = f"expert-{task}-random20-{index}"
        return session_result(tmp_path_factory, key, _expert_random20, task, index)

    return run


ExpertTrain0 = Callable[[str], Any]
"""Takes a task name, gives the ``envs.expert.run.ExpertRun`` of ``run_expert(task, training
situation 0, np.random.default_rng(0))``."""


def _expert_train0(task: str) -> Any:
    import numpy as np

    import envs
    from envs.expert.run import run_expert

    return run_expert(task, envs.situation_set(task, "train")[0], np.random.default_rng(0))


@pytest.fixture(scope="session")
def expert_train0(tmp_path_factory: pytest.TempPathFactory) -> ExpertTrain0:
    """``run(task)``: the expert's run in ``task``'s first training situation with the
    generator seeded 0, computed once per session; every call returns a new object."""

    def run(task: str) -> Any:
        return session_result(tmp_path_factory, f"expert-{task}-train0", _expert_train0, task)

    return run


@pytest.fixture(scope="module")
def train_demos_copy(
    recorded_train_demos: TrainDemos, tmp_path_factory: pytest.TempPathFactory
) -> TrainDemos:
    """``copy(task)``: this module's own copy of the session's recording of ``task``."""

    def copy(task: str) -> Path:
        root = tmp_path_factory.mktemp("demos")
        shutil.copytree(recorded_train_demos(task), root, dirs_exist_ok=True)
        return root

    return copy


@pytest.fixture(autouse=True)
def own_situation_cache(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every test caches sampled situation sets (``experiments.situation_cache``) in its own
    folder, outside its ``tmp_path``: never in the user's cache, and no test reads a set that
    another test's changes made."""
    from experiments.situation_cache import CACHE_DIR_VARIABLE

    monkeypatch.setenv(CACHE_DIR_VARIABLE, str(tmp_path_factory.mktemp("fwmg-cache")))


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Modules holding a test marked ``longest`` first, the rest in collection order.

    Under ``--dist worksteal`` the first worker starts the longest test at once and the other
    workers share the rest and then take over its queue, so the run is not left waiting on
    one long test started late. Whole modules move, so a module fixture is still built once.
    """
    first = {item.path for item in items if item.get_closest_marker("longest")}
    items.sort(key=lambda item: item.path not in first)  # stable: the order within stays
