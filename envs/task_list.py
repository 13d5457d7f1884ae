"""The names of the tasks, known without importing a task module (nor MuJoCo, nor scipy).

:data:`TASK_NAMES` is the one list of the tasks: task ``name`` is the module
``envs.tasks.<name>`` (whose ``NAME`` is ``name``), which :mod:`envs.registry` imports to build
:data:`envs.registry.TASKS`. ``fwmg list``, the Gymnasium ids and the command line's ``--task``
choices need only the names, so they answer without loading the simulation.
"""

from __future__ import annotations

from collections.abc import Iterable

from envs.errors import UnknownTaskError

TASK_NAMES: tuple[str, ...] = (
    "roller_on_holder",
    "flower_in_vase",
    "flower_past_obstacle",
    "cup_pour",
)
"""Every task, by name, in listing order (``docs/adding_a_task.md``): the order decides
nothing but the order of listings."""


def task_names() -> list[str]:
    """The registered tasks' names, in listing order."""
    return list(TASK_NAMES)


def unknown_task(name: object, known: Iterable[str]) -> UnknownTaskError:
    """The error for a task ``name`` not among ``known``; it lists them."""
    return UnknownTaskError(f"Unknown task {name!r}; registered tasks: {', '.join(sorted(known))}.")


def check_task_name(name: str) -> str:
    """``name`` if it names a task, else :class:`UnknownTaskError` listing the tasks."""
    if name not in TASK_NAMES:
        raise unknown_task(name, TASK_NAMES)
    return name
