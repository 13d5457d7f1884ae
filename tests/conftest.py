"""Fixtures shared by several test modules: what more than one slow test would rebuild.

The expert's training demos of a task are recorded once per test session, into the session's
temporary folder, shared by the xdist workers (:mod:`shared_cache`); each module then gets its
own copy, so no test can change what another reads and every fitted model still comes from its
module's own files, as when each module recorded them itself. The same holds for the scripted
plan of a training situation and its trial, which the trial, episode, Gymnasium, dm_env and
dataset tests all start from, and for the expert's runs (the expert's 95 % test and the cup's
turned-bowl test share random20 situation 8; the task contract, the cup's pour and the place-time
test share the first training situation): computed once per session, each caller unpickles
its own.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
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


ExpertRun = Callable[[str, str, int, Any], Any]
"""Takes a task name, a situation set, an index ``i`` and a seed, gives the
``envs.expert.run.ExpertRun`` of ``run_expert(task, situation i of the set,
np.random.default_rng(seed))``."""


def _expert_run(task: str, situations: str, index: int, seed: Any) -> Any:
    import numpy as np

    import envs
    from envs.expert.run import run_expert

    situation = envs.situation_set(task, situations)[index]
    return run_expert(task, situation, np.random.default_rng(seed))


@pytest.fixture(scope="session")
def expert_run(tmp_path_factory: pytest.TempPathFactory) -> ExpertRun:
    """``run(task, situations, i, seed)``: the expert's run in situation ``i`` of the set with
    the generator seeded ``seed``, computed once per session; every call returns a new
    object."""

    def run(task: str, situations: str, index: int, seed: Any) -> Any:
        words = "-".join(str(w) for w in np.atleast_1d(seed))
        key = f"expert-{task}-{situations}{index}-seed{words}"
        return session_result(tmp_path_factory, key, _expert_run, task, situations, index, seed)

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
