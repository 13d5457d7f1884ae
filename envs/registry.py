"""The explicit task registry: tests, CLI and experiments iterate over :data:`TASKS`.

A task is one module of ``envs/tasks/`` (``docs/adding_a_task.md``) and one entry in the tuple
:data:`envs.task_list.TASK_NAMES` (the names, known without importing the modules); :data:`TASKS`
imports the module of each name. The module holds everything about the task
(:data:`TASK_MODULE_NAMES`), so nothing else in ``envs`` names a task (``experiments`` names the
paper's two, with their published numbers: ``experiments.paper.PAPER_TASKS``). The order of the
tuple decides nothing but the order of listings: each task's situation sets draw from its own
seed (:attr:`TaskSpec.situation_seed`).
"""

from __future__ import annotations

import importlib
import zlib
from collections.abc import Iterable
from dataclasses import dataclass
from types import ModuleType

from envs.expert.config import ExpertConfig
from envs.sim.geoms import GeomDef
from envs.sim.success import TaskChecks
from envs.sim.task_config import AnyTaskConfig, SituationRanges
from envs.task_list import TASK_NAMES, unknown_task
from envs.tasks.symmetry import TaskSymmetry
from fwmg.frames import Frame


@dataclass(frozen=True)
class TaskSpec:
    """A registered task: its name, default config and geometry functions.

    Attributes:
        name: Registry key, e.g. ``"flower_in_vase"``.
        config: The task's frozen config dataclass (``physics_dt``, ``control_dt``,
            ``horizon_s``, object sizes and masses, ``ranges``).
        module: The task module (:data:`TASK_MODULE_NAMES`).
    """

    name: str
    config: AnyTaskConfig
    module: ModuleType

    @property
    def checks(self) -> TaskChecks:
        """The success predicates' geometric tests (the module's ``CHECKS``)."""
        return self.module.CHECKS

    @property
    def expert(self) -> ExpertConfig:
        """The scripted expert's settings for this task (the module's ``EXPERT``)."""
        return self.module.EXPERT

    @property
    def symmetry(self) -> TaskSymmetry:
        """The rotational symmetries of its bodies (the module's ``SYMMETRY``)."""
        return self.module.SYMMETRY

    @property
    def grasp_yaw_step(self) -> float:
        """Grasp approach azimuths are multiples of this angle, rad (the module's
        ``GRASP_YAW_STEP``: e.g. the faces of a polygonal object)."""
        return float(self.module.GRASP_YAW_STEP)

    @property
    def situation_seed(self) -> int:
        """The task's word in the seeds of its situation sets, ``[set base seed,
        situation_seed]``: the module's ``SITUATION_SEED``, else :func:`name_seed` of its name.
        Independent of the registry's order, so adding or reordering tasks changes no stored
        set."""
        return int(getattr(self.module, "SITUATION_SEED", name_seed(self.name)))

    @property
    def self_clearance(self) -> bool:
        """Whether the plan check keeps the right arm's links apart by its margin, not only
        out of overlap (the module's optional ``PLAN_SELF_CLEARANCE``; ``envs.sim.plan_check``).
        The paper's two tasks keep overlap only, so that their recorded demos and rows stay
        as they were."""
        return bool(getattr(self.module, "PLAN_SELF_CLEARANCE", False))

    @property
    def place_holds_orientation(self) -> bool:
        """Whether the place is an insertion that keeps the hand's orientation from the object's
        entry into the target (the module's optional ``PLACE_HOLDS_ORIENTATION``): the shared
        plan rules then key the orientations on the demos' orientation at their place event,
        not on what the arm, giving way to the contact, recorded after it
        (``experiments.orientations.held_after``)."""
        return bool(getattr(self.module, "PLACE_HOLDS_ORIENTATION", False))

    @property
    def reference_f2(self) -> tuple[tuple[float, float], ...] | None:
        """Published ``(d, f2)`` points to draw beside a fitted f2 curve (the module's optional
        ``REFERENCE_F2``), or None."""
        return getattr(self.module, "REFERENCE_F2", None)

    @property
    def ranges(self) -> SituationRanges:
        return self.config.ranges

    def container_geoms(self, config: AnyTaskConfig | None = None) -> list[GeomDef]:
        return self.module.container_geoms(config or self.config)

    def object_geoms(self, config: AnyTaskConfig | None = None) -> list[GeomDef]:
        return self.module.object_geoms(config or self.config)

    def object_in_container(self, config: AnyTaskConfig | None = None) -> Frame:
        return self.module.object_in_container(config or self.config)

    def grasp_in_object(self, approach_yaw: float, config: AnyTaskConfig | None = None) -> Frame:
        return self.module.grasp_in_object(config or self.config, approach_yaw)

    def left_tcp_in_container(self, config: AnyTaskConfig | None = None) -> Frame:
        return self.module.left_tcp_in_container(config or self.config)


