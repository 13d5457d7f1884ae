"""The Gymnasium ids of the tasks and their registration, without loading the simulation.

``import envs`` calls :func:`register_when_imported`: the ids are registered at once if
Gymnasium is already imported (``import gymnasium, envs``, the documented order), else the
moment it is (``import envs`` then ``import gymnasium``), so that ``import envs`` alone, and
``fwmg list``, load neither Gymnasium nor numpy. Each id names its entry point by import path,
so Gymnasium imports :mod:`envs.wrappers.gym_env` (and MuJoCo) only when an env is made.
"""

from __future__ import annotations

import importlib.abc
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType

from envs.task_list import check_task_name, task_names

ENTRY_POINT = "envs.wrappers.gym_env:TaskGymEnv"
"""What ``gymnasium.make`` builds for every id, with ``task`` as its keyword."""


def gym_id(task: str) -> str:
    """``fwmg/FlowerInVase-v0`` for ``flower_in_vase``; an unknown task raises
    :class:`envs.errors.UnknownTaskError`."""
    check_task_name(task)
    return "fwmg/" + "".join(w.capitalize() for w in task.split("_")) + "-v0"


def gym_ids() -> list[str]:
    """The Gymnasium id of every task, in the order of :func:`envs.task_names`."""
    return [gym_id(task) for task in task_names()]


def register_envs() -> list[str]:
    """Register one Gymnasium id per task (idempotent; imports Gymnasium); returns the ids."""
    import gymnasium

    for task, env_id in zip(task_names(), gym_ids(), strict=True):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"task": task})
    return gym_ids()


def register_when_imported() -> list[str]:
    """Register the ids now if Gymnasium is imported, else as soon as it is (once); returns
    the ids."""
    if "gymnasium" in sys.modules:
        return register_envs()
    if not any(isinstance(finder, _RegisterAfterImport) for finder in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterImport())
    return gym_ids()


class _RegisterAfterImport(importlib.abc.MetaPathFinder):
    """Finds ``gymnasium`` with the other finders and has its loader call
    :func:`register_envs` once the module has run; leaves ``sys.meta_path`` after that."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if fullname != "gymnasium":
            return None
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            if finder is self or find is None:
                continue
            spec = find(fullname, path, target)
            if spec is not None and spec.loader is not None:
                spec.loader = _RegisteringLoader(spec.loader, self)
                return spec
            if spec is not None:
                return spec
        return None


class _RegisteringLoader(importlib.abc.Loader):
    """``loader``, then :func:`register_envs`; the module keeps ``loader`` as its own."""

    def __init__(self, loader: importlib.abc.Loader, finder: _RegisterAfterImport) -> None:
        self.loader = loader
        self.finder = finder

    def create_module(self, spec: ModuleSpec) -> ModuleType | None:
        return self.loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        module.__loader__ = self.loader
        if module.__spec__ is not None:
            module.__spec__.loader = self.loader
        self.loader.exec_module(module)
        if self.finder in sys.meta_path:
            sys.meta_path.remove(self.finder)
        register_envs()
