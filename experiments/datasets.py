"""Datasets for policy learners: robomimic HDF5 of generated or recorded demos.

Generation (``fwmg dataset``): fit a method on the training demos once, then per demo draw a
situation in the task's ranges, choose the plan with the protocol's rule
(:func:`experiments.plan_choice.choose_plan` with the default :class:`PlanOptions`: the feasible
rule, the same for every method) and replay it through the Gymnasium env
(:class:`envs.wrappers.gym_env.TaskGymEnv`, 10 Hz) so that the observations and actions are exactly
those a policy sees and sends in ``gymnasium.make("fwmg/...-v0")``.

The file layout and its writer are :mod:`experiments.robomimic` (re-exported here).
"""

from __future__ import annotations

import functools
import itertools
import json
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from experiments.dataset_formats import FORMATS, check_format
from experiments.results import json_safe
from experiments.robomimic import EpisodeData, RobomimicWriter, env_args

if TYPE_CHECKING:
    from envs.sim.plan import Plan
    from envs.sim.task_env import TaskEnv
    from envs.situation import Situation
    from envs.wrappers.gym_env import TaskGymEnv
    from experiments.motion import FittedMotion
    from experiments.plan_choice import ChosenPlan
    from fwmg.demo_file import DemoRecord


def _state(env: TaskGymEnv) -> NDArray[np.float64]:
    d = cast("TaskEnv", env.task_env).data  # built by env.reset
    return np.concatenate([d.qpos, d.qvel])


def replay_plan(
    env: TaskGymEnv, plan: Plan, situation: Situation
) -> tuple[EpisodeData, dict[str, Any]]:
    """Replay ``plan`` through the Gymnasium env (unwrapped) from ``situation``."""
    episode = EpisodeData()
    obs, info = env.reset(options={"situation": situation})
    episode.add_obs(obs, _state(env))
    for action in env.plan_actions(plan):
        obs, reward, terminated, truncated, info = env.step(action)
        episode.actions.append(np.asarray(action, dtype=np.float64))
        episode.rewards.append(float(reward))
        episode.add_obs(obs, _state(env))
        if terminated or truncated:
            break
    episode.success = bool(info["success"])
    return episode, info


def training_demos(
    task: str, demos: str | Path | None = None, seed: int = 0, cache: str | Path | None = None
) -> tuple[str, ...]:
    """The training demo files of ``task``: from a ``--demos`` folder, else the protocol's
    expert demos (recorded once into ``protocol_demo_root(cache, seed)``, default
    ``results/demos``)."""
    from experiments.cli import args as cliargs
    from experiments.demos import protocol_demo_root, record_protocol_demos

    if demos is not None:
        return tuple(cliargs.resolve_demo_folder(demos, task))
    root = protocol_demo_root(cache if cache is not None else cliargs.DEFAULT_OUT, seed)
    return record_protocol_demos(task, root, seed, sets=("train",)).train


@dataclass(frozen=True)
class GenerationReport:
    """What a generation run did."""

    task: str
    method: str
    attempted: int
    succeeded: int
    wall_time_s: float
    fit_time_s: float
    reasons: dict[str, int]

    @property
    def success_rate(self) -> float:
        return self.succeeded / self.attempted if self.attempted else 0.0

    @property
    def seconds_per_100(self) -> float:
        """Wall time per 100 attempted demos (the fit excluded), s."""
        return 100.0 * (self.wall_time_s - self.fit_time_s) / max(self.attempted, 1)


def choose_dataset_plan(
    motion: FittedMotion, task: str, situation: Situation, rng: np.random.Generator
) -> tuple[Plan, ChosenPlan]:
    """The ``envs.Plan`` the protocol would execute in ``situation`` (default ``PlanOptions``:
    the shared rules, the feasible rule with the one plan check) and the ``ChosenPlan`` it
    comes from."""
    import envs
    from envs.sim.plan import Plan
    from experiments.plan_choice import choose_plan
    from experiments.plan_options import PlanOptions
    from experiments.plan_rules import plan_check_for
    from experiments.situations import situation_frames

    scene = envs.make(task, situation)
    options = PlanOptions()
    chosen = choose_plan(
        motion,
        situation_frames(task, situation, scene),
        rng,
        options,
        plan_check_for(options.rules, task, situation, scene),
    )
    return Plan.from_trajectory(chosen.trajectory), chosen


