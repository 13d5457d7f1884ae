"""The explicit task registry: tests, CLI and experiments iterate over :data:`TASKS`."""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

from envs.errors import UnknownTaskError
from envs.expert.config import ExpertConfig
from envs.sim.success import TaskChecks
from envs.tasks import cup_pour, flower_in_vase, flower_past_obstacle, roller_on_holder
from envs.tasks.common import AnyTaskConfig, GeomDef, SituationRanges
from fwmg.frames import Frame


@dataclass(frozen=True)
class TaskSpec:
    """A registered task: its name, default config and geometry functions.

    Attributes:
        name: Registry key, e.g. ``"flower_in_vase"``.
        config: The task's frozen config dataclass (``physics_dt``, ``control_dt``,
            ``horizon_s``, object sizes and masses, ``ranges``).
        module: The task module (``container_geoms``, ``object_geoms``, ``object_in_container``,
            ``grasp_in_object``, ``left_tcp_in_container``, ``CHECKS``, ``EXPERT``).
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


def _spec(module: ModuleType) -> TaskSpec:
    return TaskSpec(name=module.NAME, config=module.default_config(), module=module)


TASKS: dict[str, TaskSpec] = {
    m.NAME: _spec(m) for m in (roller_on_holder, flower_in_vase, flower_past_obstacle, cup_pour)
}
"""Every task, by name (new tasks at the end: a task's stored sets do not depend on its place,
``envs.sampling.set_seed``)."""

PAPER_TASKS = (roller_on_holder.NAME, flower_in_vase.NAME)
"""The paper's two tasks: ``fwmg paper``'s tables are theirs; the other tasks go beyond it."""


def task_names() -> list[str]:
    return list(TASKS)


def get_task(name: str) -> TaskSpec:
    """The registered task ``name``; an unknown name raises :class:`UnknownTaskError`."""
    try:
        return TASKS[name]
    except (KeyError, TypeError):
        raise UnknownTaskError(
            f"Unknown task {name!r}; registered tasks: {', '.join(sorted(TASKS))}."
        ) from None