TASK_MODULE_NAMES = (
    "NAME",
    "default_config",
    "container_geoms",
    "object_geoms",
    "object_in_container",
    "grasp_in_object",
    "left_tcp_in_container",
    "CHECKS",
    "EXPERT",
    "GRASP_YAW_STEP",
    "SYMMETRY",
)
"""What a task module must define (``docs/adding_a_task.md``); ``SITUATION_SEED``,
``REFERENCE_F2``, ``PLAN_SELF_CLEARANCE`` and ``PLACE_HOLDS_ORIENTATION`` are optional
(:class:`TaskSpec`)."""


def name_seed(name: str) -> int:
    """A stable seed word from a task's name (CRC-32 of its UTF-8 bytes): the situation seed of
    a task whose module declares none."""
    return zlib.crc32(name.encode())


def task_spec(module: ModuleType) -> TaskSpec:
    """The spec of task module ``module``.

    Raises:
        TypeError: the module lacks one of :data:`TASK_MODULE_NAMES` (all are named).
    """
    missing = [n for n in TASK_MODULE_NAMES if not hasattr(module, n)]
    if missing:
        raise TypeError(
            f"task module {module.__name__} lacks {', '.join(missing)} "
            f"(a task module defines {', '.join(TASK_MODULE_NAMES)}; docs/adding_a_task.md)"
        )
    return TaskSpec(name=module.NAME, config=module.default_config(), module=module)


def task_registry(modules: tuple[ModuleType, ...]) -> dict[str, TaskSpec]:
    """``{name: spec}`` of the task modules, in their order.

    Raises:
        ValueError: two tasks share a name or a situation seed (their sets would coincide).
    """
    specs = [task_spec(m) for m in modules]
    keys: list[tuple[str, list[object]]] = [
        ("name", [s.name for s in specs]),
        ("situation seed", [s.situation_seed for s in specs]),
    ]
    for kind, values in keys:
        for i, value in enumerate(values):
            if value in values[:i]:
                first = specs[values.index(value)].name
                raise ValueError(
                    f"tasks {first} and {specs[i].name} have the same {kind} {value!r}"
                )
    return {s.name: s for s in specs}


def task_modules(names: Iterable[str]) -> tuple[ModuleType, ...]:
    """The task modules ``envs.tasks.<name>`` of ``names``, in their order.

    Raises:
        TypeError: a module's ``NAME`` is not the name it is listed under.
    """
    modules = []
    for name in names:
        module = importlib.import_module(f"envs.tasks.{name}")
        if getattr(module, "NAME", name) != name:
            raise TypeError(
                f"task module {module.__name__} has NAME {module.NAME!r}, not the name "
                f"{name!r} it is listed under (envs.task_list.TASK_NAMES): the two must agree"
            )
        modules.append(module)
    return tuple(modules)


TASKS: dict[str, TaskSpec] = task_registry(task_modules(TASK_NAMES))
"""Every task, by name: the modules of :data:`envs.task_list.TASK_NAMES`, in its order."""


def get_task(name: str) -> TaskSpec:
    """The registered task ``name``; an unknown name raises :class:`UnknownTaskError`."""
    try:
        return TASKS[name]
    except (KeyError, TypeError):
        raise unknown_task(name, TASKS) from None