_DATASET_ENVS: dict[tuple[str, tuple[str, ...], tuple[int, int]], TaskGymEnv] = {}
"""The Gymnasium env of each (task, cameras, image size), built once per process."""


def dataset_episode(
    motion: FittedMotion,
    i: int,
    seed: int,
    cameras: tuple[str, ...],
    image_size: tuple[int, int],
) -> tuple[EpisodeData, dict[str, Any]]:
    """Demo ``i`` of a dataset: its situation and plan drawn from the generator seeded
    ``spawn_key(seed, task, method, "dataset", i)``, replayed through the Gymnasium env.

    Returns:
        The episode and its attributes (situation, reason, detail, index, seed, plan fields).
        Runs in any process: the same ``i`` gives the same episode everywhere.
    """
    import envs
    from envs.wrappers.gym_env import TaskGymEnv
    from fwmg.seeds import spawn_key

    task, method = motion.spec.task, motion.spec.method
    key = (task, cameras, image_size)
    if key not in _DATASET_ENVS:
        _DATASET_ENVS[key] = TaskGymEnv(task, obs_cameras=cameras, image_size=image_size)
    rng = np.random.default_rng(spawn_key(seed, task, method, "dataset", i))
    situation = envs.sample_situations(task, 1, rng)[0]
    plan, chosen = choose_dataset_plan(motion, task, situation, rng)
    episode, info = replay_plan(_DATASET_ENVS[key], plan, situation)
    attrs = {
        "situation": situation.to_dict(),
        "reason": info["reason"] or "success",
        "detail": info["detail"] or "",
        "index": i,
        "seed": seed,
        **{k: v for k, v in chosen.row_fields().items() if v is not None},
    }
    return episode, attrs


def close_dataset_envs() -> None:
    """Close the envs :func:`dataset_episode` built in this process."""
    for env in _DATASET_ENVS.values():
        env.close()
    _DATASET_ENVS.clear()


def generate_dataset(
    task: str,
    method: str,
    demo_files: Sequence[str],
    n: int,
    out: str | Path,
    seed: int = 0,
    cameras: Sequence[str] = (),
    image_size: tuple[int, int] = (84, 84),
    progress: Callable[[int, int, int], None] | None = None,
    params: tuple[tuple[str, Any], ...] = (),
    executor: Executor | None = None,
) -> GenerationReport:
    """Generate ``n`` demos of ``task`` with ``method`` (constructor arguments ``params``) into
    the robomimic file ``out``.

    Demo ``i`` is :func:`dataset_episode` ``i``: a rerun writes the same file, with or without
    an ``executor`` (which runs the demos; they are written here, in order).
    """
    from experiments.motion import fit_segmented
    from experiments.trial_spec import FitSpec
    from fwmg import method_origin

    t0 = time.perf_counter()
    fit = FitSpec(task=task, method=method, demos=tuple(demo_files), seed=seed, params=params)
    motion = fit_segmented(fit)
    origin = method_origin(method)
    fit_time = time.perf_counter() - t0
    kwargs: dict[str, Any] = {"obs_cameras": list(cameras), "image_size": list(image_size)}
    writer = RobomimicWriter(out, env_args(task, kwargs))
    reasons: dict[str, int] = {}
    succeeded = 0
    run = functools.partial(
        dataset_episode,
        motion,
        seed=seed,
        cameras=tuple(cameras),
        image_size=(image_size[0], image_size[1]),
    )
    episodes = map(run, range(n)) if executor is None else executor.map(run, range(n))
    try:
        for i, (episode, attrs) in enumerate(episodes):
            reasons[attrs["reason"]] = reasons.get(attrs["reason"], 0) + 1
            succeeded += int(episode.success)
            episode.attrs = {
                **attrs,
                "method": method,
                "method_params": json.dumps(json_safe(dict(params)), sort_keys=True),
                "method_import_path": origin.import_path,
                "method_version": origin.version,
            }
            writer.add(episode)
            if progress is not None:
                progress(i + 1, n, succeeded)
    finally:
        writer.close()
        if executor is None:
            close_dataset_envs()
    return GenerationReport(
        task,
        method,
        n,
        succeeded,
        time.perf_counter() - t0,
        fit_time,
        dict(sorted(reasons.items())),
    )


