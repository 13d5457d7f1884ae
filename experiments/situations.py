"""The protocol's situations: named sets or seeded samples, and their task frames.

Every function here that touches MuJoCo imports ``envs`` lazily, so that the pipeline's core
(runner, results, tables, plots) imports without it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from experiments.plan_options import SCENARIOS
from experiments.situation_cache import SampledSetKey, cached_situations
from fwmg.seeds import spawn_key

if TYPE_CHECKING:
    from envs.sim.task_env import TaskEnv
    from envs.situation import Situation
    from fwmg import Frame

SITUATION_SETS = ("random20", "validation", "train")
"""Named situation sets; an integer N means N situations sampled from the seed."""


def situation_from_dict(params: dict[str, Any]) -> Situation:
    """The situation a trial spec's ``situation_params`` describe."""
    import envs

    return envs.Situation.from_dict(params)


def start_frame(env: TaskEnv) -> Frame:
    """The start frame (right TCP) of a freshly built or reset scene."""
    from fwmg import Frame

    pos, quat = env.tcp_pose()
    return Frame.from_pose(pos, quat)


def situation_frames(task: str, situation: Situation, env: TaskEnv | None = None) -> list[Frame]:
    """[start (TCP at t=0), source (frame 1), target (frame 2)] of a situation, then the
    obstacle (frame 3) in a task with one.

    Source and target come from the situation's numbers (``envs.validation.situation_frames``),
    which is what the scene is built from. The start frame is read from ``env``, the scene of
    ``situation`` freshly built or reset, or from a scene built here when ``env`` is None (the
    right arm starts at the same home pose in every situation, bit for bit).
    """
    import envs

    start = start_frame(envs.make(task, situation) if env is None else env)
    return [start, *_task_frames(task, situation)]


def _task_frames(task: str, situation: Situation) -> list[Frame]:
    """[source, target] (and the obstacle) of a situation, from its numbers."""
    import envs
    from envs.validation import obstacle_frame
    from envs.validation import situation_frames as container_frames

    obstacle = obstacle_frame(situation)
    source, target = container_frames(envs.get_task(task), situation)
    return [source, target] if obstacle is None else [source, target, obstacle]


def scenario_label(situation_set: str, scenario: str) -> str:
    """A trial's ``situation_set`` in ``scenario``: the set's name, ``-moving`` appended."""
    return situation_set if scenario == "static" else f"{situation_set}-{scenario}"


def is_moving(situation_set: str) -> bool:
    """Whether a trial's ``situation_set`` (:func:`scenario_label`) is of the moving scenario."""
    return situation_set.endswith("-moving")


def situations_of(
    task: str, which: str | int, seed: int, scenario: str = "static"
) -> list[Situation]:
    """The situations of a named set, or ``which`` situations sampled from ``seed`` (cached on
    disk by ``experiments.situation_cache``).

    ``scenario`` ``moving``: the stored moving variant of the set, or the sampled static
    situations each with a target motion drawn from ``seed`` (the same first poses as the
    static ones, so the two scenarios pair up).
    """
    import envs
    from envs.moving_sets import moving_situation_set

    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; valid: {', '.join(SCENARIOS)}.")
    if isinstance(which, int):
        envs.get_task(task)  # a clear error before the task's name makes a cache path
        stored = envs.stored_sample(task, which, seed) if scenario == "static" else None
        if stored is not None:  # the protocol's 200 ship with the package
            return stored
        return cached_situations(
            SampledSetKey(task, which, seed, scenario),
            lambda: _sampled(task, which, seed, scenario),
        )
    if scenario == "moving":
        return moving_situation_set(task, which)
    return list(envs.situation_set(task, which))


def _sampled(task: str, count: int, seed: int, scenario: str) -> list[Situation]:
    """``count`` situations of ``task`` sampled from ``seed``; in the ``moving`` scenario the
    (cached) static ones each with a target motion."""
    import envs
    from envs.moving_sets import with_motions

    if scenario == "moving":
        words = spawn_key(seed, task, "motions").generate_state(2)
        return with_motions(situations_of(task, count, seed), [int(w) for w in words])
    return list(envs.sample_situations(task, count, envs.sampled_rng(task, seed)))


@dataclass(frozen=True)
class SimSituationSampler:
    """``situation_sampler`` for augmented TP-GMM: frames of simulator-sampled situations.

    Draws a situation with ``envs.sample_situations`` (reachable, collision-free, seeded by the
    generator passed in) and returns the frames ``frame_indices`` of [start, source, target]
    (and the obstacle, index 3, in a task with one)
    (the scene is built only when the start frame, index 0, is asked for).
    """

    task: str
    frame_indices: tuple[int, ...] = (1, 2)

    def __call__(self, rng: np.random.Generator) -> list[Frame]:
        import envs

        situation = envs.sample_situations(self.task, 1, rng)[0]
        start = start_frame(envs.make(self.task, situation)) if 0 in self.frame_indices else None
        frames = [start, *_task_frames(self.task, situation)]
        return [f for f in (frames[i] for i in self.frame_indices) if f is not None]
