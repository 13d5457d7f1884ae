"""The stored situation sets' files (``envs/situations/<task>_<set>.json``): reading them,
writing them, their seeds. Sampling them is ``envs.sampling``'s; their names and sizes are
``envs.stored_sets``'."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from envs.errors import SituationError, UnknownSituationSetError
from envs.package_data import SITUATIONS_DIR
from envs.registry import get_task
from envs.situation import Situation
from envs.stored_sets import SAMPLED_SETS, SITUATION_SETS
from fwmg.atomic_file import write_text_atomic


def set_path(task: str, name: str) -> Path:
    return SITUATIONS_DIR / f"{task}_{name}.json"


def situation_set(task: str, name: str) -> list[Situation]:
    """The stored situation set ``name`` (``train``, ``validation``, ``random20``) of ``task``."""
    get_task(task)
    if name not in SITUATION_SETS:
        raise UnknownSituationSetError(
            f"Unknown situation set {name!r}; stored sets: {', '.join(SITUATION_SETS)}."
        )
    return read_situation_file(set_path(task, name))


def stored_sample(task: str, count: int, seed: int) -> list[Situation] | None:
    """The stored copy of ``sample_situations(task, count, sampled_rng(task, seed))``
    (:data:`envs.stored_sets.SAMPLED_SETS`), or None when no set is stored for that count and
    seed."""
    get_task(task)
    for name, stored in SAMPLED_SETS.items():
        if stored == (count, seed):
            return read_situation_file(set_path(task, name))
    return None


def read_situation_file(path: Path) -> list[Situation]:
    """The situations of a stored set's JSON file.

    Raises:
        SituationError: the file is missing or not JSON (regenerate the sets).
    """
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SituationError(
            f"Cannot read situation set {path}: {exc}; regenerate with `python -m envs.make_situation_sets`."
        ) from None
    return [Situation.from_dict(d) for d in data["situations"]]


def set_seed(task: str, name: str) -> list[int]:
    """The seed words of set ``name`` of ``task``: ``[base seed, the task's situation seed]``
    (``envs.registry.TaskSpec.situation_seed``, independent of the registry's order)."""
    return [SITUATION_SETS[name][1], get_task(task).situation_seed]


def write_situation_file(
    path: Path, task: str, name: str, seed: list[int], situations: Sequence[Situation]
) -> None:
    """Write a stored set's JSON file atomically (task, set name, seed, situations)."""
    payload: dict[str, Any] = {
        "task": task,
        "set": name,
        "seed": seed,
        "situations": [s.to_dict() for s in situations],
    }
    write_text_atomic(path, json.dumps(payload, indent=1) + "\n")