def demo_episode(record: DemoRecord, step_dt: float) -> EpisodeData:
    """A recorded demo (``fwmg.DemoRecord``) resampled at the env's step rate.

    Observations as the env's (``robot_qd`` by finite differences of the joint positions);
    action ``k`` is the TCP pose of sample ``k + 1`` and the gripper command of sample ``k``;
    ``states`` hold what a demo file records (right-arm q (7), gripper width (1), object pose
    (7)), not the full MuJoCo state.
    """
    t = record.time - record.time[0]
    times = np.arange(0.0, t[-1] + 1e-9, step_dt)
    idx = np.minimum(np.searchsorted(t, times - 1e-9), len(t) - 1)
    q = record.joint_positions
    qd = np.gradient(q, record.time, axis=0) if len(np.unique(record.time)) == len(t) else q * 0
    source, target = record.frames[1], record.frames[2]
    episode = EpisodeData(success=True)
    for k in idx:
        obs = {
            "robot_q": q[k],
            "robot_qd": qd[k],
            "tcp_pos": record.tcp_positions[k],
            "tcp_quat": record.tcp_orientations[k],
            "gripper_width": np.array([record.gripper_width[k]]),
            "object_pos": record.object_poses[k, :3],
            "object_quat": record.object_poses[k, 3:],
            "frame1_pos": source.b,
            "frame1_quat": np.asarray(source.quat_wxyz),
            "frame2_pos": target.b,
            "frame2_quat": np.asarray(target.quat_wxyz),
        }
        state = np.concatenate([q[k], [record.gripper_width[k]], record.object_poses[k]])
        episode.add_obs(obs, state)
    for a, b in itertools.pairwise(idx):
        episode.actions.append(
            np.concatenate(
                [record.tcp_positions[b], record.tcp_orientations[b], [record.gripper_command[a]]]
            )
        )
        episode.rewards.append(0.0)
    if episode.rewards:
        episode.rewards[-1] = 1.0
    return episode


def export_demos(
    files: Sequence[str], task: str, out: str | Path, step_dt: float
) -> tuple[Path, int]:
    """Write recorded demo files of ``task`` as one robomimic file; returns (path, demos)."""
    import fwmg

    writer = RobomimicWriter(
        out,
        env_args(task, {}),
        notes={
            "states": "q (7), gripper width (1), object pose (7): recorded demos hold no "
            "full MuJoCo state"
        },
    )
    try:
        for path in files:
            record = fwmg.load_demo(path)
            episode = demo_episode(record, step_dt)
            if len(episode) == 0:
                continue
            episode.attrs = {
                "source_file": Path(path).name,
                "source": str(record.metadata.get("source", "")),
                "situation": record.metadata.get("situation", {}),
                "reason": "success",
            }
            writer.add(episode)
    finally:
        path_out = writer.close()
    return path_out, writer.counts["data"]


def step_dt_of(task: str) -> float:
    """The Gymnasium env's step period for ``task``, s."""
    import envs
    from envs.wrappers.gym_env import ACTION_RATE_HZ

    control_dt = float(envs.get_task(task).config.control_dt)
    return max(1, round(1.0 / (ACTION_RATE_HZ * control_dt))) * control_dt


__all__ = [
    "FORMATS",
    "EpisodeData",
    "GenerationReport",
    "RobomimicWriter",
    "check_format",
    "choose_dataset_plan",
    "demo_episode",
    "env_args",
    "export_demos",
    "generate_dataset",
    "replay_plan",
    "step_dt_of",
    "training_demos",
]
