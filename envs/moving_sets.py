"""The stored moving situation sets: a static set with a target motion per situation.

``random20`` has a moving variant (``envs/situations/<task>_random20_moving.json``): the same
first poses as the static set, a motion per situation drawn by
``envs.target_motion.sample_motion`` from the seed ``[base seed, task's situation seed,
situation index]``; ``python -m envs.make_situation_sets`` regenerates it from the stored static set.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from envs.situation import Situation
from envs.situation_files import read_situation_file
from envs.stored_sets import MOVING_SETS
from envs.target_motion import sample_motion


def with_motions(situations: Sequence[Situation], seed: Sequence[int]) -> list[Situation]:
    """Each situation with a valid motion drawn from ``default_rng([*seed, i])`` (i its index):
    the same first poses as the static situations, so the two scenarios pair up."""
    return [sample_motion(s, np.random.default_rng([*seed, i])) for i, s in enumerate(situations)]


def _moving_set_path(task: str, name: str) -> Path:
    from envs.package_data import SITUATIONS_DIR

    return SITUATIONS_DIR / f"{task}_{name}_moving.json"


def moving_situation_set(task: str, name: str) -> list[Situation]:
    """The stored moving set ``name`` of ``task`` (:data:`MOVING_SETS`)."""
    from envs.errors import UnknownSituationSetError
    from envs.registry import get_task

    get_task(task)
    if name not in MOVING_SETS:
        raise UnknownSituationSetError(
            f"No moving variant of the situation set {name!r}; moving sets: "
            f"{', '.join(MOVING_SETS)} (or a count N of sampled situations)."
        )
    return read_situation_file(_moving_set_path(task, name))


def generate_moving_sets(tasks: Iterable[str] | None = None) -> list[Path]:
    """Write the stored moving sets (:data:`MOVING_SETS`) atomically as JSON; returns paths."""
    from envs.registry import get_task
    from envs.situation_files import situation_set, write_situation_file
    from envs.task_list import task_names

    paths = []
    for task in tasks or task_names():
        for name, base in MOVING_SETS.items():
            seed = [base, get_task(task).situation_seed]
            situations = with_motions(situation_set(task, name), seed)
            path = _moving_set_path(task, name)
            write_situation_file(path, task, f"{name}-moving", seed, situations)
            paths.append(path)
    return paths
