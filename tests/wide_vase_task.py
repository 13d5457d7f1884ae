"""A fourth task, added the way ``docs/adding_a_task.md`` says: this one module plus one entry in
the tuple of task names (``envs.task_list.TASK_NAMES``), nothing else.
``tests/test_task_contract.py`` registers it (its name added to ``TASK_NAMES`` and
``task_registry((roller_on_holder, flower_in_vase, wide_vase_task))``, since it lives in
``tests/``) and runs the task contract on it; it is not in ``envs.registry.TASKS``, so the
benchmark's tasks and their stored sets stay as they are.

Flower in a wide vase: the flower of ``flower_in_vase`` into a lower, wider vase (7.6 cm outer
diameter, 11 cm tall), so the task reuses that module's geometry and success tests with its own
config. Its situation seed comes from its name (no ``SITUATION_SEED``) and the round stem lets
the grasp azimuth step be coarser (45 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from envs.tasks import flower_in_vase as flower

NAME = "flower_in_wide_vase"


@dataclass(frozen=True)
class FlowerInWideVaseConfig(flower.FlowerInVaseConfig):
    """The flower-in-vase config with a wider (the left hand opens 8 cm) and lower vase."""

    vase_outer_radius: float = 0.038
    vase_height: float = 0.11


def default_config() -> FlowerInWideVaseConfig:
    return FlowerInWideVaseConfig()


container_geoms = flower.container_geoms
object_geoms = flower.object_geoms
object_in_container = flower.object_in_container
grasp_in_object = flower.grasp_in_object
left_tcp_in_container = flower.left_tcp_in_container
success = flower.success
CHECKS = flower.CHECKS
EXPERT = flower.EXPERT
GRASP_YAW_STEP = math.pi / 4
SYMMETRY = flower.SYMMETRY  # the same vase (16 wall boxes) and flower, only its size differs
