"""Gymnasium environments of the tasks: ``gymnasium.make("fwmg/FlowerInVase-v0")``.

One id per registered task (``fwmg/<TaskNameInCamelCase>-v0``), registered when ``envs`` is
imported (:mod:`envs.wrappers.gym_ids`, without loading this module), as Gymnasium's convention
has it: ``gymnasium.register_envs(envs)`` then
``gymnasium.make("fwmg/FlowerInVase-v0")``, or ``gymnasium.make("envs:fwmg/FlowerInVase-v0")``
(which imports ``envs`` for you). ``env.spec.max_episode_steps`` is the horizon in steps (300
at the default 10 Hz). Each step runs
``ticks`` control ticks of an :class:`envs.sim.episode.Episode`: the trial's own mink IK, joint
impedance law and monitoring, so an episode fails for the same reasons a trial does.

* **Action** (8,), float64. ``control="pose"`` (default): TCP target position (3,) m and
  orientation (4,) wxyz in the world frame, then the gripper command (>= 0.5 closes). The
  target is interpolated from the previous one over the step's ticks (linear in position, slerp
  in orientation), as a timed plan is sampled at every tick. ``control="joint"``: right-arm joint
  targets (7,) rad, clipped to the joint limits and interpolated linearly, then the gripper.
* **Observation** (``Dict``): ``robot_q`` (7,), ``robot_qd`` (7,), ``tcp_pos`` (3,),
  ``tcp_quat`` (4,) wxyz, ``gripper_width`` (1,), ``object_pos`` (3,), ``object_quat`` (4,),
  ``frame1_pos`` / ``frame1_quat`` (source container) and ``frame2_pos`` / ``frame2_quat``
  (target container), all world frame, float64; ``frame3_pos`` / ``frame3_quat`` (the obstacle)
  in a task with one; plus ``image_<camera>`` (H, W, 3) uint8 for each
  of ``obs_cameras`` at ``image_size`` (H, W).
* **Reward** 1.0 on the step that succeeds, else 0.0. **terminated** on success (the
  predicate ``envs.sim.success.judge`` holds at least ``TrialConfig.settle_s`` after the release,
  or in a task that keeps its object, a pour, after the task's ``placed`` first holds) or
  on a failure reason (``envs.sim.success.FAILURE_REASONS``: IK failure, grasp failed, collisions,
  self-collision, dropped, unstable simulation); **truncated** at the task's horizon (30 s),
  with ``info["reason"] = "timeout"``. ``info`` holds ``reason``, ``detail``, ``success``,
  ``sim_time_s``, ``situation`` (its dict) and ``events``.
* **reset(seed=...)** draws a situation from the env's generator: a fresh valid one in the
  task's ranges (``envs.sample_situations``), or one of a stored set (``situations="random20"``);
  ``reset(options={"situation": s})`` sets one (an ``envs.Situation`` or its dict).
* ``render_mode="rgb_array"``: ``render()`` returns the ``render_camera`` image.

A release is final, as in a trial: closing the gripper again does not count as a new grasp.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from numpy.typing import NDArray

from envs.camera_renderer import CameraRenderer
from envs.errors import EnvsError
from envs.registry import get_task
from envs.sampling import sample_situations
from envs.sim import scene
from envs.sim.episode import Episode
from envs.sim.plan import Plan
from envs.sim.task_env import TaskEnv, make
from envs.sim.trial import TrialConfig, schedule_plan, trial_control
from envs.situation import Situation
from envs.situation_files import situation_set
from fwmg.quaternion import slerp_pair
from fwmg.trajectory import GRIPPER_CLOSED_THRESHOLD

CONTROL_MODES = ("pose", "joint")
"""Action spaces: TCP pose targets through the IK, or right-arm joint targets."""

ACTION_RATE_HZ = 10.0
"""Default policy rate (one step = 10 control ticks of 0.01 s)."""

WORKSPACE_LOW = np.array([-1.0, -1.6, -0.3])
WORKSPACE_HIGH = np.array([1.2, 1.0, 1.5])
"""Bounds of the TCP position action, m, world (both tables and the left hand's reach)."""


POSITION_BOUND = 5.0
"""Bound of every position in the observation, m (the scene spans about 2 m)."""


def _box(
    shape: tuple[int, ...], low: float = -POSITION_BOUND, high: float = POSITION_BOUND
) -> spaces.Box:
    return spaces.Box(low=low, high=high, shape=shape, dtype=np.float64)


class TaskGymEnv(gymnasium.Env[dict[str, NDArray[Any]], NDArray[np.float64]]):
    """A task as a Gymnasium environment (see the module docstring).

    Args:
        task: Registered task name.
        render_mode: None or ``"rgb_array"``.
        control: ``"pose"`` or ``"joint"`` (``CONTROL_MODES``).
        action_rate_hz: Policy rate; a step runs ``round(1 / (rate * control_dt))`` ticks.
        situations: None (fresh situations in the task's ranges) or a stored set's name.
        obs_cameras: Scene cameras whose images join the observation.
        image_size: (height, width) of the observation images.
        render_camera: Camera of ``render()``.
        render_size: (height, width) of ``render()``.
        trial_config: Controller and monitoring settings (``stop_on_failure`` is forced on).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": ACTION_RATE_HZ}  # noqa: RUF012

    def __init__(
        self,
        task: str,
        render_mode: str | None = None,
        control: str = "pose",
        action_rate_hz: float = ACTION_RATE_HZ,
        situations: str | None = None,
        obs_cameras: Sequence[str] = (),
        image_size: tuple[int, int] = (84, 84),
        render_camera: str = "front",
        render_size: tuple[int, int] = (480, 640),
        trial_config: TrialConfig | None = None,
    ) -> None:
        self.spec_task = get_task(task)
        self.task = task
        if control not in CONTROL_MODES:
            raise EnvsError(f"Unknown control {control!r}; valid: {', '.join(CONTROL_MODES)}.")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvsError(f"Unknown render_mode {render_mode!r}; valid: None, 'rgb_array'.")
        self.control = control
        self.render_mode = render_mode
        self.trial_config = replace(trial_config or TrialConfig(), stop_on_failure=True)
        self.control_config = trial_control(self.trial_config, self.spec_task.config)
        dt = float(self.control_config.control_dt)
        self.ticks = max(1, round(1.0 / (action_rate_hz * dt)))
        self.step_dt = self.ticks * dt
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.step_dt}
        horizon = self.trial_config.horizon_s
        self.horizon_s = float(horizon if horizon is not None else self.spec_task.config.horizon_s)
        self.horizon_ticks = math.floor(self.horizon_s / dt + 1e-9)
        self.max_episode_steps = math.ceil(self.horizon_ticks / self.ticks)
        """Steps until the env truncates itself at the horizon (``spec.max_episode_steps``)."""
        self.situation_pool = None if situations is None else situation_set(task, situations)
        self.obs_cameras = tuple(obs_cameras)
        self.image_size = (int(image_size[0]), int(image_size[1]))
        self.render_camera = render_camera
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self._cameras = CameraRenderer()

        # A scene to read the layout from (joint limits, cameras); reset builds the real one.
        probe = make(task, situation_set(task, "train")[0])
        self._check_cameras(probe)
        limits = probe.model.jnt_range[
            [probe.model.joint(f"right/joint{i}").id for i in range(1, 8)]
        ]
        self.joint_low, self.joint_high = limits[:, 0].copy(), limits[:, 1].copy()
        # Faster joints end the episode (unstable_sim): the bound of the velocities.
        self.qd_bound = float(self.trial_config.max_joint_speed)
        if control == "pose":
            low = np.concatenate([WORKSPACE_LOW, -np.ones(4), [0.0]])
            high = np.concatenate([WORKSPACE_HIGH, np.ones(4), [1.0]])
        else:
            low = np.concatenate([self.joint_low, [0.0]])
            high = np.concatenate([self.joint_high, [1.0]])
        self.action_space = spaces.Box(low=low, high=high, dtype=np.float64)
        obs: dict[str, spaces.Space[Any]] = {
            "robot_q": spaces.Box(self.joint_low, self.joint_high, dtype=np.float64),
            "robot_qd": _box((7,), -self.qd_bound, self.qd_bound),
            "tcp_pos": _box((3,)),
            "tcp_quat": _box((4,), -1.0, 1.0),
            "gripper_width": _box((1,), 0.0, scene.GRIPPER_OPEN),
            "object_pos": _box((3,)),
            "object_quat": _box((4,), -1.0, 1.0),
            "frame1_pos": _box((3,)),
            "frame1_quat": _box((4,), -1.0, 1.0),
            "frame2_pos": _box((3,)),
            "frame2_quat": _box((4,), -1.0, 1.0),
        }
        if len(probe.frames) > 2:  # a task with an obstacle: frame 3
            obs["frame3_pos"] = _box((3,))
            obs["frame3_quat"] = _box((4,), -1.0, 1.0)
        h, w = self.image_size
        for cam in self.obs_cameras:
            obs[f"image_{cam}"] = spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)
        # gymnasium types Dict as a Space of sub-spaces (Space[dict[str, Space]]), not of samples.
        self.observation_space = spaces.Dict(obs)  # type: ignore[assignment]
        self.task_env: TaskEnv | None = None
        self.situation: Situation | None = None
        self.episode: Episode | None = None
        self._done = False
        self._placed_at: float | None = None

    @property
    def spec(self) -> EnvSpec | None:
        """The registered spec, with ``max_episode_steps`` this env's horizon in steps (it
        depends on ``action_rate_hz``; the env truncates itself there, so no TimeLimit wrapper
        is registered)."""
        registered: EnvSpec | None = self.__dict__.get("_spec")
        if registered is None or "max_episode_steps" not in self.__dict__:
            return registered
        return replace(registered, max_episode_steps=self.max_episode_steps)

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self.__dict__["_spec"] = value

    def _check_cameras(self, env: TaskEnv) -> None:
        names = [env.model.camera(i).name for i in range(env.model.ncam)]
        wanted = [*self.obs_cameras, self.render_camera]
        missing = [c for c in wanted if c not in names]
        if missing:
            raise EnvsError(f"Unknown camera(s) {missing}; the scene has {names}.")

    # -- episode ----------------------------------------------------------------------------

    def _draw_situation(self, options: dict[str, Any] | None) -> Situation:
        chosen = (options or {}).get("situation")
        if chosen is not None:
            situation = chosen if isinstance(chosen, Situation) else Situation.from_dict(chosen)
            if situation.task != self.task:
                raise EnvsError(f"Situation is for task {situation.task!r}, not {self.task!r}.")
            return situation
        if self.situation_pool is not None:
            return self.situation_pool[int(self.np_random.integers(len(self.situation_pool)))]
        return sample_situations(self.task, 1, self.np_random)[0]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        super().reset(seed=seed)
        situation = self._draw_situation(options)
        if self.task_env is not None and situation == self.situation:
            self.task_env.reset()
        else:
            self.task_env = make(self.task, situation)
        self.situation = situation
        self.episode = Episode(
            self.task, self.task_env, self.trial_config, self.control_config, self.horizon_ticks
        )
        pos, quat = self.task_env.tcp_pose()
        self._pose = (pos, quat)
        self._joints = self.episode.q_right.copy()
        self._done = False
        self._placed_at = None
        return self._observation(), self._info(success=False)

    def step(
        self, action: NDArray[np.float64]
    ) -> tuple[dict[str, NDArray[Any]], float, bool, bool, dict[str, Any]]:
        ep = self.episode
        if ep is None:
            raise EnvsError("Call reset() before step().")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (8,):
            raise EnvsError(f"An action has 8 numbers, got shape {np.shape(action)}.")
        if self._done:
            return self._observation(), 0.0, True, False, self._info(success=False)
        gripper = 1.0 if a[7] >= GRIPPER_CLOSED_THRESHOLD else 0.0
        n = min(self.ticks, ep.capacity - ep.ticks)
        if self.control == "pose":
            pos1 = np.clip(a[:3], WORKSPACE_LOW, WORKSPACE_HIGH)
            norm = float(np.linalg.norm(a[3:7]))
            quat1 = a[3:7] / norm if norm > 1e-6 else self._pose[1]
            pos0, quat0 = self._pose
            changed = bool(np.any(pos1 != pos0) or np.any(quat1 != quat0))
            for j in range(1, n + 1):
                s = j / self.ticks
                pose = (pos0 + s * (pos1 - pos0), slerp_pair(quat0, quat1, s))
                if not ep.tick(gripper, pose, changed):
                    break
            self._pose = (pos1, quat1)
        else:
            q1 = np.clip(a[:7], self.joint_low, self.joint_high)
            q0 = self._joints
            for j in range(1, n + 1):
                if not ep.tick(gripper, joints=q0 + (j / self.ticks) * (q1 - q0)):
                    break
            self._joints = q1
        success = False
        terminated = ep.ended
        done_at = None if terminated else self._done_at(ep)
        if done_at is not None:
            if ep.ticks * ep.dt - done_at >= self.trial_config.settle_s:
                mujoco.mj_forward(ep.model, ep.data)
                success = ep.judge().success
                terminated = success
        truncated = not terminated and ep.ticks >= ep.capacity
        if truncated:
            ep.reason = "timeout"
            ep.detail = f"the episode reached the horizon of {self.horizon_s:.2f} s"
        self._done = terminated or truncated
        return (
            self._observation(),
            1.0 if success else 0.0,
            terminated,
            truncated,
            self._info(success),
        )

    def _done_at(self, ep: Episode) -> float | None:
        """When the task's work was done (s), or None: the release; in a task that keeps its
        object (a pour, ``TaskChecks.final``), the end of the first step at which the task's
        ``placed`` holds (the trial judges such a task at the plan's end, which a policy has
        not)."""
        if ep.checks.final is None:
            return ep.history.release_time
        if self._placed_at is None and ep.checks.placed(ep.model, ep.data, ep.ids, ep.task_config):
            self._placed_at = ep.ticks * ep.dt
        return self._placed_at

    # -- observation, info, rendering ----------------------------------------------------------

    def _observation(self) -> dict[str, NDArray[Any]]:
        env = self.task_env
        assert env is not None
        m, d, ids = env.model, env.data, env.ids
        mujoco.mj_kinematics(m, d)
        tcp_pos, tcp_quat = env.tcp_pose()
        obj_pos, obj_quat = env.object_pose()
        frames = env.current_frames()
        obs: dict[str, NDArray[Any]] = {
            "robot_q": d.qpos[ids.right.qpos].copy(),
            "robot_qd": d.qvel[ids.right.dof].copy(),
            "tcp_pos": tcp_pos,
            "tcp_quat": tcp_quat,
            "gripper_width": np.array([env.gripper_width()]),
            "object_pos": obj_pos,
            "object_quat": obj_quat,
            "frame1_pos": frames[0].b.copy(),
            "frame1_quat": np.asarray(frames[0].quat_wxyz, dtype=np.float64),
            "frame2_pos": frames[1].b.copy(),
            "frame2_quat": np.asarray(frames[1].quat_wxyz, dtype=np.float64),
        }
        if len(frames) > 2:
            obs["frame3_pos"] = np.clip(frames[2].b, -POSITION_BOUND, POSITION_BOUND)
            obs["frame3_quat"] = np.asarray(frames[2].quat_wxyz, dtype=np.float64)
        obs["robot_q"] = np.clip(obs["robot_q"], self.joint_low, self.joint_high)
        obs["robot_qd"] = np.clip(obs["robot_qd"], -self.qd_bound, self.qd_bound)
        for key in ("tcp_pos", "object_pos", "frame1_pos", "frame2_pos"):
            obs[key] = np.clip(obs[key], -POSITION_BOUND, POSITION_BOUND)
        obs["gripper_width"] = np.clip(obs["gripper_width"], 0.0, scene.GRIPPER_OPEN)
        for cam in self.obs_cameras:
            obs[f"image_{cam}"] = self._image(cam, self.image_size)
        return obs

    def _info(self, success: bool) -> dict[str, Any]:
        ep = self.episode
        assert ep is not None and self.situation is not None
        return {
            "reason": None if success else ep.reason,
            "detail": None if success else ep.detail,
            "success": success,
            "sim_time_s": ep.ticks * ep.dt,
            "situation": self.situation.to_dict(),
            "events": ep.history.to_dict(),
        }

    def _image(self, camera: str, size: tuple[int, int]) -> NDArray[np.uint8]:
        env = self.task_env
        assert env is not None
        return self._cameras.image(env.model, env.data, camera, size)

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode != "rgb_array" or self.task_env is None:
            return None
        return self._image(self.render_camera, self.render_size)

    def close(self) -> None:
        self._cameras.close()

    # -- plans as actions -----------------------------------------------------------------------

    def plan_actions(self, plan: Plan | Any) -> NDArray[np.float64]:
        """(S, 8) pose actions replaying ``plan`` as ``run_trial`` would: its ticks (plan,
        retreat, settling) sampled at the step rate, the gripper of each step's first tick."""
        if self.control != "pose":
            raise EnvsError("plan_actions needs control='pose'.")
        plan = plan if isinstance(plan, Plan) else Plan.from_trajectory(plan)
        sched = schedule_plan(
            plan.timed(self.trial_config.timing), self.control_config.control_dt, self.trial_config
        )
        n = len(sched)
        steps = math.ceil(n / self.ticks)
        last = np.minimum((np.arange(steps) + 1) * self.ticks - 1, n - 1)
        first = np.minimum(np.arange(steps) * self.ticks, n - 1)
        return np.column_stack(
            [sched.target_pos[last], sched.target_quat[last], sched.gripper[first]]
        )
